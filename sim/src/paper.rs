//! The paper's published trim curves, eq. (9)-(10), at h = 5000 m and
//! V = 40 m/s, with the signs restored as explained in paper-facts.md. They are
//! calibration targets and test references, not part of the model.

use crate::poly::Poly;

/// Trim condition of the paper's curves: altitude, m.
pub const TRIM_ALTITUDE_M: f64 = 5000.0;
/// Trim condition of the paper's curves: airspeed, m/s.
pub const TRIM_AIRSPEED_MPS: f64 = 40.0;

/// a_e(xi), rad (theta_e = a_e at level trim).
pub fn alpha_e() -> Poly {
    Poly(vec![0.1655, -0.2282, 0.1626, -0.0546])
}

/// de_e(xi), rad. The leading sign is not recoverable from the text; negative is assumed.
pub fn elevator_e() -> Poly {
    Poly(vec![-0.2687, -0.0969, -0.0254, -0.0071])
}

/// dt_e(xi), percent.
pub fn throttle_e_pct() -> Poly {
    Poly(vec![54.9813, -75.5495, 79.9797, -31.4718])
}

/// The 11 scheduling points of the paper, xi = 0, 0.1, ..., 1.
pub fn xi_grid() -> [f64; 11] {
    std::array::from_fn(|i| i as f64 / 10.0)
}

/// The paper's state box (section 4.2), SI: V m/s, alpha rad, theta rad, q rad/s, h m.
/// The paper states them in m/s, deg, deg, deg/s, m.
pub fn state_limits() -> [(f64, f64); 5] {
    [
        (0.0, 60.0),
        ((-4.0f64).to_radians(), 12.0f64.to_radians()),
        ((-10.0f64).to_radians(), 15.0f64.to_radians()),
        ((-10.0f64).to_radians(), 10.0f64.to_radians()),
        (0.0, 5005.0),
    ]
}

/// The paper's input box (section 4.2): elevator rad, throttle fraction (paper: deg, %).
pub fn input_limits() -> [(f64, f64); 2] {
    [((-40.0f64).to_radians(), 40.0f64.to_radians()), (0.0, 1.0)]
}
