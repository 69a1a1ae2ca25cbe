//! Trim: steady flight (V' = a' = q' = 0, q = 0) at a given airspeed,
//! altitude, xi and flight-path angle, solved by Newton's method on
//! (alpha, elevator, throttle); wings level ([`trim`]) or in a steady
//! coordinated turn at bank phi ([`trim_in_turn`]), where the lift must carry
//! the load factor n = 1 / cos(phi). The coefficients are the plant's, past the
//! stall too; a trim needing more lift than the lift curve's peak, or sitting
//! beyond a stall angle, is refused as [`TrimError::Stall`].

use nalgebra::{Matrix3, Vector3};
use thiserror::Error;

use crate::aircraft::Aircraft;
use crate::atmosphere::{self, G0};
use crate::dynamics::{self, idx, Controls, DisturbanceVector, InputVector, State};
use crate::stall;

/// A steady flight condition.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Trim {
    pub xi: f64,
    /// Flight-path angle, rad.
    pub flight_path_angle: f64,
    pub state: State,
    pub controls: Controls,
    /// Total lift coefficient at trim.
    pub lift_coefficient: f64,
}

#[derive(Debug, Error, Clone, PartialEq)]
pub enum TrimError {
    #[error("invalid trim request: {0}")]
    InvalidRequest(String),
    #[error("thrust insufficient: trim needs {required_pct:.1} % throttle (max 100 %)")]
    ThrustInsufficient { required_pct: f64 },
    #[error("descent too steep: trim needs {required_pct:.1} % throttle (min 0 %)")]
    NegativeThrust { required_pct: f64 },
    /// `cl_max` is the aircraft's trimmed C_L at the stall angle: the wing's C_Lmax
    /// plus the (negative) share of the elevator that trims the moment there.
    #[error("lift insufficient: trim needs C_L = {required_cl:.3} above the stall's C_L = {cl_max:.3}")]
    Stall { required_cl: f64, cl_max: f64 },
    #[error("trim angle of attack {alpha_deg:.2} deg is outside the fitted range {min_deg}..{max_deg} deg")]
    AlphaOutOfRange { alpha_deg: f64, min_deg: f64, max_deg: f64 },
    #[error("trim elevator {elevator_deg:.2} deg is outside its travel {min_deg}..{max_deg} deg")]
    ElevatorOutOfRange { elevator_deg: f64, min_deg: f64, max_deg: f64 },
    #[error("trim did not converge (residual {residual:.3e})")]
    NoConvergence { residual: f64 },
}

/// The flight condition a trim is sought at.
#[derive(Clone, Copy)]
struct Condition {
    xi: f64,
    airspeed: f64,
    altitude: f64,
    gamma: f64,
    bank: f64,
}

/// Residuals [V', a', q'] at unknowns z = [alpha, elevator, throttle].
fn residual(aircraft: &Aircraft, c: &Condition, z: &Vector3<f64>) -> Vector3<f64> {
    let (xi, airspeed, altitude, gamma, bank) = (c.xi, c.airspeed, c.altitude, c.gamma, c.bank);
    let x = State { airspeed, alpha: z[0], theta: z[0] + gamma, altitude, bank, ..State::default() }.to_vector();
    let u = InputVector::new(z[1], z[2]);
    let xd = dynamics::derivative(aircraft, xi, &x, &u, &DisturbanceVector::zeros());
    if bank == 0.0 {
        return Vector3::new(xd[idx::AIRSPEED], xd[idx::ALPHA], xd[idx::PITCH_RATE]);
    }
    // Banked, the body pitches at the turn's rate, psi' sin(phi): its pitch damping
    // is in the moment the elevator holds (the point-mass state's q is the banked plane's, 0).
    let mut turning = x;
    turning[idx::PITCH_RATE] = crate::lateral::turn_rate(airspeed, bank) * bank.sin() * (z[0] + gamma).cos();
    let moment = dynamics::derivative(aircraft, xi, &turning, &u, &DisturbanceVector::zeros())[idx::PITCH_RATE];
    Vector3::new(xd[idx::AIRSPEED], xd[idx::ALPHA], moment)
}

/// Newton's method on the residuals from `z`, to 1e-12; an error if it does not converge.
fn newton(aircraft: &Aircraft, cond: &Condition, mut z: Vector3<f64>) -> Result<Vector3<f64>, TrimError> {
    let scale = Vector3::new(1e-7, 1e-7, 1e-7);
    let mut res = residual(aircraft, cond, &z);
    for _ in 0..50 {
        if res.amax() < 1e-12 {
            break;
        }
        let mut jac = Matrix3::zeros();
        for j in 0..3 {
            let mut zp = z;
            let mut zm = z;
            zp[j] += scale[j];
            zm[j] -= scale[j];
            let col = (residual(aircraft, cond, &zp) - residual(aircraft, cond, &zm)) / (2.0 * scale[j]);
            jac.set_column(j, &col);
        }
        let Some(step) = jac.lu().solve(&res) else {
            return Err(TrimError::NoConvergence { residual: res.amax() });
        };
        z -= step;
        if !z.iter().all(|v| v.is_finite()) {
            return Err(TrimError::NoConvergence { residual: f64::INFINITY });
        }
        res = residual(aircraft, cond, &z);
    }
    if res.amax().is_nan() || res.amax() >= 1e-9 {
        return Err(TrimError::NoConvergence { residual: res.amax() });
    }
    Ok(z)
}

/// True if at the stall angle, with the moment trimmed and the thrust that holds the
/// airspeed, lift plus the thrust's normal share falls short of the weight's share.
fn lacks_lift_at_peak(aircraft: &Aircraft, c: &Condition, stall_alpha: f64) -> bool {
    let rho = dynamics::density(aircraft, c.altitude);
    let qbar_s = 0.5 * rho * c.airspeed * c.airspeed * aircraft.wing_area(c.xi);
    let coeff = stall::trimmed_coefficients(aircraft, c.xi, stall_alpha);
    let weight = aircraft.mass_kg * G0;
    let thrust = (qbar_s * coeff.drag + weight * c.gamma.sin()) / stall_alpha.cos();
    (qbar_s * coeff.lift + thrust * stall_alpha.sin()) * c.bank.cos() < weight * c.gamma.cos()
}

/// Wings-level trim at airspeed (m/s), altitude (m), xi and flight-path angle gamma (rad).
pub fn trim(aircraft: &Aircraft, airspeed: f64, altitude: f64, xi: f64, gamma: f64) -> Result<Trim, TrimError> {
    trim_in_turn(aircraft, airspeed, altitude, xi, gamma, 0.0)
}

/// Trim in a steady coordinated turn at bank phi (rad; 0 is wings level): the
/// vertical share of lift, L cos(phi), balances weight, so C_L grows by 1 / cos(phi)
/// and with it alpha, drag and throttle. The stall check is therefore the turn's.
pub fn trim_in_turn(
    aircraft: &Aircraft,
    airspeed: f64,
    altitude: f64,
    xi: f64,
    gamma: f64,
    bank: f64,
) -> Result<Trim, TrimError> {
    if !(airspeed.is_finite() && airspeed > 1.0) {
        return Err(TrimError::InvalidRequest(format!("airspeed {airspeed} m/s must be finite and > 1")));
    }
    let air = atmosphere::isa_offset(altitude, aircraft.isa_offset_k).map_err(|e| TrimError::InvalidRequest(e.to_string()))?;
    if !(0.0..=1.0).contains(&xi) {
        return Err(TrimError::InvalidRequest(format!("xi {xi} must be in [0, 1]")));
    }
    if !(gamma.is_finite() && gamma.abs() < 0.5) {
        return Err(TrimError::InvalidRequest(format!("flight-path angle {gamma} rad must be finite and below 0.5 rad")));
    }
    if !(bank.is_finite() && bank.abs() <= crate::lateral::BANK_ABS_MAX_RAD) {
        return Err(TrimError::InvalidRequest(format!("bank {bank} rad must be finite and at most 75 deg")));
    }
    let cond = Condition { xi, airspeed, altitude, gamma, bank };

    // Initial guess from the linear lift and moment equations with T sin a neglected.
    let c = aircraft.aero_at(xi);
    let qbar_s = 0.5 * air.density * airspeed * airspeed * aircraft.wing_area(xi);
    let cl_needed = aircraft.mass_kg * G0 * gamma.cos() / (qbar_s * bank.cos());
    let alpha0 = (cl_needed - c.cl0) / c.cl_alpha;
    let elevator0 = -(c.cm0 + c.cm_alpha * alpha0) / c.cm_elevator;
    let drag0 = qbar_s * (c.cd0 + c.cd_alpha * alpha0 + c.cd_alpha2 * alpha0 * alpha0);
    let throttle0 = (drag0 + aircraft.mass_kg * G0 * gamma.sin()) / aircraft.available_thrust_n(airspeed, altitude);
    let z = Vector3::new(alpha0, elevator0, throttle0);

    let converged = newton(aircraft, &cond, z);
    let stall_alpha = stall::stall_alpha(aircraft, xi);
    let stall_alpha_negative = stall::stall_alpha_negative(aircraft, xi);
    let stall_error = || TrimError::Stall { required_cl: cl_needed, cl_max: stall::max_trimmed_lift_coefficient(aircraft, xi) };
    let z = match converged {
        Ok(z) => z,
        // No steady state at all: the stall explains it if even the lift curve's
        // peak (with the thrust's normal share) cannot carry the load.
        Err(e) => return Err(if lacks_lift_at_peak(aircraft, &cond, stall_alpha) { stall_error() } else { e }),
    };
    let (alpha, elevator, throttle) = (z[0], z[1], z[2]);
    let state = State { airspeed, alpha, theta: alpha + gamma, altitude, bank, ..State::default() };
    let lift_coefficient = dynamics::coefficients(aircraft, xi, airspeed, alpha, 0.0, elevator).lift;

    // Order matters for the message: stall explains an out-of-range alpha better.
    // A steady state past either stall angle sits on the back of the lift curve.
    if alpha > stall_alpha || alpha < stall_alpha_negative {
        return Err(stall_error());
    }
    if alpha < aircraft.alpha_min() || alpha > aircraft.alpha_max() {
        return Err(TrimError::AlphaOutOfRange {
            alpha_deg: alpha.to_degrees(),
            min_deg: aircraft.aero.alpha_min_deg,
            max_deg: aircraft.aero.alpha_max_deg,
        });
    }
    if elevator < aircraft.elevator_min() || elevator > aircraft.elevator_max() {
        return Err(TrimError::ElevatorOutOfRange {
            elevator_deg: elevator.to_degrees(),
            min_deg: aircraft.actuators.elevator_min_deg,
            max_deg: aircraft.actuators.elevator_max_deg,
        });
    }
    if throttle > 1.0 {
        return Err(TrimError::ThrustInsufficient { required_pct: 100.0 * throttle });
    }
    if throttle < 0.0 {
        return Err(TrimError::NegativeThrust { required_pct: 100.0 * throttle });
    }
    Ok(Trim { xi, flight_path_angle: gamma, state, controls: Controls { elevator, throttle }, lift_coefficient })
}

/// Level trim at the paper's 11 scheduling points.
pub fn trim_table(aircraft: &Aircraft, airspeed: f64, altitude: f64) -> Result<Vec<Trim>, TrimError> {
    crate::paper::xi_grid().iter().map(|&xi| trim(aircraft, airspeed, altitude, xi, 0.0)).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::paper;
    use proptest::prelude::*;

    /// Issue tolerances: 0.05 deg alpha, 0.1 deg elevator, 0.2 % throttle.
    #[test]
    fn default_aircraft_reproduces_paper_trim_curves() {
        let a = Aircraft::default_aircraft();
        for t in trim_table(&a, paper::TRIM_AIRSPEED_MPS, paper::TRIM_ALTITUDE_M).unwrap() {
            let da = (t.state.alpha - paper::alpha_e().eval(t.xi)).to_degrees().abs();
            let de = (t.controls.elevator - paper::elevator_e().eval(t.xi)).to_degrees().abs();
            let dt = (100.0 * t.controls.throttle - paper::throttle_e_pct().eval(t.xi)).abs();
            assert!(da < 0.05 && de < 0.1 && dt < 0.2, "xi {}: {da} deg, {de} deg, {dt} %", t.xi);
            assert!(t.lift_coefficient < a.aero.cl_max);
        }
    }

    #[test]
    fn reports_why_no_trim_exists() {
        let a = Aircraft::default_aircraft();
        assert!(matches!(trim(&a, 30.0, 5000.0, 0.0, 0.0), Err(TrimError::Stall { .. })));
        assert!(matches!(trim(&a, 40.0, 5000.0, 0.5, 0.2), Err(TrimError::ThrustInsufficient { .. })));
        assert!(matches!(trim(&a, 40.0, 5000.0, 1.0, -0.3), Err(TrimError::NegativeThrust { .. })));
        assert!(matches!(trim(&a, f64::NAN, 5000.0, 0.0, 0.0), Err(TrimError::InvalidRequest(_))));
        assert!(matches!(trim(&a, 40.0, 40_000.0, 0.0, 0.0), Err(TrimError::InvalidRequest(_))));
    }

    /// A 30 deg turn needs n = 1.155 g: C_L (and alpha) up by that factor at the same
    /// airspeed, more induced drag and so more throttle; 25 deg at the short wing's
    /// 40 m/s (C_L 1.358 wings level) needs C_L 1.50, beyond the trimmed peak 1.37.
    #[test]
    fn turn_trim_carries_the_load_factor() {
        let a = Aircraft::default_aircraft();
        let phi = 30f64.to_radians();
        let level = trim(&a, 40.0, 5000.0, 1.0, 0.0).unwrap();
        let turn = trim_in_turn(&a, 40.0, 5000.0, 1.0, 0.0, phi).unwrap();
        assert!((turn.lift_coefficient / level.lift_coefficient - 1.0 / phi.cos()).abs() < 0.01);
        assert!(turn.state.alpha > level.state.alpha + 1f64.to_radians());
        assert!(turn.controls.throttle > level.controls.throttle);
        assert_eq!(turn.state.bank, phi);
        assert!(matches!(trim_in_turn(&a, 40.0, 5000.0, 0.0, 0.0, 25f64.to_radians()), Err(TrimError::Stall { .. })));
        assert!(matches!(trim_in_turn(&a, 40.0, 5000.0, 0.0, 0.0, 1.4), Err(TrimError::InvalidRequest(_))));
    }

    proptest! {
        /// Anywhere a trim is found, the state derivative really is zero.
        #[test]
        fn trim_residuals_vanish(v in 28.0f64..60.0, h in 0.0f64..8000.0, xi in 0.0f64..=1.0, gamma_deg in -3.0f64..3.0) {
            let a = Aircraft::default_aircraft();
            if let Ok(t) = trim(&a, v, h, xi, gamma_deg.to_radians()) {
                let xd = dynamics::derivative(&a, xi, &t.state.to_vector(), &t.controls.to_vector(), &DisturbanceVector::zeros());
                prop_assert!(xd[idx::AIRSPEED].abs() < 1e-8);
                prop_assert!(xd[idx::ALPHA].abs() < 1e-8);
                prop_assert!(xd[idx::PITCH_RATE].abs() < 1e-8);
                prop_assert!((xd[idx::ALTITUDE] - v * gamma_deg.to_radians().sin()).abs() < 1e-8);
            }
        }
    }
}
