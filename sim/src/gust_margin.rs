//! The airspeed that keeps a gust's angle clear of the stall: the turbulence
//! penetration speed of this aircraft for a measured gust intensity.
//!
//! A vertical gust w adds about w / V to the wing's angle, so a gust of
//! standard deviation `sigma_w` takes the wing from the level trim's angle
//! a_trim(V) to a_trim(V) + k sigma_w / V at k standard deviations. The speed
//! asked for is the lowest V at which that angle stays at or below `alpha_bound`:
//!
//! ```text
//! a_trim(V) + k sigma_w / V <= alpha_bound,   C_L,trimmed(a_trim(V)) = m g / (q_bar(V) S(xi))
//! ```
//!
//! the idea of the design speed for maximum gust intensity V_B (14 CFR 25.335(d):
//! V_B is no less than the stall speed times the square root of the gust load factor,
//! the speed at which the design gust just takes the wing to C_Lmax), with the
//! measured gust in place of the design gust. The trim's angle ignores the thrust's
//! share of the lift (T sin a), which makes it, and the speed asked for, a little high.

use crate::aircraft::Aircraft;
use crate::stall::{level_lift_coefficient, stall_alpha, trimmed_coefficients};

/// Bisection steps on the angle and on the airspeed: 2^-40 of the bracket.
const BISECTION_STEPS: usize = 40;

/// Lowest angle of attack the level trim is searched from, rad.
const ALPHA_SEARCH_MIN_RAD: f64 = -0.2;

/// Angle of attack of steady level flight at `airspeed_mps`, rad (thrust's lift
/// left out), or `None` when the wing's trimmed C_Lmax cannot carry the weight there.
pub fn level_trim_alpha(aircraft: &Aircraft, airspeed_mps: f64, altitude_m: f64, xi: f64) -> Option<f64> {
    let xi = xi.clamp(0.0, 1.0);
    let needed = level_lift_coefficient(aircraft, airspeed_mps, altitude_m, xi);
    let (mut lo, mut hi) = (ALPHA_SEARCH_MIN_RAD, stall_alpha(aircraft, xi));
    if !needed.is_finite() || trimmed_coefficients(aircraft, xi, hi).lift < needed {
        return None;
    }
    for _ in 0..BISECTION_STEPS {
        let mid = 0.5 * (lo + hi);
        if trimmed_coefficients(aircraft, xi, mid).lift < needed {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Some(hi)
}

/// Lowest airspeed in `airspeeds_mps` at which the level trim's angle plus
/// `sigmas` x `sigma_w_mps` / V stays at or below `alpha_bound_rad` (see the module
/// docs); the range's start when it already does, `None` when not even its end does.
pub fn gust_penetration_airspeed(
    aircraft: &Aircraft,
    altitude_m: f64,
    xi: f64,
    alpha_bound_rad: f64,
    (sigma_w_mps, sigmas): (f64, f64),
    airspeeds_mps: std::ops::RangeInclusive<f64>,
) -> Option<f64> {
    let (v_min_mps, v_max_mps) = (*airspeeds_mps.start(), *airspeeds_mps.end());
    let clear =
        |v: f64| level_trim_alpha(aircraft, v, altitude_m, xi).is_some_and(|a| a + sigmas * sigma_w_mps / v <= alpha_bound_rad);
    if !(v_min_mps.is_finite() && v_max_mps.is_finite() && v_min_mps > 0.0 && v_max_mps >= v_min_mps) {
        return None;
    }
    if clear(v_min_mps) {
        return Some(v_min_mps);
    }
    if !clear(v_max_mps) {
        return None;
    }
    let (mut lo, mut hi) = (v_min_mps, v_max_mps);
    for _ in 0..BISECTION_STEPS {
        let mid = 0.5 * (lo + hi);
        if clear(mid) {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    Some(hi)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::stall::stall_speed_1g;

    #[test]
    fn level_trim_alpha_matches_the_trim_and_the_stall() {
        let ac = Aircraft::default_aircraft();
        let t = crate::trim(&ac, 40.0, 5000.0, 0.0, 0.0).unwrap();
        let a = level_trim_alpha(&ac, 40.0, 5000.0, 0.0).unwrap();
        // The thrust's share of the lift is left out: a little above the full trim.
        assert!(a >= t.state.alpha && a - t.state.alpha < 0.5f64.to_radians(), "{a} vs {}", t.state.alpha);
        let vs = stall_speed_1g(&ac, 5000.0, 0.0);
        assert!(level_trim_alpha(&ac, 0.95 * vs, 5000.0, 0.0).is_none());
    }

    #[test]
    fn a_stronger_gust_asks_for_more_airspeed_and_none_asks_for_nothing() {
        let ac = Aircraft::default_aircraft();
        let bound = stall_alpha(&ac, 0.0) - 0.5f64.to_radians();
        let calm = gust_penetration_airspeed(&ac, 5000.0, 0.0, bound, (0.0, 1.0), 40.0..=70.0).unwrap();
        assert_eq!(calm, 40.0);
        let light = gust_penetration_airspeed(&ac, 5000.0, 0.0, bound, (1.3, 1.0), 40.0..=70.0).unwrap();
        let moderate = gust_penetration_airspeed(&ac, 5000.0, 0.0, bound, (2.4, 1.0), 40.0..=70.0).unwrap();
        assert!(40.0 < light && light < moderate && moderate < 70.0, "{light} {moderate}");
        let a = level_trim_alpha(&ac, moderate, 5000.0, 0.0).unwrap();
        assert!((a + 2.4 / moderate - bound).abs() < 1e-6);
        // The long wing trims far below its stall: no margin needed at 40 m/s.
        let long = stall_alpha(&ac, 1.0) - 0.5f64.to_radians();
        assert_eq!(gust_penetration_airspeed(&ac, 5000.0, 1.0, long, (2.4, 1.0), 40.0..=70.0), Some(40.0));
        assert_eq!(gust_penetration_airspeed(&ac, 5000.0, 0.0, bound, (50.0, 1.0), 40.0..=70.0), None);
    }
}
