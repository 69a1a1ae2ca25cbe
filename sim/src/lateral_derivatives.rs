//! Lateral-directional stability and control derivatives and the inertia
//! tensor of the telescopic-wing aircraft, as functions of the morphing ratio
//! xi, estimated from the geometry.
//!
//! Axes and signs (Etkin & Reid, *Dynamics of Flight*, 3rd ed., 1996, ch. 4-5):
//! x forward, y right, z down; sideslip beta positive with the wind from the
//! right; p positive right wing down, r positive nose right. Rates enter
//! non-dimensionally as p b / (2V), r b / (2V); forces are referred to
//! qbar S(xi), moments to qbar S(xi) b(xi): the reference area and span are the
//! wing's current ones. The derivatives are given in stability axes at the
//! flight's alpha (x along the air velocity's projection on the symmetric plane).
//! Positive aileron rolls right (right aileron up); positive rudder is trailing
//! edge left (side force right, nose left).
//!
//! Wing: constant chord c, span b(xi), rectangular; its 3-D lift slope C_La(xi)
//! is the aircraft's own (Helmbold's formula, [`crate::calibration`]). Strip
//! theory over the current span, each strip with the wing's local lift and drag:
//!
//! ```text
//! a_p     = Helmbold slope at A/2 of the section slope a0       (antisymmetric loading)
//! C_l_p   = -a_p / 6                                            (rolling: d alpha = p y / V)
//! C_l_r   = C_L / 3                                             (yawing: qbar (1 - 2 r y / V))
//! C_n_p   = -(C_L - C_D_alpha) / 6                              (lift tilted by p y / V, drag change)
//! C_n_r   = -C_D / 3
//! C_l_beta = -a_p Gamma / 4                                     (geometric dihedral Gamma)
//! C_l_da  = a_p tau_a c (y2^2 - y1^2) / (S b)                   (ailerons from y1 to y2 = b/2)
//! C_n_da  = -K_ay C_L C_l_da                                    (adverse yaw)
//! ```
//! The rolling wing's loading is antisymmetric, the second spanwise mode of
//! lifting-line theory, whose induced downwash per unit lift is twice the
//! symmetric mode's: its slope is that of a wing of half the aspect ratio
//! (Glauert, *The Elements of Aerofoil and Airscrew Theory*, 1926, ch. XI; for
//! an elliptic wing C_l_p = -(a0 / 8) / (1 + 2 a0 / (pi A))). The section slope a0
//! is recovered from C_La(xi) by inverting Helmbold's formula. The ailerons are
//! on the tips of the sliding panels, a fixed length `aileron_length_m`, so
//! their arm grows with the span. The adverse-yaw factor `K_ay` is the order of
//! the empirical correlations in Nelson, *Flight Stability and Automatic Control*,
//! 2nd ed., 1998, ch. 5.
//!
//! Vertical fin (area S_v, lift slope a_v from Helmbold's formula in its
//! effective aspect ratio, a0 = 2 pi, sidewash and fin efficiency taken as 1),
//! its aerodynamic centre at l_v aft of and z_v above the c.g.; in stability axes
//! at alpha its arm is l = l_v cos(alpha) + z_v sin(alpha) and its height
//! h = z_v cos(alpha) - l_v sin(alpha) (Etkin & Reid sec. 5.3):
//!
//! ```text
//! C_Y_beta = -a_v S_v / S         C_l_beta += -a_v S_v h / (S b)    C_n_beta += a_v S_v l / (S b)
//! C_Y_p    = -2 a_v S_v h / (S b) C_l_p    += -2 a_v S_v h^2 / (S b^2)  C_n_p += 2 a_v S_v l h / (S b^2)
//! C_Y_r    =  2 a_v S_v l / (S b) C_l_r    +=  2 a_v S_v l h / (S b^2)  C_n_r += -2 a_v S_v l^2 / (S b^2)
//! C_Y_dr   = a_v tau_r S_v / S    C_l_dr   =  a_v tau_r S_v h / (S b)   C_n_dr = -a_v tau_r S_v l / (S b)
//! ```
//! Fuselage: Munk's slender-body yawing moment, destabilising,
//! C_n_beta += -2 (k2 - k1) Vol / (S b) (Etkin & Reid sec. 2.3; k2 - k1 = 0.9 for a
//! fineness ratio near 6); its side force (zero for a closed slender body) and its
//! wing-body interference on C_l_beta are neglected.
//!
//! What the span does: every moment derivative referred to S b and every fin
//! term falls with the span (the fin's volume ratio S_v l / (S b) halves and
//! its damping ratio S_v l^2 / (S b^2) falls eightfold from xi = 0 to 1), while
//! the wing's own terms grow dimensionally as b^3: roll damping
//! L_p = qbar S b^2 C_l_p / (2V).
//!
//! Inertia: the fuselage, tail and systems have fixed body-axis inertias; the
//! wing is a fixed inner box, uniform over b_min, and two sliding panels of
//! length L (`sliding_panel_length_m`, by default b_min / 2), each uniform from
//! b/2 - L to b/2, the masses fractions of the aircraft's, so
//! I_wing = m_fixed b_min^2 / 12 + m_sliding (y1^2 + y1 y2 + y2^2) / 3 enters
//! I_xx and I_zz alike (the wing is flat in x-y); I_xz is the body's. Morphing
//! moves no mass along x or z, so I_y is unchanged (as the paper assumes).

use nalgebra::{Matrix3, Matrix4, Vector3};
use serde::{Deserialize, Serialize};

use crate::aircraft::Aircraft;
use crate::atmosphere::G0;
use crate::calibration::{helmbold_lift_slope, helmbold_section_slope};

/// Munk's apparent-mass factor k2 - k1 of a slender fuselage of fineness ratio near 6.
pub const FUSELAGE_APPARENT_MASS_FACTOR: f64 = 0.9;
/// Adverse-yaw factor K_ay in C_n_da = -K_ay C_L C_l_da.
pub const ADVERSE_YAW_FACTOR: f64 = 0.2;
/// Section lift slope of the fin's symmetric aerofoil, per rad (thin-aerofoil theory).
const FIN_SECTION_SLOPE_PER_RAD: f64 = 2.0 * std::f64::consts::PI;

/// The lateral geometry and mass distribution: what the paper does not give,
/// chosen for a 450 kg, 6-12 m span UAV. Every field has a documented default.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LateralGeometry {
    /// Geometric dihedral of the wing, deg.
    pub dihedral_deg: f64,
    /// Length of each aileron, at the tip of its sliding panel, m.
    pub aileron_length_m: f64,
    /// Aileron effectiveness tau_a = d alpha / d delta_a of the strips it spans.
    pub aileron_effectiveness: f64,
    /// Vertical fin area S_v, m^2.
    pub fin_area_m2: f64,
    /// Fin aerodynamic centre aft of the c.g., m.
    pub fin_arm_m: f64,
    /// Fin aerodynamic centre above the body x axis, m.
    pub fin_height_m: f64,
    /// Effective aspect ratio of the fin (end-plated by the fuselage and tailplane).
    pub fin_aspect_ratio: f64,
    /// Rudder effectiveness tau_r = d beta_fin / d delta_r.
    pub rudder_effectiveness: f64,
    /// Fuselage volume, m^3 (Munk's destabilising moment).
    pub fuselage_volume_m3: f64,
    /// Mass of the fixed inner wing box, spread uniformly over span_min_m, as a
    /// fraction of the aircraft's mass.
    pub wing_fixed_mass_fraction: f64,
    /// Mass of both sliding panels together, as a fraction of the aircraft's mass.
    pub wing_sliding_mass_fraction: f64,
    /// Length of each sliding panel, m: it must reach from the tip into the fixed
    /// box at full span, (span_max - span_min) / 2 <= L <= span_min / 2. Absent: the
    /// longest that nests in the fixed box, span_min / 2.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub sliding_panel_length_m: Option<f64>,
    /// Roll inertia of everything but the wing, kg m^2.
    pub body_roll_inertia_kg_m2: f64,
    /// Yaw inertia of everything but the wing, kg m^2.
    pub body_yaw_inertia_kg_m2: f64,
    /// Product of inertia I_xz = sum(m x z) of the body, kg m^2.
    pub body_product_xz_kg_m2: f64,
}

impl Default for LateralGeometry {
    fn default() -> Self {
        Self {
            dihedral_deg: 5.0,
            aileron_length_m: 1.2,
            // A 25 % chord plain flap (Etkin & Reid fig. 2.21, thin-aerofoil theory: 0.6)
            // less its gap and hinge losses.
            aileron_effectiveness: 0.45,
            fin_area_m2: 0.8,
            fin_arm_m: 3.5,
            fin_height_m: 0.5,
            fin_aspect_ratio: 1.6,
            rudder_effectiveness: 0.5,
            fuselage_volume_m3: 1.2,
            // 50 kg and 40 kg of the 450 kg aircraft: a fifth of it is wing, the
            // sliding panels heavy with their tracks and actuators.
            wing_fixed_mass_fraction: 1.0 / 9.0,
            wing_sliding_mass_fraction: 4.0 / 45.0,
            sliding_panel_length_m: None,
            body_roll_inertia_kg_m2: 40.0,
            body_yaw_inertia_kg_m2: 420.0,
            body_product_xz_kg_m2: 10.0,
        }
    }
}

impl LateralGeometry {
    /// Checks every field against the aircraft it belongs to; returns the field and why.
    /// Length of each sliding panel, m (the file's, else span_min / 2).
    pub fn sliding_panel_length(&self, aircraft: &Aircraft) -> f64 {
        self.sliding_panel_length_m.unwrap_or(0.5 * aircraft.span_min_m)
    }

    pub fn validate(&self, aircraft: &Aircraft) -> Result<(), (&'static str, String)> {
        for (field, v) in [
            ("lateral.aileron_length_m", self.aileron_length_m),
            ("lateral.aileron_effectiveness", self.aileron_effectiveness),
            ("lateral.fin_area_m2", self.fin_area_m2),
            ("lateral.fin_arm_m", self.fin_arm_m),
            ("lateral.fin_aspect_ratio", self.fin_aspect_ratio),
            ("lateral.rudder_effectiveness", self.rudder_effectiveness),
            ("lateral.body_roll_inertia_kg_m2", self.body_roll_inertia_kg_m2),
            ("lateral.body_yaw_inertia_kg_m2", self.body_yaw_inertia_kg_m2),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err((field, format!("must be a finite number > 0, got {v}")));
            }
        }
        for (field, v) in [
            ("lateral.fin_height_m", self.fin_height_m),
            ("lateral.fuselage_volume_m3", self.fuselage_volume_m3),
            ("lateral.wing_fixed_mass_fraction", self.wing_fixed_mass_fraction),
            ("lateral.wing_sliding_mass_fraction", self.wing_sliding_mass_fraction),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err((field, format!("must be a finite number >= 0, got {v}")));
            }
        }
        if !(self.dihedral_deg.is_finite() && self.dihedral_deg.abs() <= 15.0) {
            return Err(("lateral.dihedral_deg", format!("must be in [-15, 15] deg, got {}", self.dihedral_deg)));
        }
        if self.aileron_effectiveness > 1.0 || self.rudder_effectiveness > 1.0 {
            return Err(("lateral.aileron_effectiveness", "control effectiveness must be at most 1".into()));
        }
        let (lo, hi) = (0.5 * (aircraft.span_max_m - aircraft.span_min_m), 0.5 * aircraft.span_min_m);
        let l = self.sliding_panel_length(aircraft);
        if !(l.is_finite() && l >= lo - 1e-9 && l <= hi + 1e-9) {
            return Err(("lateral.sliding_panel_length_m", format!("must be in [{lo}, {hi}] m, got {l}")));
        }
        if self.aileron_length_m > l {
            return Err(("lateral.aileron_length_m", format!("must fit on the {l} m sliding panel")));
        }
        if self.wing_fixed_mass_fraction + self.wing_sliding_mass_fraction >= 1.0 {
            return Err(("lateral.wing_sliding_mass_fraction", "the wing must weigh less than the aircraft".into()));
        }
        if self.body_product_xz_kg_m2.abs() >= (self.body_roll_inertia_kg_m2 * self.body_yaw_inertia_kg_m2).sqrt() {
            return Err(("lateral.body_product_xz_kg_m2", "|I_xz| must be below sqrt(I_xx I_zz)".into()));
        }
        Ok(())
    }
}

/// The lateral-directional inertias in body axes, kg m^2.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LateralInertia {
    pub ixx: f64,
    pub izz: f64,
    /// sum(m x z); the tensor's off-diagonal entries are -ixz.
    pub ixz: f64,
}

impl LateralInertia {
    /// The same mass seen in stability axes at `alpha` (x along the air velocity).
    pub fn in_stability_axes(&self, iyy: f64, alpha: f64) -> Self {
        let j = Matrix3::new(self.ixx, 0.0, -self.ixz, 0.0, iyy, 0.0, -self.ixz, 0.0, self.izz);
        let (s, c) = alpha.sin_cos();
        let rot = Matrix3::new(c, 0.0, s, 0.0, 1.0, 0.0, -s, 0.0, c);
        let js = rot * j * rot.transpose();
        Self { ixx: js[(0, 0)], izz: js[(2, 2)], ixz: -js[(0, 2)] }
    }
}

/// Span-wise second moment of the wing's mass about the x (and z) axis, kg m^2.
fn wing_inertia(aircraft: &Aircraft, xi: f64) -> f64 {
    let g = &aircraft.lateral;
    let y2 = 0.5 * aircraft.span(xi);
    let y1 = y2 - g.sliding_panel_length(aircraft);
    let (fixed_kg, sliding_kg) = (g.wing_fixed_mass_fraction * aircraft.mass_kg, g.wing_sliding_mass_fraction * aircraft.mass_kg);
    fixed_kg * aircraft.span_min_m.powi(2) / 12.0 + sliding_kg * (y1 * y1 + y1 * y2 + y2 * y2) / 3.0
}

/// I_xx, I_zz, I_xz in body axes at shape xi.
pub fn inertia(aircraft: &Aircraft, xi: f64) -> LateralInertia {
    let g = &aircraft.lateral;
    let wing = wing_inertia(aircraft, xi);
    LateralInertia { ixx: g.body_roll_inertia_kg_m2 + wing, izz: g.body_yaw_inertia_kg_m2 + wing, ixz: g.body_product_xz_kg_m2 }
}

/// The lateral-directional derivatives at one shape and angle of attack, per rad,
/// rates non-dimensional (p b / 2V, r b / 2V), stability axes.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct LateralDerivatives {
    pub cy_beta: f64,
    pub cy_p: f64,
    pub cy_r: f64,
    pub cl_beta: f64,
    pub cl_p: f64,
    pub cl_r: f64,
    pub cn_beta: f64,
    pub cn_p: f64,
    pub cn_r: f64,
    pub cl_aileron: f64,
    pub cn_aileron: f64,
    pub cy_rudder: f64,
    pub cl_rudder: f64,
    pub cn_rudder: f64,
}

/// The antisymmetric-loading slope a_p of the wing at shape xi, per rad.
pub fn antisymmetric_lift_slope(aircraft: &Aircraft, xi: f64) -> f64 {
    let ar = aircraft.aspect_ratio(xi);
    let a0 = helmbold_section_slope(ar, aircraft.aero_at(xi).cl_alpha);
    helmbold_lift_slope(0.5 * ar, a0)
}

/// The derivatives at shape `xi` and angle of attack `alpha` (rad); the wing's
/// C_L, C_D and dC_D/d alpha are the paper's fits at alpha, C_L held inside
/// [C_Lmin, C_Lmax]. Allocation-free.
pub fn derivatives(aircraft: &Aircraft, xi: f64, alpha: f64) -> LateralDerivatives {
    let g = &aircraft.lateral;
    let c = aircraft.aero_at(xi);
    let cl = (c.cl0 + c.cl_alpha * alpha).clamp(aircraft.aero.cl_min, aircraft.aero.cl_max);
    let cd = c.cd0 + c.cd_alpha * alpha + c.cd_alpha2 * alpha * alpha;
    let cd_alpha = c.cd_alpha + 2.0 * c.cd_alpha2 * alpha;
    let (b, s, chord) = (aircraft.span(xi), aircraft.wing_area(xi), aircraft.mean_chord_m);
    let a_p = antisymmetric_lift_slope(aircraft, xi);
    let y2 = 0.5 * b;
    let y1 = y2 - g.aileron_length_m;
    let cl_aileron = a_p * g.aileron_effectiveness * chord * (y2 * y2 - y1 * y1) / (s * b);

    let a_v = helmbold_lift_slope(g.fin_aspect_ratio, FIN_SECTION_SLOPE_PER_RAD);
    let (sa, ca) = alpha.sin_cos();
    let l = g.fin_arm_m * ca + g.fin_height_m * sa;
    let h = g.fin_height_m * ca - g.fin_arm_m * sa;
    let fin = a_v * g.fin_area_m2 / s;
    let fuselage_cn_beta = -2.0 * FUSELAGE_APPARENT_MASS_FACTOR * g.fuselage_volume_m3 / (s * b);
    let tau_r = g.rudder_effectiveness;
    LateralDerivatives {
        cy_beta: -fin,
        cy_p: -2.0 * fin * h / b,
        cy_r: 2.0 * fin * l / b,
        cl_beta: -a_p * g.dihedral_deg.to_radians() / 4.0 - fin * h / b,
        cl_p: -a_p / 6.0 - 2.0 * fin * h * h / (b * b),
        cl_r: cl / 3.0 + 2.0 * fin * l * h / (b * b),
        cn_beta: fin * l / b + fuselage_cn_beta,
        cn_p: -(cl - cd_alpha) / 6.0 + 2.0 * fin * l * h / (b * b),
        cn_r: -cd / 3.0 - 2.0 * fin * l * l / (b * b),
        cl_aileron,
        cn_aileron: -ADVERSE_YAW_FACTOR * cl * cl_aileron,
        cy_rudder: fin * tau_r,
        cl_rudder: fin * tau_r * h / b,
        cn_rudder: -fin * tau_r * l / b,
    }
}

/// The roll-subsidence time constant of the single-degree-of-freedom roll,
/// tau = -I_xx / (qbar S b^2 C_l_p / (2V)), s, at airspeed `airspeed_mps`, density
/// `rho` and angle of attack `alpha` (stability-axis I_xx and C_l_p).
pub fn roll_time_constant_s(aircraft: &Aircraft, xi: f64, airspeed_mps: f64, rho: f64, alpha: f64) -> f64 {
    let d = derivatives(aircraft, xi, alpha);
    let ixx = inertia(aircraft, xi).in_stability_axes(aircraft.pitch_inertia_kg_m2, alpha).ixx;
    let b = aircraft.span(xi);
    let qbar_s = 0.5 * rho * airspeed_mps * airspeed_mps * aircraft.wing_area(xi);
    -ixx / (qbar_s * b * b * d.cl_p / (2.0 * airspeed_mps))
}

/// The linearised lateral-directional equations about steady level flight
/// (Etkin & Reid eq. 4.9,19 in stability axes, theta_0 = 0), state
/// [beta, p, r, phi]: `x' = A x`. Moments are solved for the rates with I_xz
/// (the primed derivatives).
pub fn lateral_matrix(aircraft: &Aircraft, xi: f64, airspeed_mps: f64, rho: f64, alpha: f64) -> Matrix4<f64> {
    let d = derivatives(aircraft, xi, alpha);
    let i = inertia(aircraft, xi).in_stability_axes(aircraft.pitch_inertia_kg_m2, alpha);
    let (b, v, m) = (aircraft.span(xi), airspeed_mps, aircraft.mass_kg);
    let qs = 0.5 * rho * v * v * aircraft.wing_area(xi);
    let rate = b / (2.0 * v);
    // Dimensional side force per unit of beta, p, r, and moments likewise.
    let y = Vector3::new(qs * d.cy_beta, qs * d.cy_p * rate, qs * d.cy_r * rate);
    let roll = Vector3::new(d.cl_beta, d.cl_p * rate, d.cl_r * rate) * qs * b;
    let yaw = Vector3::new(d.cn_beta, d.cn_p * rate, d.cn_r * rate) * qs * b;
    let det = i.ixx * i.izz - i.ixz * i.ixz;
    let lp = (roll * i.izz + yaw * i.ixz) / det;
    let np = (yaw * i.ixx + roll * i.ixz) / det;
    Matrix4::new(
        y[0] / (m * v),
        y[1] / (m * v),
        y[2] / (m * v) - 1.0,
        G0 / v,
        lp[0],
        lp[1],
        lp[2],
        0.0,
        np[0],
        np[1],
        np[2],
        0.0,
        0.0,
        1.0,
        0.0,
        0.0,
    )
}

/// The three lateral modes of [`lateral_matrix`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LateralModes {
    /// Roll subsidence eigenvalue, 1/s (negative: it subsides).
    pub roll_per_s: f64,
    /// Spiral eigenvalue, 1/s (positive: a slow divergence).
    pub spiral_per_s: f64,
    /// Dutch roll natural frequency, rad/s, and damping ratio.
    pub dutch_roll_rad_s: f64,
    pub dutch_roll_damping: f64,
}

/// The modes of `a`, or `None` when its eigenvalues are not one complex pair and two
/// real roots (an oscillatory roll-spiral coupling, outside what this names).
pub fn lateral_modes(a: &Matrix4<f64>) -> Option<LateralModes> {
    let eig = a.complex_eigenvalues();
    let mut reals = [0.0; 4];
    let (mut n_real, mut pair) = (0, None);
    for e in eig.iter() {
        if e.im.abs() < 1e-9 {
            reals[n_real] = e.re;
            n_real += 1;
        } else if e.im > 0.0 {
            pair = Some(*e);
        }
    }
    let pair = pair?;
    if n_real != 2 {
        return None;
    }
    let (roll, spiral) = if reals[0].abs() > reals[1].abs() { (reals[0], reals[1]) } else { (reals[1], reals[0]) };
    let wn = pair.norm();
    Some(LateralModes { roll_per_s: roll, spiral_per_s: spiral, dutch_roll_rad_s: wn, dutch_roll_damping: -pair.re / wn })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn paper_trim_alpha(a: &Aircraft, xi: f64) -> f64 {
        crate::trim::trim(a, 40.0, 5000.0, xi, 0.0).unwrap().state.alpha
    }

    /// The signs every conventional, stable aircraft has, at both ends of the morph
    /// and between, at the paper's trim.
    #[test]
    fn signs_are_those_of_a_stable_aircraft() {
        let a = Aircraft::default_aircraft();
        for i in 0..=10 {
            let xi = f64::from(i) / 10.0;
            let d = derivatives(&a, xi, paper_trim_alpha(&a, xi));
            assert!(d.cl_p < 0.0, "xi {xi}: roll damping {d:?}");
            assert!(d.cn_beta > 0.0, "xi {xi}: weathercock stability {d:?}");
            assert!(d.cl_beta < 0.0, "xi {xi}: dihedral effect {d:?}");
            assert!(d.cn_r < 0.0 && d.cy_beta < 0.0, "xi {xi}: yaw damping, side force {d:?}");
            assert!(d.cl_r > 0.0, "xi {xi}: the advancing wing lifts more {d:?}");
            assert!(d.cl_aileron > 0.0 && d.cn_aileron < 0.0, "xi {xi}: aileron rolls right with adverse yaw {d:?}");
            assert!(d.cn_rudder < 0.0 && d.cy_rudder > 0.0, "xi {xi}: rudder {d:?}");
        }
    }

    /// |C_l_p| is a_p / 6 plus the fin's share, so it grows with the aspect ratio as
    /// the lifting-line slope does; I_xx grows with the sliding panels' arm squared.
    #[test]
    fn roll_damping_and_inertia_follow_the_span() {
        let a = Aircraft::default_aircraft();
        let g = &a.lateral;
        let (d0, d1) = (derivatives(&a, 0.0, 0.1), derivatives(&a, 1.0, 0.1));
        let wing = |xi: f64| -antisymmetric_lift_slope(&a, xi) / 6.0;
        assert!(d1.cl_p < d0.cl_p, "more span, more aspect ratio, steeper slope: {} {}", d0.cl_p, d1.cl_p);
        for (xi, d) in [(0.0, d0), (1.0, d1)] {
            assert!((d.cl_p - wing(xi)).abs() < 0.01 * wing(xi).abs(), "the fin adds under 1 %: {} vs {}", d.cl_p, wing(xi));
        }
        // The antisymmetric slope against Prandtl's, a0 / (1 + 2 a0 / (pi A)) (the
        // elliptic wing's C_l_p is a fifth of it less, -a_p / 8): Helmbold's lies below
        // Prandtl's at low aspect ratio, by under 10 % on this wing, and the section
        // slope is recovered as the calibration's 2 pi.
        for xi in [0.0, 1.0] {
            let ar = a.aspect_ratio(xi);
            let a0 = helmbold_section_slope(ar, a.aero_at(xi).cl_alpha);
            assert!((a0 - 2.0 * std::f64::consts::PI).abs() < 0.01, "{a0}");
            let prandtl = a0 / (1.0 + 2.0 * a0 / (std::f64::consts::PI * ar));
            let ratio = antisymmetric_lift_slope(&a, xi) / prandtl;
            assert!(ratio < 1.0 && ratio > 0.9, "xi {xi}: {ratio}");
        }
        // I_xx: body + fixed box + sliding panels from b/2 - L to b/2.
        let expected = |b: f64| {
            let (y2, y1) = (b / 2.0, b / 2.0 - g.sliding_panel_length(&a));
            g.body_roll_inertia_kg_m2
                + g.wing_fixed_mass_fraction * a.mass_kg * 36.0 / 12.0
                + g.wing_sliding_mass_fraction * a.mass_kg * (y1 * y1 + y1 * y2 + y2 * y2) / 3.0
        };
        let (i0, i1) = (inertia(&a, 0.0), inertia(&a, 1.0));
        assert!((i0.ixx - expected(6.0)).abs() < 1e-9 && (i1.ixx - expected(12.0)).abs() < 1e-9);
        assert!(i1.ixx > 3.0 * i0.ixx, "the panels move outboard: {} -> {}", i0.ixx, i1.ixx);
        assert!((i1.izz - i0.izz - (i1.ixx - i0.ixx)).abs() < 1e-9, "the flat wing adds the same to I_zz");
        // Dimensional roll damping grows as b^3 (C_l_p roughly constant) and the
        // inertia as b^2: the long wing's roll subsides faster.
        let rho = crate::dynamics::density(&a, 5000.0);
        let (t0, t1) = (
            roll_time_constant_s(&a, 0.0, 40.0, rho, paper_trim_alpha(&a, 0.0)),
            roll_time_constant_s(&a, 1.0, 40.0, rho, paper_trim_alpha(&a, 1.0)),
        );
        assert!(t0 > 0.0 && t1 > 0.0 && t1 < t0, "{t0} s -> {t1} s");
        // The aileron's arm grows with the span.
        assert!(d1.cl_aileron * a.span(1.0) * a.wing_area(1.0) > 2.0 * d0.cl_aileron * a.span(0.0) * a.wing_area(0.0));
    }

    /// The lateral modes at the paper's trim: a fast roll subsidence (the one-degree
    /// roll's time constant to within 10 %), a dutch roll inside MIL-F-8785C's Level 1
    /// for flight phases B and C (damping at least 0.08, frequency at least 0.4 rad/s)
    /// and a slow spiral. At the paper's point the short wing flies at C_L 1.4, where
    /// the advancing wing's extra lift (C_l_r = C_L / 3) outweighs the dihedral: the
    /// spiral diverges, doubling in more than MIL-F-8785C's Level 3 floor of 4 s, and
    /// more slowly as the span (and with it the dihedral's lever) grows.
    #[test]
    fn lateral_modes_are_those_of_a_flyable_aircraft() {
        let a = Aircraft::default_aircraft();
        let rho = crate::dynamics::density(&a, 5000.0);
        let mut last_doubling_s = 0.0;
        for i in 0..=10 {
            let xi = f64::from(i) / 10.0;
            let alpha = paper_trim_alpha(&a, xi);
            let m = lateral_modes(&lateral_matrix(&a, xi, 40.0, rho, alpha)).expect("one pair, two real roots");
            let tau = roll_time_constant_s(&a, xi, 40.0, rho, alpha);
            assert!(m.roll_per_s < 0.0 && (-1.0 / m.roll_per_s / tau - 1.0).abs() < 0.1, "xi {xi}: {m:?} vs tau {tau}");
            assert!(m.dutch_roll_damping > 0.08 && m.dutch_roll_rad_s > 0.4, "xi {xi}: {m:?}");
            assert!(m.spiral_per_s.abs() < 0.1 * m.roll_per_s.abs(), "xi {xi}: the spiral is the slow mode {m:?}");
            let doubling_s = if m.spiral_per_s > 0.0 { std::f64::consts::LN_2 / m.spiral_per_s } else { f64::INFINITY };
            assert!(doubling_s > 4.0 && doubling_s > last_doubling_s, "xi {xi}: spiral {m:?}");
            last_doubling_s = doubling_s;
        }
    }

    #[test]
    fn bad_geometry_is_named() {
        let mut a = Aircraft::default_aircraft();
        a.lateral.sliding_panel_length_m = Some(1.0);
        assert_eq!(a.lateral.validate(&a).unwrap_err().0, "lateral.sliding_panel_length_m");
        a.lateral = LateralGeometry { fin_area_m2: f64::NAN, ..LateralGeometry::default() };
        assert_eq!(a.lateral.validate(&a).unwrap_err().0, "lateral.fin_area_m2");
        // Another aircraft's file without a [lateral] table gets defaults that fit it:
        // a 40 kg wing of 3 to 5 m.
        let small = Aircraft { mass_kg: 40.0, span_min_m: 3.0, span_max_m: 5.0, lateral: LateralGeometry::default(), ..a };
        assert_eq!(small.lateral.validate(&small), Ok(()));
        assert!((small.lateral.sliding_panel_length(&small) - 1.5).abs() < 1e-12);
    }
}
