//! The LPV model against the nonlinear plant for small perturbations about
//! trim, at fixed xi (the regime the model was derived for).

use sim::dynamics::{DisturbanceVector, InputVector, LonVector};
use sim::integrator::rk4_step;
use sim::lpv::LpvModel;
use sim::{ActuatorCommand, Aircraft, Disturbance, Plant, State};

/// Flies both models from the same perturbed start for 20 s and returns
/// (peak |nonlinear deviation|, peak |nonlinear - LPV|) per state.
fn compare(xi: f64, dx0: LonVector, degree: usize) -> (LonVector, LonVector) {
    let aircraft = Aircraft::default_aircraft();
    let fit = LpvModel::fit(&aircraft, 40.0, 5000.0, degree).unwrap();
    let trim = sim::trim(&aircraft, 40.0, 5000.0, xi, 0.0).unwrap();
    let start = State { downrange: 0.0, ..trim.state.with_lon(&(trim.state.lon() + dx0)) };
    let mut plant = Plant::new(aircraft, start, sim::Actuators { controls: trim.controls, xi });
    let cmd =
        ActuatorCommand { elevator: trim.controls.elevator, throttle: trim.controls.throttle, xi, aileron: 0.0, rudder: 0.0 };
    let mut dx = dx0;
    let (mut peak, mut err) = (LonVector::zeros(), LonVector::zeros());
    for _ in 0..2000 {
        plant.step(&cmd, &Disturbance::default(), 0.01).unwrap();
        dx = rk4_step(|d| fit.model.derivative(xi, d, &InputVector::zeros(), &DisturbanceVector::zeros()), &dx, 0.01);
        let nl = plant.state().lon() - trim.state.lon();
        peak = peak.zip_map(&nl, |p, v| p.max(v.abs()));
        err = err.zip_map(&(nl - dx), |e, v| e.max(v.abs()));
    }
    (peak, err)
}

/// Bound: the LPV error stays below 5 % of the response's own peak in every
/// state, for a 1 m/s, 0.5 deg alpha perturbation (a linear model's error
/// grows with the square of the perturbation; 5 % leaves room for the
/// affine fit's own residual of about 0.4 %). At xi = 0 the paper's trim lies
/// 0.27 deg below the stall angle and 0.013 deg below the lift curve's break
/// onset: +0.5 deg is a stall, not a small perturbation, so there the start is
/// 0.2 m/s and 0.1 deg nose down (its short-period overshoot still reaches the
/// rounded top of the lift curve).
#[test]
fn lpv_tracks_small_perturbations() {
    for (xi, dv_mps, dalpha_deg) in [(0.0, 0.2, -0.1), (0.35, 1.0, 0.5), (0.7, 1.0, 0.5), (1.0, 1.0, 0.5)] {
        let dx0 = LonVector::new(dv_mps, f64::to_radians(dalpha_deg), 0.0, 0.0, 0.0);
        let (peak, err) = compare(xi, dx0, 1);
        for i in 0..5 {
            assert!(err[i] < 0.05 * peak[i].max(1e-9), "xi {xi}, state {i}: error {} vs peak {}", err[i], peak[i]);
        }
    }
}

/// The cubic fit is at least as good as the affine one.
#[test]
fn higher_degree_fit_is_no_worse() {
    let dx0 = LonVector::new(1.0, 0.5f64.to_radians(), 0.0, 0.0, 0.0);
    let (_, e1) = compare(0.35, dx0, 1);
    let (_, e3) = compare(0.35, dx0, 3);
    assert!(e3.norm() <= e1.norm() * 1.001, "{} vs {}", e3.norm(), e1.norm());
}
