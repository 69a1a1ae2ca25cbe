//! How the default aircraft is derived: a documented physical basis plus the
//! paper's trim curves in, polynomial aerodynamic coefficients out.
//!
//! The basis fixes mass, inertia, geometry, thrust and the shape-independent
//! derivatives (paper-facts.md, "A consistent aircraft"). The lift-curve slope
//! follows Helmbold's lifting-line formula in the aspect ratio,
//! `C_La = pi AR / (1 + sqrt(1 + (pi AR / a0)^2))`, and drag is a parabolic
//! polar `C_D = C_Dp(xi) + (C_L0 + C_La a)^2 / (pi e AR)`, which expands into
//! the paper's `C_D0 + C_Da a + C_Da2 a^2`. At each xi the three trim
//! equations at (5000 m, 40 m/s) with the paper's a_e, de_e, dt_e are solved
//! for the three unknowns C_L0(xi), C_Dp(xi) and C_m0(xi); every coefficient
//! is then fitted by a polynomial in xi. `morphsim calibrate` writes the
//! result, which is the shipped `sim/aircraft/default.toml`. The post-stall
//! constants ([`crate::poststall`]) are chosen, not calibrated; the rounding is
//! narrow enough that the paper's trim stays on the linear fit.

use crate::aircraft::{ActuatorLimits, AeroCoefficients, Aircraft};
use crate::atmosphere::{self, G0};
use crate::paper;
use crate::poly::Poly;

/// The physical choices behind an aircraft, before calibration.
#[derive(Clone, Debug)]
pub struct CalibrationBasis {
    pub name: String,
    pub mass_kg: f64,
    pub pitch_inertia_kg_m2: f64,
    pub mean_chord_m: f64,
    pub span_min_m: f64,
    pub span_max_m: f64,
    pub max_thrust_n: f64,
    /// 2D section lift slope a0, per rad (thin-aerofoil theory: 2 pi).
    pub section_lift_slope_per_rad: f64,
    /// Span efficiency e of the induced-drag term.
    pub oswald_efficiency: f64,
    pub cl_elevator_per_rad: f64,
    pub cl_pitch_rate: f64,
    pub cm_alpha_per_rad: f64,
    pub cm_elevator_per_rad: f64,
    pub cm_pitch_rate: f64,
    pub cl_max: f64,
    /// Post-stall model ([`crate::poststall`]): C_Lmin, rounding and blend widths (deg),
    /// flat-plate C_D at 90 deg and centre-of-pressure shift (chords).
    pub cl_min: f64,
    pub stall_rounding_deg: f64,
    pub post_stall_blend_deg: f64,
    pub flat_plate_cd_90: f64,
    pub flat_plate_cp_shift_chords: f64,
    pub alpha_min_deg: f64,
    pub alpha_max_deg: f64,
    pub actuators: ActuatorLimits,
    /// Degree of the polynomial fitted to each xi-dependent coefficient.
    pub fit_degree: usize,
}

impl CalibrationBasis {
    /// The project's aircraft: a 450 kg telescopic-wing UAV, 6 m to 12 m span,
    /// 0.9 m chord (paper-facts.md's consistent parameter set).
    pub fn morphsim_default() -> Self {
        Self {
            name: "morphsim telescopic-wing UAV (calibrated to Ren, Wei, Wang 2025, eq. 9-10)".into(),
            mass_kg: 450.0,
            pitch_inertia_kg_m2: 400.0,
            mean_chord_m: 0.9,
            span_min_m: 6.0,
            span_max_m: 12.0,
            max_thrust_n: 1040.0,
            section_lift_slope_per_rad: 2.0 * std::f64::consts::PI,
            oswald_efficiency: 0.8,
            cl_elevator_per_rad: 0.3,
            cl_pitch_rate: 6.0,
            cm_alpha_per_rad: -0.8,
            cm_elevator_per_rad: -1.2,
            cm_pitch_rate: -15.0,
            // The wing's C_Lmax: with the trim elevator's share (about -0.085 at the
            // stall) the trimmed aircraft reaches 1.45 at xi = 0, the C_Lmax that puts
            // the paper's point (40 m/s, 5000 m) at 1.036 x the stall speed, about 1.3
            // deg below the stall angle (paper-facts.md; checked by a test below).
            cl_max: 1.535,
            cl_min: crate::aircraft::DEFAULT_CL_MIN,
            stall_rounding_deg: crate::aircraft::DEFAULT_STALL_ROUNDING_DEG,
            post_stall_blend_deg: crate::aircraft::DEFAULT_POST_STALL_BLEND_DEG,
            flat_plate_cd_90: crate::aircraft::DEFAULT_FLAT_PLATE_CD_90,
            flat_plate_cp_shift_chords: crate::aircraft::DEFAULT_FLAT_PLATE_CP_SHIFT_CHORDS,
            alpha_min_deg: -4.0,
            alpha_max_deg: 12.0,
            actuators: ActuatorLimits {
                elevator_min_deg: -40.0,
                elevator_max_deg: 40.0,
                elevator_rate_max_dps: 60.0,
                throttle_time_constant_s: 0.2,
                morph_rate_max_per_s: 1.0 / 30.0,
                bank_max_deg: crate::aircraft::DEFAULT_BANK_MAX_DEG,
                slip_max_deg: crate::aircraft::DEFAULT_SLIP_MAX_DEG,
                aileron_max_deg: crate::aircraft::DEFAULT_AILERON_MAX_DEG,
                aileron_rate_max_dps: crate::aircraft::DEFAULT_SURFACE_RATE_MAX_DPS,
                rudder_max_deg: crate::aircraft::DEFAULT_RUDDER_MAX_DEG,
                rudder_rate_max_dps: crate::aircraft::DEFAULT_SURFACE_RATE_MAX_DPS,
            },
            fit_degree: 6,
        }
    }

    fn aspect_ratio(&self, xi: f64) -> f64 {
        (self.span_min_m + xi * (self.span_max_m - self.span_min_m)) / self.mean_chord_m
    }

    /// Helmbold's lifting-line lift-curve slope at shape xi, per rad.
    pub fn lift_slope(&self, xi: f64) -> f64 {
        helmbold_lift_slope(self.aspect_ratio(xi), self.section_lift_slope_per_rad)
    }

    /// Induced-drag factor k = 1 / (pi e AR).
    pub fn induced_drag_factor(&self, xi: f64) -> f64 {
        1.0 / (std::f64::consts::PI * self.oswald_efficiency * self.aspect_ratio(xi))
    }
}

/// Helmbold's lifting-line lift-curve slope of an unswept wing of aspect ratio
/// `aspect_ratio` with section slope `section_slope_per_rad`, per rad.
pub fn helmbold_lift_slope(aspect_ratio: f64, section_slope_per_rad: f64) -> f64 {
    let pi_ar = std::f64::consts::PI * aspect_ratio;
    pi_ar / (1.0 + (1.0 + (pi_ar / section_slope_per_rad).powi(2)).sqrt())
}

/// The section slope a0 whose Helmbold slope at `aspect_ratio` is `lift_slope_per_rad`
/// (the inverse of [`helmbold_lift_slope`]), per rad.
pub fn helmbold_section_slope(aspect_ratio: f64, lift_slope_per_rad: f64) -> f64 {
    let pi_ar = std::f64::consts::PI * aspect_ratio;
    pi_ar / ((pi_ar / lift_slope_per_rad - 1.0).powi(2) - 1.0).sqrt()
}

/// One xi's worth of calibrated coefficients.
struct Point {
    cl0: f64,
    cl_alpha: f64,
    cd0: f64,
    cd_alpha: f64,
    cd_alpha2: f64,
    cm0: f64,
}

/// Solves the level-trim equations at (paper altitude, paper airspeed) for
/// C_L0, C_Dp and C_m0 at shape xi, given the paper's trim (alpha, de, dt).
fn calibrate_point(basis: &CalibrationBasis, xi: f64) -> Point {
    let air = atmosphere::isa(paper::TRIM_ALTITUDE_M).expect("paper altitude is inside the ISA range");
    let v = paper::TRIM_AIRSPEED_MPS;
    let area = basis.mean_chord_m * (basis.span_min_m + xi * (basis.span_max_m - basis.span_min_m));
    let qbar_s = 0.5 * air.density * v * v * area;
    let alpha = paper::alpha_e().eval(xi);
    let elevator = paper::elevator_e().eval(xi);
    let thrust = basis.max_thrust_n * paper::throttle_e_pct().eval(xi) / 100.0;

    // a' = 0 at gamma = 0: L + T sin a = m g.  V' = 0: D = T cos a.  q' = 0: C_m = 0.
    let cl_trim = (basis.mass_kg * G0 - thrust * alpha.sin()) / qbar_s;
    let cd_trim = thrust * alpha.cos() / qbar_s;
    let cl_alpha = basis.lift_slope(xi);
    let cl0 = cl_trim - cl_alpha * alpha - basis.cl_elevator_per_rad * elevator;
    let k = basis.induced_drag_factor(xi);
    let wing_cl = cl0 + cl_alpha * alpha;
    let cd_parasite = cd_trim - k * wing_cl * wing_cl;
    let cm0 = -basis.cm_alpha_per_rad * alpha - basis.cm_elevator_per_rad * elevator;
    Point {
        cl0,
        cl_alpha,
        cd0: cd_parasite + k * cl0 * cl0,
        cd_alpha: 2.0 * k * cl0 * cl_alpha,
        cd_alpha2: k * cl_alpha * cl_alpha,
        cm0,
    }
}

/// The calibrated aircraft.
pub fn calibrate(basis: &CalibrationBasis) -> Aircraft {
    // A dense grid so the fit follows the smooth functions between the
    // paper's 11 points, not only at them.
    let grid: Vec<f64> = (0..=100).map(|i| i as f64 / 100.0).collect();
    let points: Vec<Point> = grid.iter().map(|&xi| calibrate_point(basis, xi)).collect();
    let fit = |get: fn(&Point) -> f64| {
        let samples: Vec<(f64, f64)> = grid.iter().zip(&points).map(|(&xi, p)| (xi, get(p))).collect();
        Poly::fit(&samples, basis.fit_degree)
    };
    let mut aircraft = Aircraft {
        isa_offset_k: 0.0,
        name: basis.name.clone(),
        mass_kg: basis.mass_kg,
        pitch_inertia_kg_m2: basis.pitch_inertia_kg_m2,
        mean_chord_m: basis.mean_chord_m,
        span_min_m: basis.span_min_m,
        span_max_m: basis.span_max_m,
        max_thrust_n: basis.max_thrust_n,
        never_exceed_eas_mps: None,
        aero: AeroCoefficients {
            cl0: fit(|p| p.cl0),
            cl_alpha_per_rad: fit(|p| p.cl_alpha),
            cl_elevator_per_rad: Poly::constant(basis.cl_elevator_per_rad),
            cl_pitch_rate: Poly::constant(basis.cl_pitch_rate),
            cd0: fit(|p| p.cd0),
            cd_alpha_per_rad: fit(|p| p.cd_alpha),
            cd_alpha2_per_rad2: fit(|p| p.cd_alpha2),
            cm0: fit(|p| p.cm0),
            cm_alpha_per_rad: Poly::constant(basis.cm_alpha_per_rad),
            cm_elevator_per_rad: Poly::constant(basis.cm_elevator_per_rad),
            cm_pitch_rate: Poly::constant(basis.cm_pitch_rate),
            cl_max: basis.cl_max,
            cl_min: basis.cl_min,
            stall_rounding_deg: basis.stall_rounding_deg,
            post_stall_blend_deg: basis.post_stall_blend_deg,
            flat_plate_cd_90: basis.flat_plate_cd_90,
            flat_plate_cp_shift_chords: basis.flat_plate_cp_shift_chords,
            alpha_min_deg: basis.alpha_min_deg,
            alpha_max_deg: basis.alpha_max_deg,
        },
        actuators: basis.actuators.clone(),
        propulsion: crate::propulsion::ElectricPropulsion::default(),
        lateral: crate::lateral_derivatives::LateralGeometry::default(),
    };
    aircraft.never_exceed_eas_mps = crate::envelope::cs23_never_exceed_eas_mps(&aircraft);
    aircraft
}

/// The text of `sim/aircraft/default.toml`.
pub fn default_aircraft_toml() -> String {
    let aircraft = calibrate(&CalibrationBasis::morphsim_default());
    format!(
        "# morphsim default aircraft. GENERATED by `morphsim calibrate` from\n\
         # sim/src/calibration.rs (CalibrationBasis::morphsim_default); do not edit by hand.\n\
         # Polynomials in xi list coefficients in ascending powers. Angles in rad unless named _deg.\n\n{}",
        aircraft.to_toml_string()
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::aircraft::DEFAULT_AIRCRAFT_TOML;

    /// The shipped file is exactly what the calibration produces: the numbers
    /// are reproducible from code, not hand-copied.
    /// The trimmed C_Lmax and the paper's point against the stall (paper-facts.md).
    #[test]
    fn the_papers_point_sits_just_above_the_stall() {
        let a = Aircraft::default_aircraft();
        let cl = crate::stall::max_trimmed_lift_coefficient(&a, 0.0);
        assert!((cl - 1.45).abs() < 0.005, "trimmed C_Lmax {cl}");
        let ratio = 40.0 / crate::stall::stall_speed_1g(&a, 5000.0, 0.0);
        assert!((ratio - 1.036).abs() < 0.005, "40 m/s is {ratio} x stall");
        let trim = crate::trim::trim(&a, 40.0, 5000.0, 0.0, 0.0).unwrap();
        let below = crate::stall::stall_alpha(&a, 0.0) - trim.state.alpha;
        assert!((below.to_degrees() - 1.3).abs() < 0.15, "{} deg below stall", below.to_degrees());
    }

    #[test]
    fn shipped_default_is_the_calibration_output() {
        let fresh = calibrate(&CalibrationBasis::morphsim_default());
        let shipped = Aircraft::default_aircraft();
        assert_eq!(fresh, shipped, "run `cargo run -- calibrate --write` to regenerate sim/aircraft/default.toml");
        assert_eq!(default_aircraft_toml(), DEFAULT_AIRCRAFT_TOML);
    }

    /// The calibration solves the linear equations, so it holds only if the paper's
    /// trim stays below the stall's break onset at every xi.
    #[test]
    fn papers_trim_is_below_the_break_onset() {
        let a = Aircraft::default_aircraft();
        for i in 0..=100 {
            let xi = i as f64 / 100.0;
            let onset = crate::poststall::StallBreaks::new(&a, xi).onset_alpha;
            assert!(paper::alpha_e().eval(xi) < onset, "xi {xi}: onset {} deg", onset.to_degrees());
        }
    }

    #[test]
    fn helmbold_slope_is_plausible() {
        let b = CalibrationBasis::morphsim_default();
        // AR 6.7 -> about 4.7 per rad; AR 13.3 -> about 5.4 per rad.
        assert!((b.lift_slope(0.0) - 4.68).abs() < 0.02, "{}", b.lift_slope(0.0));
        assert!((b.lift_slope(1.0) - 5.41).abs() < 0.02, "{}", b.lift_slope(1.0));
    }
}
