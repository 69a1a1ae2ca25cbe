//! Crosswind on final: the approach is flown crabbed (the lateral guidance holds
//! the track over the ground, so the nose points into the wind by the crab angle
//! asin(W_cross / V)); from the flare on the rudder yaws the nose onto the
//! runway's heading, the wings held level by the roll loop, so that the wheels
//! meet the runway aligned with it. The sideslip this holds is the crab angle.
//!
//! The aircraft's crosswind limit is the sideslip its rudder holds
//! ([`sim::aircraft::ActuatorLimits::slip_max_deg`]) at the approach airspeed,
//! `W_cross,max = V_app sin(slip_max)`. Above it the touchdown stays crabbed by
//! the rest, and the autopilot warns before the approach.
//!
//! ```text
//! rudder = sat(K_P e + K_I int e dt - K_D r, 45)    e = runway heading - nose heading (deg), r (deg/s)
//! ```
//! in ArduPlane's units (45 full travel, positive nose right). The gains are set for
//! this airframe's rudder power: the nose settles on the runway in about a second.

use sim::lateral::wrap_pi;

/// Rudder per degree of heading error (ArduPlane units per deg).
const DECRAB_P: f64 = 4.0;
/// Rudder per degree-second of heading error.
const DECRAB_I: f64 = 0.5;
/// Rudder per degree per second of yaw rate.
const DECRAB_D: f64 = 4.0;
/// Full rudder, ArduPlane units.
const FULL_RUDDER: f64 = 45.0;

/// The de-crab's heading hold through the flare.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Decrab {
    integral_deg_s: f64,
    /// The nose's heading when the flare began, rad.
    start_heading_rad: Option<f64>,
}

impl Decrab {
    /// The rudder to command this step (ArduPlane units): the nose yawed from where the
    /// flare found it toward the runway's heading, by at most the sideslip the rudder
    /// holds (`slip_max_rad`: a larger crab stays by the rest).
    pub fn step(
        &mut self,
        nose_heading_rad: f64,
        runway_heading_rad: f64,
        slip_max_rad: f64,
        yaw_rate_radps: f64,
        dt: f64,
    ) -> f64 {
        let start = *self.start_heading_rad.get_or_insert(nose_heading_rad);
        let target = start + wrap_pi(runway_heading_rad - start).clamp(-slip_max_rad, slip_max_rad);
        let error_deg = wrap_pi(target - nose_heading_rad).to_degrees();
        let unwound = DECRAB_P * error_deg - DECRAB_D * yaw_rate_radps.to_degrees();
        let next = self.integral_deg_s + error_deg * dt;
        // The integral winds only while the rudder has travel left.
        if next.is_finite() && (unwound + DECRAB_I * next).abs() < FULL_RUDDER {
            self.integral_deg_s = next;
        }
        let rudder = unwound + DECRAB_I * self.integral_deg_s;
        if rudder.is_finite() {
            rudder.clamp(-FULL_RUDDER, FULL_RUDDER)
        } else {
            0.0
        }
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

    /// The nose right of the runway gets left rudder (negative in ArduPlane's units),
    /// more as the error lasts, never beyond full travel; a yaw toward the runway
    /// takes some off; a non-finite heading commands nothing.
    const MAX: f64 = 15.0 * std::f64::consts::PI / 180.0;

    #[test]
    fn the_rudder_yaws_the_nose_toward_the_runway_inside_its_travel() {
        let mut d = Decrab::default();
        let first = d.step(10f64.to_radians(), 0.0, MAX, 0.0, 0.01);
        assert!(first < 0.0, "{first}");
        let mut later = first;
        for _ in 0..100 {
            later = d.step(10f64.to_radians(), 0.0, MAX, 0.0, 0.01);
        }
        assert!(later < first && later >= -FULL_RUDDER, "{first} then {later}");
        let mut yawing = d;
        assert!(yawing.step(10f64.to_radians(), 0.0, MAX, -5f64.to_radians(), 0.01) > later, "damped by the yaw rate");
        let mut wide = Decrab::default();
        assert_eq!(wide.step(40f64.to_radians(), 0.0, MAX, 0.0, 0.01), -FULL_RUDDER);
        // A 40 deg crab is yawed by 15 deg at most: at 25 deg the nose is held.
        let mut held = Decrab::default();
        held.step(40f64.to_radians(), 0.0, MAX, 0.0, 0.01);
        assert!(held.step(25f64.to_radians(), 0.0, MAX, 0.0, 0.01).abs() < 1.0, "held at the slip limit");
        assert_eq!(Decrab::default().step(f64::NAN, 0.0, MAX, 0.0, 0.01), 0.0);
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
