//! The level-flight envelope as a function of xi and altitude: the airspeed
//! range in which a trim exists (stall or alpha limit below, thrust or alpha
//! limit above). Morphing is what opens the envelope: the short wing stalls
//! near the paper's 40 m/s at 5000 m, the long wing flies down to ~29 m/s.
//! The lower edge is [`crate::stall::stall_speed_1g`] unless thrust runs out first.
//! [`spans`] answers whether given airspeeds are inside with two trims, for checks
//! that must be quick (a command's target); [`speed_range`] finds the edges.
//! [`absolute_ceiling_m`] is the highest altitude with any level trim at one xi, and
//! [`AltitudeEnvelope`] the band from the atmosphere model's floor to the highest
//! ceiling of any xi: the one altitude envelope the autopilot checks targets against.

use crate::aircraft::Aircraft;
use crate::atmosphere::{CEILING_M, FLOOR_M};
use crate::trim::{trim, TrimError};

/// Airspeed bounds of level trim at one (altitude, xi), m/s.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SpeedRange {
    pub min_airspeed: f64,
    pub max_airspeed: f64,
}

const SEARCH_MIN_MPS: f64 = 5.0;
const SEARCH_MAX_MPS: f64 = 200.0;

fn trims(aircraft: &Aircraft, v: f64, altitude: f64, xi: f64, gamma: f64) -> bool {
    trim(aircraft, v, altitude, xi, gamma).is_ok()
}

/// Bisects between a feasible and an infeasible airspeed to 1 mm/s.
fn edge(aircraft: &Aircraft, mut feasible: f64, mut infeasible: f64, altitude: f64, xi: f64, gamma: f64) -> f64 {
    while (feasible - infeasible).abs() > 1e-3 {
        let mid = 0.5 * (feasible + infeasible);
        if trims(aircraft, mid, altitude, xi, gamma) {
            feasible = mid;
        } else {
            infeasible = mid;
        }
    }
    feasible
}

/// The airspeed range of steady flight at flight-path angle `gamma` (rad),
/// or the reason at the best point when there is none.
pub fn speed_range(aircraft: &Aircraft, altitude: f64, xi: f64, gamma: f64) -> Result<SpeedRange, TrimError> {
    // The feasible set is one interval; find a point inside on a coarse grid.
    let mut last_err = None;
    let mut inside = None;
    let mut v = SEARCH_MIN_MPS;
    while v <= SEARCH_MAX_MPS {
        match trim(aircraft, v, altitude, xi, gamma) {
            Ok(_) => {
                inside = Some(v);
                break;
            }
            Err(e) => last_err = Some(e),
        }
        v += 2.5;
    }
    let Some(v0) = inside else {
        return Err(last_err.unwrap_or(TrimError::NoConvergence { residual: f64::NAN }));
    };
    let min_airspeed = edge(aircraft, v0, (v0 - 2.5).max(SEARCH_MIN_MPS - 1.0), altitude, xi, gamma);
    let mut hi = v0;
    while hi < SEARCH_MAX_MPS && trims(aircraft, hi + 2.5, altitude, xi, gamma) {
        hi += 2.5;
    }
    let max_airspeed = if hi >= SEARCH_MAX_MPS { hi } else { edge(aircraft, hi, hi + 2.5, altitude, xi, gamma) };
    Ok(SpeedRange { min_airspeed, max_airspeed })
}

/// Whether steady flight at flight-path angle `gamma` (rad) exists at every
/// airspeed from `low_mps` to `high_mps`, or the trim error at the first end without
/// one. The feasible airspeeds are one interval, so its two ends decide: two trims,
/// where [`speed_range`] searches for both edges with some fifty (a command's target
/// is checked with this as it arrives; the range is for saying why one is refused).
pub fn spans(aircraft: &Aircraft, altitude: f64, xi: f64, gamma: f64, low_mps: f64, high_mps: f64) -> Result<(), TrimError> {
    trim(aircraft, low_mps, altitude, xi, gamma)?;
    if high_mps != low_mps {
        trim(aircraft, high_mps, altitude, xi, gamma)?;
    }
    Ok(())
}

/// Altitude to which the absolute ceiling is bisected, m.
const CEILING_TOLERANCE_M: f64 = 5.0;

/// Absolute ceiling at shape xi, m AMSL: the highest altitude at which level trim
/// exists at some airspeed (where the band of [`speed_range`] closes), bisected to
/// 5 m; the atmosphere model's top when the aircraft still flies there. `None`
/// when it has no level flight even at the model's floor.
pub fn absolute_ceiling_m(aircraft: &Aircraft, xi: f64) -> Option<f64> {
    let flies = |altitude: f64| speed_range(aircraft, altitude, xi, 0.0).is_ok();
    if !flies(FLOOR_M) {
        return None;
    }
    if flies(CEILING_M) {
        return Some(CEILING_M);
    }
    let (mut low, mut high) = (FLOOR_M, CEILING_M);
    while high - low > CEILING_TOLERANCE_M {
        let mid = 0.5 * (low + high);
        if flies(mid) {
            low = mid;
        } else {
            high = mid;
        }
    }
    Some(low)
}

/// Shapes at which the envelope's ceiling is searched (the span's ends and between).
const CEILING_XI_STEPS: usize = 4;

/// The altitudes the aircraft can hold, m AMSL: from the atmosphere model's floor
/// (below every airfield) to the highest absolute ceiling of any xi. A target in the
/// band may still lack a trim at the xi flown; the trim check says so.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AltitudeEnvelope {
    pub floor_m: f64,
    pub ceiling_m: f64,
}

impl AltitudeEnvelope {
    /// The aircraft's envelope (empty, ceiling at the floor, when it cannot fly level).
    pub fn of(aircraft: &Aircraft) -> Self {
        let ceiling_m = (0..=CEILING_XI_STEPS)
            .filter_map(|i| absolute_ceiling_m(aircraft, i as f64 / CEILING_XI_STEPS as f64))
            .fold(FLOOR_M, f64::max);
        Self { floor_m: FLOOR_M, ceiling_m }
    }

    /// The widest envelope the models cover: the atmosphere model's range.
    pub const fn atmosphere() -> Self {
        Self { floor_m: FLOOR_M, ceiling_m: CEILING_M }
    }

    pub fn contains(&self, altitude_m: f64) -> bool {
        (self.floor_m..=self.ceiling_m).contains(&altitude_m)
    }
}

/// Sea-level xi grid over which the never-exceed speed's V_H is searched.
const NEVER_EXCEED_XI_STEPS: usize = 20;

/// Never-exceed speed, equivalent airspeed m/s, from the aircraft's fastest level
/// flight V_H (full thrust, sea level, the fastest xi) by the CS-23 chain: the design
/// cruising speed V_C taken at its cap 0.9 V_H (CS 23.335(a)), the design dive speed
/// V_D at its minimum 1.25 V_C (CS 23.335(b)), and V_NE = 0.9 V_D (CS 23.1505(a)):
/// V_NE = 1.0125 V_H. The paper gives no structural data; this is the speed a
/// certification-minded designer would placard for an airframe of this performance.
/// `None` when the aircraft has no level flight at sea level.
pub fn cs23_never_exceed_eas_mps(aircraft: &Aircraft) -> Option<f64> {
    let v_h = (0..=NEVER_EXCEED_XI_STEPS)
        .filter_map(|i| speed_range(aircraft, 0.0, i as f64 / NEVER_EXCEED_XI_STEPS as f64, 0.0).ok())
        .map(|r| r.max_airspeed)
        .fold(f64::NAN, f64::max);
    v_h.is_finite().then_some(0.9 * 1.25 * 0.9 * v_h)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn morphing_opens_the_envelope() {
        let a = Aircraft::default_aircraft();
        let short = speed_range(&a, 5000.0, 0.0, 0.0).unwrap();
        let long = speed_range(&a, 5000.0, 1.0, 0.0).unwrap();
        assert!(short.min_airspeed > 38.0 && short.min_airspeed < 40.0, "{short:?}");
        assert!(long.min_airspeed < 29.0, "{long:?}");
        // Edges are real: just inside trims, just outside does not.
        assert!(trim(&a, short.min_airspeed, 5000.0, 0.0, 0.0).is_ok());
        assert!(trim(&a, short.min_airspeed - 0.01, 5000.0, 0.0, 0.0).is_err());
        assert!(trim(&a, long.max_airspeed + 0.01, 5000.0, 1.0, 0.0).is_err());
    }

    /// Two trims agree with the range's search everywhere but within its 1 mm/s
    /// bisection tolerance of an edge.
    #[test]
    fn spans_agrees_with_the_speed_range() {
        let a = Aircraft::default_aircraft();
        for (altitude, xi) in [(5000.0, 0.0), (5000.0, 0.5), (5000.0, 1.0), (1000.0, 0.3), (8000.0, 0.8)] {
            let r = speed_range(&a, altitude, xi, 0.0).unwrap();
            let mut v = 20.0;
            while v < 90.0 {
                for low in [v, 0.98 * v] {
                    let inside = low >= r.min_airspeed && v <= r.max_airspeed;
                    let near_edge =
                        [low, v].iter().any(|s| (s - r.min_airspeed).abs() < 2e-3 || (s - r.max_airspeed).abs() < 2e-3);
                    if !near_edge {
                        assert_eq!(
                            spans(&a, altitude, xi, 0.0, low, v).is_ok(),
                            inside,
                            "{low}..{v} m/s at {altitude} m, xi {xi}: {r:?}"
                        );
                    }
                }
                v += 0.25;
            }
        }
    }

    /// Level flight exists from the model's floor (500 m below sea level) up to the
    /// ceiling and not above it, where the motor's power runs out (inside the
    /// atmosphere model at every xi); the envelope's ceiling is the highest of any xi.
    #[test]
    fn flies_from_below_sea_level_to_the_ceiling() {
        let a = Aircraft::default_aircraft();
        for xi in [0.0, 0.5, 1.0] {
            let floor = speed_range(&a, FLOOR_M, xi, 0.0).unwrap();
            assert!(floor.min_airspeed < speed_range(&a, 0.0, xi, 0.0).unwrap().min_airspeed, "{floor:?}");
            let ceiling = absolute_ceiling_m(&a, xi).unwrap();
            assert!(speed_range(&a, ceiling, xi, 0.0).is_ok());
            assert!(ceiling < CEILING_M, "xi {xi}: {ceiling} m");
            // The band closes on full throttle: the power has run out.
            let band = speed_range(&a, ceiling, xi, 0.0).unwrap();
            let v = 0.5 * (band.min_airspeed + band.max_airspeed);
            let throttle = crate::trim::trim(&a, v, ceiling, xi, 0.0).unwrap().controls.throttle;
            assert!(throttle > 0.97, "xi {xi}: {throttle} at {v} m/s, {ceiling} m");
        }
        let env = AltitudeEnvelope::of(&a);
        assert_eq!(env.floor_m, FLOOR_M);
        let highest = [0.0, 0.25, 0.5, 0.75, 1.0].map(|xi| absolute_ceiling_m(&a, xi).unwrap()).into_iter().fold(0.0, f64::max);
        assert_eq!(env.ceiling_m, highest);
        assert!(env.contains(-400.0) && env.contains(env.ceiling_m) && !env.contains(env.ceiling_m + 1.0));
    }

    /// V_NE sits just above the fastest level flight, and the shipped aircraft carries it.
    #[test]
    fn never_exceed_speed_follows_the_fastest_level_flight() {
        let a = Aircraft::default_aircraft();
        let vne = cs23_never_exceed_eas_mps(&a).unwrap();
        let fastest = (0..=10).map(|i| speed_range(&a, 0.0, i as f64 / 10.0, 0.0).unwrap().max_airspeed).fold(0.0, f64::max);
        assert!(vne > fastest && vne < 1.02 * fastest, "V_NE {vne} against V_H {fastest}");
        assert_eq!(a.never_exceed_eas_mps(), vne);
    }
}
