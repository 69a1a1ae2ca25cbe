//! The radius a loiter circle is flown at, as ArduPlane's
//! `AP_L1_Control::loiter_radius`: the asked radius widened at altitude so the
//! turn stays as gentle in true airspeed as it was at sea level, and never
//! tighter than the turn the loiter bank limit allows at the target airspeed.
//!
//! ```text
//! n      = EAS2TAS^2                         (TAS^2 / EAS^2 = rho_0 / rho)
//! R_sl   = V_EAS^2 / (g tan(bank_loiter))    (the sea-level turn at the bank limit)
//! R      = r n                 if bank_loiter = 0, V_EAS = 0 or R_sl > r
//!        = max(R_sl n, r)      otherwise     (= max(V_TAS^2 / (g tan bank), r))
//! ```
//! `bank_loiter` is `NAVL1_LIM_BANK` (ArduPlane's default 0: the plain altitude
//! scaling). Pure, no allocation.

use sim::atmosphere::G0;

/// ArduPlane's sanity limit on `NAVL1_LIM_BANK`, rad.
const LOITER_BANK_MAX_RAD: f64 = 89.0 * std::f64::consts::PI / 180.0;

/// What the loiter radius rule needs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LoiterScaling {
    /// True over equivalent airspeed at the altitude flown (1 at sea level).
    pub eas2tas: f64,
    /// The target airspeed as an equivalent airspeed, m/s (0: none).
    pub target_airspeed_eas_mps: f64,
    /// Bank limit of the circle at the target airspeed, rad (0: scale with altitude only).
    pub bank_limit_rad: f64,
}

impl Default for LoiterScaling {
    /// Sea level, no bank limit: the asked radius as it is.
    fn default() -> Self {
        Self { eas2tas: 1.0, target_airspeed_eas_mps: 0.0, bank_limit_rad: 0.0 }
    }
}

/// The radius to fly for an asked loiter `radius_m` (> 0), m.
pub fn loiter_radius(radius_m: f64, scaling: &LoiterScaling) -> f64 {
    let eas2tas = if scaling.eas2tas.is_finite() && scaling.eas2tas > 0.0 { scaling.eas2tas } else { 1.0 };
    let eas2tas_sq = eas2tas * eas2tas;
    let bank = if scaling.bank_limit_rad.is_finite() { scaling.bank_limit_rad.clamp(0.0, LOITER_BANK_MAX_RAD) } else { 0.0 };
    let speed = if scaling.target_airspeed_eas_mps.is_finite() { scaling.target_airspeed_eas_mps.max(0.0) } else { 0.0 };
    let lateral_accel_sea_level = bank.tan() * G0;
    if bank == 0.0 || speed == 0.0 || lateral_accel_sea_level == 0.0 {
        return radius_m * eas2tas_sq;
    }
    let sea_level_radius = speed * speed / lateral_accel_sea_level;
    if sea_level_radius > radius_m {
        // The asked radius cannot be flown at sea level either: scale it plainly.
        radius_m * eas2tas_sq
    } else {
        (sea_level_radius * eas2tas_sq).max(radius_m)
    }
}

/// [`loiter_radius`] of a signed radius (negative: counter-clockwise), sign kept.
pub fn signed_loiter_radius(radius_m: f64, scaling: &LoiterScaling) -> f64 {
    loiter_radius(radius_m.abs(), scaling).copysign(radius_m)
}

/// True over equivalent airspeed in air of `density_kgpm3` (1 for a density that is none).
pub fn eas2tas(density_kgpm3: f64) -> f64 {
    let ratio = sim::atmosphere::equivalent_airspeed_in(1.0, density_kgpm3);
    if ratio.is_finite() && ratio > 0.0 {
        1.0 / ratio
    } else {
        1.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// ISA at 5000 m: rho = 0.7361 kg/m^3 (ICAO table), so EAS2TAS^2 = 1.2250 / 0.7361.
    #[test]
    fn scales_with_density_at_altitude() {
        let n = 1.2250 / 0.7361;
        assert!((eas2tas(0.7361).powi(2) - n).abs() < 1e-3, "{}", eas2tas(0.7361));
        assert!((eas2tas(sim::atmosphere::sea_level_density()) - 1.0).abs() < 1e-12);
        assert_eq!(eas2tas(f64::NAN), 1.0);
        let scaling = LoiterScaling { eas2tas: eas2tas(0.7361), ..LoiterScaling::default() };
        assert!((loiter_radius(400.0, &scaling) - 400.0 * n).abs() < 0.5);
        assert_eq!(loiter_radius(400.0, &LoiterScaling::default()), 400.0);
        assert!((signed_loiter_radius(-400.0, &scaling) + 400.0 * n).abs() < 0.5, "counter-clockwise stays so");
    }

    /// With a bank limit: the turn at that bank and the target's true airspeed, or
    /// the asked radius when that is wider; the plain scaling when even sea level
    /// cannot fly the asked one.
    #[test]
    fn a_bank_limit_bounds_the_turn() {
        let bank = 30f64.to_radians();
        let scaling = LoiterScaling { eas2tas: 1.3, target_airspeed_eas_mps: 30.0, bank_limit_rad: bank };
        // Sea level: 900 / (9.80665 tan 30) = 158.96 m; at altitude x 1.69 = 268.6 m.
        let turn = 900.0 / (G0 * bank.tan()) * 1.69;
        assert!((loiter_radius(200.0, &scaling) - turn).abs() < 1e-9);
        assert_eq!(loiter_radius(300.0, &scaling), 300.0);
        assert!((loiter_radius(100.0, &scaling) - 169.0).abs() < 1e-9);
        let bad = LoiterScaling { eas2tas: f64::NAN, target_airspeed_eas_mps: f64::INFINITY, bank_limit_rad: f64::NAN };
        assert_eq!(loiter_radius(400.0, &bad), 400.0);
    }
}
