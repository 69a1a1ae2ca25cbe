//! Crosswind on final: the approach is flown crabbed (the lateral guidance holds
//! the track over the ground, so the nose points into the wind by the crab angle
//! asin(W_cross / V)); from the flare on the rudder yaws the nose onto the
//! runway's heading (a slip, [`sim::ActuatorCommand::slip`]) so that the wheels
//! meet the runway aligned with it.
//!
//! The aircraft's crosswind limit is what the rudder can take out: the slip it
//! holds ([`sim::aircraft::ActuatorLimits::slip_max_deg`]) at the approach
//! airspeed, `W_cross,max = V_app sin(slip_max)`. Above it the touchdown stays
//! crabbed by the rest, and the autopilot warns before the approach.

use sim::lateral::wrap_pi;

/// How fast the de-crab turns the nose's error to the runway into slip, 1/s: the
/// slip command integrates the error, so the nose settles on the runway's heading
/// in about 1 / this, well inside a flare of a few seconds.
const DECRAB_GAIN_PER_S: f64 = 2.0;

/// The de-crab's slip command, integrated over the flare.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Decrab {
    slip_rad: f64,
}

impl Decrab {
    /// The slip to command this step, rad: the nose's heading error to the
    /// runway's, integrated, held inside the rudder's authority `slip_max_rad`.
    pub fn step(&mut self, nose_heading_rad: f64, runway_heading_rad: f64, slip_max_rad: f64, dt: f64) -> f64 {
        let error = wrap_pi(runway_heading_rad - nose_heading_rad);
        let next = self.slip_rad + DECRAB_GAIN_PER_S * error * dt;
        if next.is_finite() {
            self.slip_rad = next.clamp(-slip_max_rad, slip_max_rad);
        }
        self.slip_rad
    }

    pub fn slip_rad(&self) -> f64 {
        self.slip_rad
    }
}

/// The wind the aircraft flies in (north, east), m/s: the ground velocity less the
/// air velocity along the air-mass track (the nose less the slip held).
pub fn wind_estimate_ne(ground_ne_mps: (f64, f64), airspeed_mps: f64, track_rad: f64) -> (f64, f64) {
    let (s, c) = track_rad.sin_cos();
    (ground_ne_mps.0 - airspeed_mps * c, ground_ne_mps.1 - airspeed_mps * s)
}

/// The wind's component across a runway of heading `runway_heading_rad`, m/s
/// (positive: from the left, blowing to the right).
pub fn crosswind_mps(wind_ne_mps: (f64, f64), runway_heading_rad: f64) -> f64 {
    let (s, c) = runway_heading_rad.sin_cos();
    -wind_ne_mps.0 * s + wind_ne_mps.1 * c
}

/// The largest crosswind the rudder takes out at `approach_airspeed_mps`, m/s.
pub fn crosswind_limit_mps(approach_airspeed_mps: f64, slip_max_rad: f64) -> f64 {
    approach_airspeed_mps * slip_max_rad.sin()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The nose 10 deg right of the runway settles on it, and the slip stops at the
    /// rudder's authority where the crab is larger.
    #[test]
    fn the_nose_settles_on_the_runway_within_the_authority() {
        let (track, max) = (10f64.to_radians(), 15f64.to_radians());
        let mut d = Decrab::default();
        for _ in 0..300 {
            let nose = track + d.slip_rad();
            d.step(nose, 0.0, max, 0.01);
        }
        assert!((track + d.slip_rad()).abs() < 0.1f64.to_radians(), "{}", d.slip_rad().to_degrees());
        let mut wide = Decrab::default();
        for _ in 0..300 {
            let nose = 25f64.to_radians() + wide.slip_rad();
            wide.step(nose, 0.0, max, 0.01);
        }
        assert_eq!(wide.slip_rad(), -max);
    }

    #[test]
    fn crosswind_of_a_westerly_on_a_northbound_runway() {
        // From 270 deg: the air moves east at 6 m/s.
        assert!((crosswind_mps((0.0, 6.0), 0.0) - 6.0).abs() < 1e-12);
        assert!(crosswind_mps((6.0, 0.0), 0.0).abs() < 1e-12, "a tailwind has no cross component");
        let w = wind_estimate_ne((30.0, 6.0), 30.0, 0.0);
        assert!((w.0).abs() < 1e-12 && (w.1 - 6.0).abs() < 1e-12);
        assert!((crosswind_limit_mps(28.0, 15f64.to_radians()) - 28.0 * 15f64.to_radians().sin()).abs() < 1e-12);
    }
}
