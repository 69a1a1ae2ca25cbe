//! The streams' clock: simulated time as the vehicle's telemetry reports it, so rates
//! are per simulated second (ArduPilot SITL's rule) and a tlog at any speed-up holds
//! the rates asked for.

use std::time::{Duration, Instant};

/// Wall time without simulated progress after which the clock runs on wall time
/// (a vehicle stopped by a plant error must not silence the telemetry).
const STALL: Duration = Duration::from_secs(1);
/// Wall time over which the pace (simulated seconds per wall second) is measured.
const PACE_WINDOW: Duration = Duration::from_millis(200);
/// Fastest scheduler wake-up: bounds the bridge's CPU at high speed-ups.
pub(super) const MIN_TICK: Duration = Duration::from_millis(1);

/// A monotonic stream clock, s: follows the vehicle's simulated time, never goes
/// back (a reset vehicle restarts at 0), and follows the wall while the simulation
/// stands still.
#[derive(Debug)]
pub(super) struct StreamClock {
    now_s: f64,
    last_sim_s: f64,
    last_wall: Instant,
    stalled: Duration,
    pace_from: (Instant, f64),
    /// Simulated seconds per wall second, measured.
    pace: f64,
}

impl StreamClock {
    pub(super) fn new(sim_s: f64, wall: Instant) -> Self {
        StreamClock { now_s: 0.0, last_sim_s: sim_s, last_wall: wall, stalled: Duration::ZERO, pace_from: (wall, 0.0), pace: 1.0 }
    }

    /// The clock now, s.
    #[cfg(test)]
    pub(super) fn now_s(&self) -> f64 {
        self.now_s
    }

    /// Advances the clock to the vehicle's simulated time `sim_s` seen at `wall`.
    pub(super) fn observe(&mut self, sim_s: f64, wall: Instant) -> f64 {
        let wall_dt = wall.saturating_duration_since(self.last_wall);
        let sim_dt = sim_s - self.last_sim_s;
        if sim_dt.is_finite() && sim_dt > 0.0 {
            self.now_s += sim_dt;
            self.stalled = Duration::ZERO;
        } else {
            self.stalled += wall_dt;
            if self.stalled > STALL {
                self.now_s += wall_dt.as_secs_f64();
            }
        }
        if sim_s.is_finite() {
            self.last_sim_s = sim_s;
        }
        self.last_wall = wall;
        let window = wall.saturating_duration_since(self.pace_from.0);
        if window >= PACE_WINDOW {
            self.pace = (self.now_s - self.pace_from.1) / window.as_secs_f64();
            self.pace_from = (wall, self.now_s);
        }
        self.now_s
    }

    /// The scheduler's wake-up period: `tick` of simulated time, between [`MIN_TICK`]
    /// and `tick` of wall time, so faster runs are sampled as finely as real time.
    pub(super) fn wall_tick(&self, tick: Duration) -> Duration {
        let pace = if self.pace.is_finite() { self.pace.max(1.0) } else { 1.0 };
        tick.div_f64(pace).clamp(MIN_TICK, tick)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn follows_simulated_time_and_never_goes_back() {
        let t0 = Instant::now();
        let mut c = StreamClock::new(5.0, t0);
        assert_eq!(c.observe(7.0, t0 + Duration::from_millis(100)), 2.0);
        // A reset vehicle: the clock holds, then resumes from there.
        assert_eq!(c.observe(0.0, t0 + Duration::from_millis(200)), 2.0);
        assert_eq!(c.observe(0.5, t0 + Duration::from_millis(300)), 2.5);
    }

    #[test]
    fn runs_on_wall_time_when_the_simulation_stands_still() {
        let t0 = Instant::now();
        let mut c = StreamClock::new(1.0, t0);
        c.observe(1.0, t0 + Duration::from_millis(900));
        assert_eq!(c.now_s(), 0.0);
        let after = c.observe(1.0, t0 + Duration::from_millis(1500));
        assert!((after - 0.6).abs() < 1e-9, "{after}");
    }

    #[test]
    fn ticks_faster_at_a_speed_up() {
        let t0 = Instant::now();
        let mut c = StreamClock::new(0.0, t0);
        c.observe(4.0, t0 + Duration::from_millis(200));
        let tick = Duration::from_millis(10);
        assert_eq!(c.wall_tick(tick), Duration::from_millis(1));
        c.observe(4.1, t0 + Duration::from_millis(400));
        assert_eq!(c.wall_tick(tick), tick);
    }
}
