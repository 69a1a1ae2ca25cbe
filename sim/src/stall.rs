//! Stall: the angle of attack where the lift curve peaks at C_Lmax(xi), the 1 g
//! stall speed, and the speeds the autopilot protects and glides at. The
//! autopilot reads these from here so that plant, trim and limits agree: all of
//! them evaluate the plant's own coefficients ([`crate::poststall`]).
//!
//! Steady flight (q = 0) at angle of attack a needs the elevator that zeroes the
//! moment, de(a) = -C_m,wing(a) / C_mde; the aircraft's lift coefficient there is
//! C_L,wing(a) + C_Lde de(a). With the c.g. ahead of the neutral point de < 0, so
//! the trimmed maximum lift is a little below the wing's C_Lmax.

use crate::aircraft::Aircraft;
use crate::atmosphere::{CEILING_M, FLOOR_M, G0};
use crate::dynamics::{coefficients, density, Coefficients};
use crate::poststall::StallBreaks;

/// Stall angle of attack at shape xi, rad: the peak of the lift curve, where
/// C_L (elevator at zero, no pitch rate) equals C_Lmax.
pub fn stall_alpha(aircraft: &Aircraft, xi: f64) -> f64 {
    StallBreaks::new(aircraft, xi.clamp(0.0, 1.0)).stall_alpha
}

/// Negative stall angle at shape xi, rad: the trough of the lift curve, C_L = C_Lmin.
pub fn stall_alpha_negative(aircraft: &Aircraft, xi: f64) -> f64 {
    StallBreaks::new(aircraft, xi.clamp(0.0, 1.0)).stall_alpha_negative
}

/// Elevator that zeroes the pitching moment at alpha with q = 0, rad.
pub fn moment_trim_elevator(aircraft: &Aircraft, xi: f64, alpha: f64) -> f64 {
    let wing = coefficients(aircraft, xi, 1.0, alpha, 0.0, 0.0);
    -wing.pitch_moment / aircraft.aero_at(xi).cm_elevator
}

/// The coefficients of steady flight at alpha: q = 0, elevator trimming the moment.
pub fn trimmed_coefficients(aircraft: &Aircraft, xi: f64, alpha: f64) -> Coefficients {
    coefficients(aircraft, xi, 1.0, alpha, 0.0, moment_trim_elevator(aircraft, xi, alpha))
}

/// The most lift the aircraft has in steady flight at shape xi: C_L trimmed at the
/// stall angle, the wing's C_Lmax plus the trimming elevator's (negative) share.
pub fn max_trimmed_lift_coefficient(aircraft: &Aircraft, xi: f64) -> f64 {
    let xi = xi.clamp(0.0, 1.0);
    trimmed_coefficients(aircraft, xi, stall_alpha(aircraft, xi)).lift
}

/// 1 g stall speed in level flight at `altitude_m` and shape xi, m/s: the airspeed
/// at which level trim sits at the stall angle. With thrust T along the body axis,
/// T cos a = D and L + T sin a = m g give
/// V_s = sqrt(2 m g / (rho S_w (C_L + C_D tan a_s))), coefficients trimmed at a_s.
/// Whether the engine can supply that thrust is the envelope's question.
pub fn stall_speed_1g(aircraft: &Aircraft, altitude_m: f64, xi: f64) -> f64 {
    let xi = xi.clamp(0.0, 1.0);
    let rho = density(aircraft, altitude_m.clamp(FLOOR_M, CEILING_M));
    let alpha = stall_alpha(aircraft, xi);
    let c = trimmed_coefficients(aircraft, xi, alpha);
    let area = aircraft.wing_area(xi);
    (2.0 * aircraft.mass_kg * G0 / (rho * area * (c.lift + c.drag * alpha.tan()))).sqrt()
}

/// The lift coefficient of level flight at this airspeed, altitude and shape.
pub fn level_lift_coefficient(aircraft: &Aircraft, airspeed_mps: f64, altitude_m: f64, xi: f64) -> f64 {
    let rho = density(aircraft, altitude_m.clamp(FLOOR_M, CEILING_M));
    let qbar_s = 0.5 * rho * airspeed_mps * airspeed_mps * aircraft.wing_area(xi.clamp(0.0, 1.0));
    aircraft.mass_kg * G0 / qbar_s
}

/// The steepest bank of a level turn that keeps `stall_margin` x the stall speed,
/// rad: the turn needs C_L = C_L,level / cos(phi), so phi <= acos(m^2 C_L,level /
/// C_Lmax); zero where even level flight is inside the margin.
pub fn stall_limited_bank_rad(aircraft: &Aircraft, airspeed_mps: f64, altitude_m: f64, xi: f64, stall_margin: f64) -> f64 {
    let cl_level = level_lift_coefficient(aircraft, airspeed_mps, altitude_m, xi);
    let ratio = stall_margin * stall_margin * cl_level / aircraft.aero.cl_max;
    if ratio < 1.0 {
        ratio.acos()
    } else {
        0.0
    }
}

/// The steepest bank of a level turn flown at an angle of attack at or below
/// `alpha_max_rad`, rad: the lift coefficient trimmed there (the elevator's own lift
/// in it) over the level turn's need, phi <= acos(C_L,level / C_L(alpha_max));
/// zero where level flight needs more.
pub fn alpha_limited_bank_rad(aircraft: &Aircraft, airspeed_mps: f64, altitude_m: f64, xi: f64, alpha_max_rad: f64) -> f64 {
    let xi = xi.clamp(0.0, 1.0);
    let c = aircraft.aero_at(xi);
    let elevator = -(c.cm0 + c.cm_alpha * alpha_max_rad) / c.cm_elevator;
    let cl_limit = crate::dynamics::coefficients(aircraft, xi, airspeed_mps, alpha_max_rad, 0.0, elevator).lift;
    let ratio = level_lift_coefficient(aircraft, airspeed_mps, altitude_m, xi) / cl_limit;
    if ratio > 0.0 && ratio < 1.0 {
        ratio.acos()
    } else {
        0.0
    }
}

/// The steady zero-thrust glide of best lift-to-drag ratio.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BestGlide {
    pub airspeed_mps: f64,
    pub alpha_rad: f64,
    /// Trimmed C_L / C_D.
    pub lift_to_drag: f64,
    /// Flight-path angle, rad (negative: descending), tan(gamma) = -C_D / C_L.
    pub flight_path_angle_rad: f64,
    /// Sink rate, m/s (positive down).
    pub sink_rate_mps: f64,
}

/// Best glide at `altitude_m` and shape xi: the angle of attack (between zero lift
/// and the stall) of maximum trimmed C_L / C_D, and the airspeed where lift carries
/// m g cos(gamma) there. Elevator travel is not checked (the trim's question).
pub fn best_glide(aircraft: &Aircraft, altitude_m: f64, xi: f64) -> BestGlide {
    glide_at_peak(aircraft, altitude_m, xi, |c| c.lift / c.drag)
}

/// Minimum-sink glide at `altitude_m` and shape xi: the angle of attack of maximum
/// trimmed C_L^3 / C_D^2 (the sink rate V sin(-gamma) goes as C_D / C_L^1.5), slower
/// and flatter-sinking than [`best_glide`], which flies farther.
pub fn min_sink_glide(aircraft: &Aircraft, altitude_m: f64, xi: f64) -> BestGlide {
    glide_at_peak(aircraft, altitude_m, xi, |c| c.lift.max(0.0).powi(3) / (c.drag * c.drag))
}

/// The shape of best glide at `altitude_m`: the xi in 0..1 of the largest trimmed
/// L / D, with its glide ([`best_glide`]); the scan's step is [`GLIDE_SHAPE_STEP`].
pub fn best_glide_shape(aircraft: &Aircraft, altitude_m: f64) -> (f64, BestGlide) {
    let n = (1.0 / GLIDE_SHAPE_STEP).round() as usize;
    (0..=n).map(|i| i as f64 / n as f64).fold((0.0, best_glide(aircraft, altitude_m, 0.0)), |best, xi| {
        let g = best_glide(aircraft, altitude_m, xi);
        if g.lift_to_drag > best.1.lift_to_drag {
            (xi, g)
        } else {
            best
        }
    })
}

/// Step of the morphing ratio in [`best_glide_shape`]'s scan.
pub const GLIDE_SHAPE_STEP: f64 = 0.05;

/// The steady zero-thrust glide at the angle of attack (between zero lift and the
/// stall) that maximises `merit` of the trimmed coefficients.
fn glide_at_peak(aircraft: &Aircraft, altitude_m: f64, xi: f64, merit: impl Fn(&Coefficients) -> f64) -> BestGlide {
    let xi = xi.clamp(0.0, 1.0);
    let ratio = |alpha: f64| merit(&trimmed_coefficients(aircraft, xi, alpha));
    let top = stall_alpha(aircraft, xi);
    let bottom = top - 20f64.to_radians();
    // The merit is unimodal between zero lift and the stall: a coarse scan brackets
    // the peak, a golden-section search narrows it to 1e-9 rad.
    let n = 200;
    let step = (top - bottom) / n as f64;
    let best = (0..=n).map(|i| bottom + step * i as f64).fold(bottom, |b, a| if ratio(a) > ratio(b) { a } else { b });
    let (mut lo, mut hi) = ((best - step).max(bottom), (best + step).min(top));
    let golden = 0.5 * (5f64.sqrt() - 1.0);
    while hi - lo > 1e-9 {
        let (a, b) = (hi - golden * (hi - lo), lo + golden * (hi - lo));
        if ratio(a) < ratio(b) {
            lo = a;
        } else {
            hi = b;
        }
    }
    let alpha = 0.5 * (lo + hi);
    let c = trimmed_coefficients(aircraft, xi, alpha);
    let gamma = -(c.drag / c.lift).atan();
    let rho = density(aircraft, altitude_m.clamp(FLOOR_M, CEILING_M));
    let airspeed = (2.0 * aircraft.mass_kg * G0 * gamma.cos() / (rho * aircraft.wing_area(xi) * c.lift)).sqrt();
    BestGlide {
        airspeed_mps: airspeed,
        alpha_rad: alpha,
        lift_to_drag: c.lift / c.drag,
        flight_path_angle_rad: gamma,
        sink_rate_mps: -airspeed * gamma.sin(),
    }
}

/// Best-glide airspeed at `altitude_m` and shape xi, m/s ([`best_glide`]).
pub fn best_glide_airspeed(aircraft: &Aircraft, altitude_m: f64, xi: f64) -> f64 {
    best_glide(aircraft, altitude_m, xi).airspeed_mps
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::trim::{trim, TrimError};

    #[test]
    fn short_wing_stalls_near_the_papers_point() {
        let a = Aircraft::default_aircraft();
        let v_short = stall_speed_1g(&a, 5000.0, 0.0);
        let v_long = stall_speed_1g(&a, 5000.0, 1.0);
        assert!(v_short > 37.0 && v_short < 40.0, "{v_short}");
        assert!(v_long < v_short / 1.35, "{v_long}");
    }

    /// The stall speed is where trim runs out of lift: 1 cm/s above it trims (at
    /// an alpha just below the stall angle), 1 cm/s below it is refused as a stall.
    #[test]
    fn trim_refused_just_below_the_stall_speed_and_accepted_just_above() {
        let a = Aircraft::default_aircraft();
        for xi in [0.0, 0.25, 0.5, 0.75, 1.0] {
            for h in [1000.0, 5000.0, 7000.0] {
                let v = stall_speed_1g(&a, h, xi);
                let t = trim(&a, v + 0.01, h, xi, 0.0).unwrap_or_else(|e| panic!("xi {xi} h {h} at {v} + 1 cm/s: {e}"));
                assert!(t.state.alpha < stall_alpha(&a, xi) && t.state.alpha > stall_alpha(&a, xi) - 0.5f64.to_radians());
                let below = trim(&a, v - 0.01, h, xi, 0.0);
                assert!(matches!(below, Err(TrimError::Stall { .. })), "xi {xi} h {h}: {below:?}");
            }
        }
    }

    /// The best glide is a zero-thrust trim: trimming at its airspeed, 1e-7 rad
    /// shallower than its flight-path angle (so that rounding cannot ask for negative
    /// thrust), needs no throttle, and L/D there beats 1 m/s either side.
    #[test]
    fn best_glide_is_a_zero_thrust_trim() {
        let a = Aircraft::default_aircraft();
        for xi in [0.0, 0.5, 1.0] {
            let g = best_glide(&a, 5000.0, xi);
            let t = trim(&a, g.airspeed_mps, 5000.0, xi, g.flight_path_angle_rad + 1e-7).unwrap();
            assert!(t.controls.throttle.abs() < 1e-5, "xi {xi}: {} %", 100.0 * t.controls.throttle);
            assert!((t.state.alpha - g.alpha_rad).abs() < 1e-6);
            assert!((g.sink_rate_mps - g.airspeed_mps * (1.0 / g.lift_to_drag).atan().sin()).abs() < 1e-9);
            for dv in [-1.0, 1.0] {
                let v = g.airspeed_mps + dv;
                if let Ok(other) = trim(&a, v, 5000.0, xi, g.flight_path_angle_rad) {
                    assert!(other.controls.throttle > 0.0, "xi {xi}: {v} m/s glides flatter than the best glide");
                }
            }
        }
    }

    /// The minimum-sink glide sinks slower than the best glide, flies slower and
    /// glides less far; faster glides sink more (this polar's peak is at or near the
    /// stall, where slower is no glide at all).
    #[test]
    fn min_sink_sinks_slowest() {
        let a = Aircraft::default_aircraft();
        for xi in [0.0, 1.0] {
            let (best, slow) = (best_glide(&a, 1000.0, xi), min_sink_glide(&a, 1000.0, xi));
            assert!(slow.sink_rate_mps < best.sink_rate_mps && slow.airspeed_mps < best.airspeed_mps, "{slow:?} {best:?}");
            assert!(slow.lift_to_drag < best.lift_to_drag && slow.alpha_rad <= stall_alpha(&a, xi));
            for dv in [0.1, 1.0] {
                let g = crate::glide::glide(&a, slow.airspeed_mps + dv, 1000.0, xi).unwrap();
                assert!(g.sink_rate_mps > slow.sink_rate_mps - 1e-6, "xi {xi}: {dv}: {g:?} {slow:?}");
            }
        }
    }

    /// The shape of best glide beats every other shape of the scan's grid and both ends.
    #[test]
    fn best_glide_shape_has_the_largest_lift_to_drag() {
        let a = Aircraft::default_aircraft();
        let (xi, g) = best_glide_shape(&a, 1500.0);
        for other in [0.0, 0.3, 0.6, 1.0] {
            assert!(g.lift_to_drag >= best_glide(&a, 1500.0, other).lift_to_drag, "xi {xi} against {other}");
        }
        assert!(g.lift_to_drag > 1.5 * best_glide(&a, 1500.0, 0.0).lift_to_drag, "{xi}: {g:?}");
    }
}
