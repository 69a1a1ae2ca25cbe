//! Noticing an elevator that does not follow its commands (servo position
//! feedback, as a smart servo or a control-surface sensor gives it).
//!
//! The expected position is the command through the elevator's rate limit
//! (`elevator_rate_max_dps` of the aircraft) and travel, which a healthy servo
//! tracks exactly. The elevator is declared failed when the measured position
//! stays more than [`ELEVATOR_GAP_RAD`] from the expectation for
//! [`ELEVATOR_DWELL_S`], and restored when it stays within the gap for the same
//! dwell. A servo stuck where the commands happen to be shows nothing until the
//! commands move away from it.
//!
//! With the elevator gone the aircraft has lost direct pitch control. What is
//! left on this aircraft is the throttle and the morph, which moves lift and the
//! pitch trim: [`morph_that_trims`] finds the shape whose level trim at the
//! reference airspeed needs the elevator where it is stuck, so the aircraft can
//! be brought back into a trimmed state with the throttle holding the airspeed.

use sim::Aircraft;

/// Distance between the measured and the expected elevator that counts as a failure, rad (1 deg).
pub const ELEVATOR_GAP_RAD: f64 = std::f64::consts::PI / 180.0;
/// How long the gap (or, when failed, its absence) must last, s.
pub const ELEVATOR_DWELL_S: f64 = 0.3;
/// The morph search's step in xi, and the trim error it accepts, rad (0.25 deg).
const MORPH_SEARCH_STEPS: usize = 50;
const MORPH_TRIM_TOLERANCE_RAD: f64 = 0.25 * std::f64::consts::PI / 180.0;

/// A change of the elevator's state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ElevatorEvent {
    /// The elevator stays at `applied_rad` while `expected_rad` was asked for.
    Failed { expected_rad: f64, applied_rad: f64 },
    /// The elevator follows its commands again.
    Restored { applied_rad: f64 },
}

/// Watches the measured elevator against the commands (see the module docs).
#[derive(Clone, Debug)]
pub struct ElevatorMonitor {
    rate_max_radps: f64,
    travel_rad: (f64, f64),
    expected_rad: f64,
    dwell_s: f64,
    failed: bool,
}

impl ElevatorMonitor {
    /// A healthy elevator at `elevator_rad`.
    pub fn new(aircraft: &Aircraft, elevator_rad: f64) -> Self {
        Self {
            rate_max_radps: aircraft.actuators.elevator_rate_max_dps.to_radians(),
            travel_rad: (aircraft.elevator_min(), aircraft.elevator_max()),
            expected_rad: elevator_rad,
            dwell_s: 0.0,
            failed: false,
        }
    }

    pub fn failed(&self) -> bool {
        self.failed
    }

    /// One step of `dt` s: `commanded_rad` is the command held over the step just
    /// flown, `applied_rad` the elevator's measured position now.
    pub fn step(&mut self, commanded_rad: f64, applied_rad: f64, dt: f64) -> Option<ElevatorEvent> {
        if !(commanded_rad.is_finite() && applied_rad.is_finite() && dt > 0.0) {
            return None;
        }
        let target = commanded_rad.clamp(self.travel_rad.0, self.travel_rad.1);
        let max_step = self.rate_max_radps * dt;
        self.expected_rad += (target - self.expected_rad).clamp(-max_step, max_step);
        let off = (self.expected_rad - applied_rad).abs() > ELEVATOR_GAP_RAD;
        self.dwell_s = if off != self.failed { self.dwell_s + dt } else { 0.0 };
        if self.dwell_s < ELEVATOR_DWELL_S {
            return None;
        }
        self.dwell_s = 0.0;
        self.failed = !self.failed;
        let event = if self.failed {
            ElevatorEvent::Failed { expected_rad: self.expected_rad, applied_rad }
        } else {
            ElevatorEvent::Restored { applied_rad }
        };
        // From here on the expectation starts from where the elevator is.
        self.expected_rad = applied_rad;
        Some(event)
    }
}

/// The shape xi in [0, 1] whose level trim at `airspeed_mps` and `altitude_m`
/// needs the elevator at `elevator_rad`, the nearest such to `xi_now`; None when
/// no shape trims there within 0.25 deg.
pub fn morph_that_trims(aircraft: &Aircraft, airspeed_mps: f64, altitude_m: f64, elevator_rad: f64, xi_now: f64) -> Option<f64> {
    let error = |xi: f64| sim::trim(aircraft, airspeed_mps, altitude_m, xi, 0.0).ok().map(|t| t.controls.elevator - elevator_rad);
    let grid: Vec<(f64, Option<f64>)> =
        (0..=MORPH_SEARCH_STEPS).map(|i| i as f64 / MORPH_SEARCH_STEPS as f64).map(|xi| (xi, error(xi))).collect();
    let nearest =
        |candidates: &[f64]| candidates.iter().copied().min_by(|x, y| (x - xi_now).abs().total_cmp(&(y - xi_now).abs()));
    let mut crossings = Vec::new();
    for w in grid.windows(2) {
        let ((x0, Some(e0)), (x1, Some(e1))) = (w[0], w[1]) else { continue };
        if e0 == 0.0 {
            crossings.push(x0);
        } else if e0.signum() != e1.signum() {
            // The trim elevator is smooth in xi: bisect the crossing.
            let (mut lo, mut hi, mut elo) = (x0, x1, e0);
            for _ in 0..30 {
                let mid = 0.5 * (lo + hi);
                let Some(em) = error(mid) else { break };
                if em.signum() == elo.signum() {
                    (lo, elo) = (mid, em);
                } else {
                    hi = mid;
                }
            }
            crossings.push(0.5 * (lo + hi));
        }
    }
    // No crossing: a shape whose trim comes within the tolerance (an extremum or an end).
    let close: Vec<f64> =
        grid.iter().filter_map(|&(xi, e)| e.filter(|e| e.abs() <= MORPH_TRIM_TOLERANCE_RAD).map(|_| xi)).collect();
    nearest(&crossings).or_else(|| nearest(&close))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A servo that follows is never failed, through rate-limited steps; one that
    /// stays put while the command moves away is, after the dwell, and its
    /// return is seen.
    #[test]
    fn a_stuck_elevator_is_declared_after_the_dwell_and_its_return_seen() {
        let a = Aircraft::default_aircraft();
        let rate = a.actuators.elevator_rate_max_dps.to_radians();
        let dt = 0.01;
        let mut m = ElevatorMonitor::new(&a, 0.0);
        let mut pos = 0.0f64;
        for k in 0..300 {
            let cmd = if k < 150 { 0.1 } else { -0.05 };
            pos += (cmd - pos).clamp(-rate * dt, rate * dt);
            assert_eq!(m.step(cmd, pos, dt), None, "healthy at {k}");
        }
        let stuck = pos;
        let mut events = Vec::new();
        for k in 0..200 {
            if let Some(e) = m.step(stuck + 0.1, stuck, dt) {
                events.push((k, e));
            }
        }
        assert!(matches!(events[..], [(k, ElevatorEvent::Failed { .. })] if (30..40).contains(&k)), "{events:?}");
        let mut back = Vec::new();
        for _ in 0..100 {
            back.extend(m.step(stuck, stuck, dt));
        }
        assert!(matches!(back[..], [ElevatorEvent::Restored { .. }]), "{back:?}");
    }

    /// The morph that trims a stuck elevator: the trim elevator of a shape found
    /// back; an elevator no shape trims gives None.
    #[test]
    fn the_morph_that_trims_the_stuck_elevator_is_found() {
        let a = Aircraft::default_aircraft();
        let t = sim::trim(&a, 40.0, 5000.0, 0.3, 0.0).unwrap();
        let xi = morph_that_trims(&a, 40.0, 5000.0, t.controls.elevator, 0.8).unwrap();
        let back = sim::trim(&a, 40.0, 5000.0, xi, 0.0).unwrap();
        assert!((back.controls.elevator - t.controls.elevator).abs() < 1e-4, "xi {xi}");
        assert_eq!(morph_that_trims(&a, 40.0, 5000.0, a.elevator_max(), 0.5), None);
    }
}
