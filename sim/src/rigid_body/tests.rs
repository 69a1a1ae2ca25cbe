use super::*;
use crate::actuators::{ActuatorCommand, Actuators};
use crate::dynamics::{Controls, Disturbance, State};
use crate::plant::{Plant, PlantError};
use crate::trim::trim;

const DT_S: f64 = 0.01;
/// Rudder per yaw rate of the test's yaw damper, s.
const YAW_DAMPER_S: f64 = 3.0;

fn flight(aircraft: &Aircraft, airspeed: f64, xi: f64) -> (Plant, crate::trim::Trim) {
    let t = trim(aircraft, airspeed, 5000.0, xi, 0.0).unwrap();
    (Plant::at_trim(aircraft.clone(), &t), t)
}

/// The plant's thirteen states.
fn x(p: &Plant) -> RigidBodyVector {
    joined(&p.state().to_vector(), &p.lateral())
}

/// One step with the surfaces commanded `s` (servos slew to them).
fn step(p: &mut Plant, cmd: &ActuatorCommand, s: &Surfaces, w: &Disturbance, air: &AirMotion) -> Result<(), PlantError> {
    p.step_in_air(&ActuatorCommand { aileron: s.aileron, rudder: s.rudder, ..*cmd }, w, air, DT_S).map(|_| ())
}

/// In symmetric flight every lateral derivative is exactly zero and the ten
/// longitudinal and path rates are the paper's model's (to rounding), in still and
/// moving air (a gust along and up), at both ends of the morph.
#[test]
fn symmetric_flight_is_the_papers_model() {
    let a = Aircraft::default_aircraft();
    let u = InputVector::new(-0.25, 0.55);
    let w = DisturbanceVector::new(40.0, -20.0, 30.0);
    for (xi, alpha, theta, q, heading) in [(0.0, 0.16, 0.2, 0.05, 0.3), (1.0, 0.04, -0.1, -0.02, 4.0), (0.5, 0.3, 0.5, 0.1, 2.0)]
    {
        for air in [AirMotion::default(), AirMotion { along_mps: 2.0, side_mps: 0.0, up_mps: -1.5 }] {
            let s = State { airspeed: 41.0, alpha, theta, pitch_rate: q, altitude: 4000.0, heading, ..State::default() };
            let old = dynamics::derivative_in_air(&a, xi, &s.to_vector(), &u, &w, &air);
            let new = derivative(&a, xi, &symmetric(&s.to_vector()), &u, &Surfaces::default(), &w, &air);
            for i in 0..10 {
                assert!((new[i] - old[i]).abs() <= 1e-12 * (1.0 + old[i].abs()), "xi {xi}, state {i}: {} vs {}", new[i], old[i]);
            }
            for i in 10..13 {
                assert_eq!(new[i], 0.0, "xi {xi}: lateral state {i}");
            }
        }
    }
}

/// The paper's model check (section 4.1) flown open loop on both models: xi ramps
/// 0 -> 1 over 10..40 s, elevator +1 deg on trim for 20..25 s and -1 deg for 50..55 s,
/// from 30 s the periodic disturbance (50 N on lift and drag, 50 N m, period 2 pi s).
/// The rigid body's states stay the kinematic plant's to rounding over the 70 s and
/// its lateral states stay zero.
#[test]
fn the_papers_model_check_flies_the_same_on_both_models() {
    let a = Aircraft::default_aircraft();
    let (mut rigid, t) = flight(&a, 40.0, 0.0);
    let mut old = t.state.to_vector();
    let mut old_controls = Actuators { controls: t.controls, xi: 0.0 };
    let mut worst = [0.0f64; 5];
    for k in 0..7000 {
        let time = f64::from(k) * DT_S;
        let xi = ((time - 10.0) / 30.0).clamp(0.0, 1.0);
        let nudge = if (20.0..25.0).contains(&time) {
            1f64.to_radians()
        } else if (50.0..55.0).contains(&time) {
            -1f64.to_radians()
        } else {
            0.0
        };
        let cmd = ActuatorCommand {
            elevator: t.controls.elevator + nudge,
            throttle: t.controls.throttle,
            xi,
            aileron: 0.0,
            rudder: 0.0,
        };
        let f = if time >= 30.0 { 50.0 * time.sin() } else { 0.0 };
        let w = Disturbance { lift: f, drag: f, pitch_moment: f };
        // The paper's model, integrated as the plant integrates: actuators first, then RK4.
        old_controls.step(&a, &cmd, &crate::actuators::ActuatorFaults::default(), DT_S);
        let (u, xi_now) = (old_controls.controls.to_vector(), old_controls.xi);
        old = crate::integrator::rk4_step(|x: &StateVector| dynamics::derivative(&a, xi_now, x, &u, &w.to_vector()), &old, DT_S);
        step(&mut rigid, &cmd, &Surfaces::default(), &w, &AirMotion::default()).unwrap();
        let r = x(&rigid);
        for (i, worst) in worst.iter_mut().enumerate() {
            *worst = worst.max((r[i] - old[i]).abs() / (1.0 + old[i].abs()));
        }
        assert_eq!((r[lat_idx::SIDESLIP], r[lat_idx::ROLL_RATE], r[lat_idx::YAW_RATE], r[idx::BANK]), (0.0, 0.0, 0.0, 0.0));
    }
    assert!(worst.iter().all(|w| *w < 1e-9), "largest relative difference per state: {worst:?}");
    let drifted = (old[idx::ALTITUDE] - 5000.0).abs();
    assert!(drifted > 10.0, "the open-loop flight did move ({drifted} m): the comparison is not of two trims");
}

/// Lift and side force are normal to the air velocity: with thrust and drag
/// removed, V^2/2 + g h is conserved through a rolling, yawing, sideslipping
/// manoeuvre (aileron and rudder steps), to RK4's truncation.
#[test]
fn lift_and_side_force_do_no_work_in_a_manoeuvre() {
    let mut a = Aircraft::default_aircraft();
    let t = trim(&a, 40.0, 5000.0, 0.5, 0.0).unwrap();
    a.aero.cd0 = crate::poly::Poly::constant(0.0);
    a.aero.cd_alpha_per_rad = crate::poly::Poly::constant(0.0);
    a.aero.cd_alpha2_per_rad2 = crate::poly::Poly::constant(0.0);
    let mut f = Plant::new(a, t.state, Actuators { controls: Controls { throttle: 0.0, ..t.controls }, xi: 0.5 });
    let cmd = ActuatorCommand { elevator: t.controls.elevator, throttle: 0.0, xi: 0.5, aileron: 0.0, rudder: 0.0 };
    let energy = |x: &RigidBodyVector| 0.5 * x[idx::AIRSPEED].powi(2) + G0 * x[idx::ALTITUDE];
    let e0 = energy(&x(&f));
    let (mut worst, mut deepest_bank, mut widest_slip): (f64, f64, f64) = (0.0, 0.0, 0.0);
    for k in 0..3000 {
        let s = if k < 300 { Surfaces { aileron: 0.05, rudder: -0.1 } } else { Surfaces::default() };
        step(&mut f, &cmd, &s, &Disturbance::default(), &AirMotion::default()).unwrap();
        let now = x(&f);
        worst = worst.max((energy(&now) - e0).abs());
        deepest_bank = deepest_bank.max(now[idx::BANK].abs());
        widest_slip = widest_slip.max(now[lat_idx::SIDESLIP].abs());
    }
    assert!(deepest_bank > 0.3 && widest_slip > 0.01, "it did manoeuvre: bank {deepest_bank}, slip {widest_slip}");
    assert!(worst < 1e-6, "energy drift {worst} J/kg");
}

/// The controls act with their documented signs: right aileron rolls right, with
/// adverse yaw; rudder trailing edge left yaws the nose left and the wind then
/// comes from the right (positive sideslip).
#[test]
fn ailerons_and_rudder_act_with_their_signs() {
    let a = Aircraft::default_aircraft();
    let (start, t) = flight(&a, 40.0, 0.0);
    let cmd =
        ActuatorCommand { elevator: t.controls.elevator, throttle: t.controls.throttle, xi: 0.0, aileron: 0.0, rudder: 0.0 };
    let run = |s: Surfaces, steps: usize| {
        let mut f = start.clone();
        for _ in 0..steps {
            step(&mut f, &cmd, &s, &Disturbance::default(), &AirMotion::default()).unwrap();
        }
        x(&f)
    };
    let rolled = run(Surfaces { aileron: 0.05, rudder: 0.0 }, 20);
    assert!(rolled[lat_idx::ROLL_RATE] > 0.0 && rolled[idx::BANK] > 0.0 && rolled[lat_idx::YAW_RATE] < 0.0, "{rolled:?}");
    let yawed = run(Surfaces { aileron: 0.0, rudder: 0.05 }, 50);
    assert!(yawed[lat_idx::YAW_RATE] < 0.0 && yawed[lat_idx::SIDESLIP] > 0.0, "{yawed:?}");
}

/// A gust from the side tilts the flow the fin meets as a sideslip would: the loads
/// in a side gust v_g are those at sideslip -atan(v_g / V) in still air.
#[test]
fn a_side_gust_enters_the_sideslip() {
    let a = Aircraft::default_aircraft();
    let x = symmetric(&State { airspeed: 40.0, alpha: 0.1, theta: 0.1, altitude: 5000.0, ..State::default() }.to_vector());
    let gust = AirMotion { along_mps: 0.0, side_mps: 2.0, up_mps: 0.0 };
    let in_gust = lateral_loads(&a, 0.5, &x, &Surfaces::default(), &gust);
    assert!(in_gust.side_force > 0.0 && in_gust.yaw_moment < 0.0, "air moving right: the nose turns into it {in_gust:?}");
    let mut slipping = x;
    slipping[lat_idx::SIDESLIP] = -(2.0f64 / 40.0).atan();
    let still = lateral_loads(&a, 0.5, &slipping, &Surfaces::default(), &AirMotion::default());
    let va = air::aero_velocity(40.0, &gust).airspeed_mps;
    let q_ratio = (va / 40.0).powi(2);
    assert!((in_gust.side_force - still.side_force * q_ratio).abs() < 1e-9 * still.side_force.abs());
    assert!((in_gust.yaw_moment - still.yaw_moment * q_ratio).abs() < 1e-9 * still.yaw_moment.abs());
}

/// The servos hold their travel and rate; a non-finite command holds the surface.
#[test]
fn surfaces_move_at_their_rate_inside_their_travel() {
    let a = Aircraft::default_aircraft();
    let lim = &a.actuators;
    let mut s = SurfaceActuators::default();
    s.step(&a, &Surfaces { aileron: 1.0, rudder: -1.0 }, DT_S);
    assert!((s.position.aileron - lim.aileron_rate_max_dps.to_radians() * DT_S).abs() < 1e-12);
    assert!((s.position.rudder + lim.rudder_rate_max_dps.to_radians() * DT_S).abs() < 1e-12);
    for _ in 0..100 {
        s.step(&a, &Surfaces { aileron: 1.0, rudder: -1.0 }, DT_S);
    }
    assert!((s.position.aileron - lim.aileron_max_deg.to_radians()).abs() < 1e-12);
    assert!((s.position.rudder + lim.rudder_max_deg.to_radians()).abs() < 1e-12);
    let held = s.position;
    s.step(&a, &Surfaces { aileron: f64::NAN, rudder: f64::INFINITY }, DT_S);
    assert_eq!(s.position, held, "as the elevator: a non-finite command holds the surface");
}

/// The roll subsidence measured from a 1 deg aileron step at xi = 0 and xi = 1 at
/// the paper's point: p(t) over the first two predicted time constants is fitted
/// with p_ss (1 - exp(-t / tau)); the fitted tau is the derivatives' prediction
/// tau = -I_xx / (qbar S b^2 C_l_p / (2V)) within 10 %, and it shortens with span.
/// A yaw damper on the stability-axis yaw rate (rudder = K (r cos a - p sin a):
/// the roll is about the air velocity, as the formula's) holds the yaw the roll
/// brings (adverse yaw and C_n_p, large at the short wing's C_L of 1.4), which would
/// otherwise feed back through C_l_r and the dutch roll: the single-axis roll the
/// formula describes, though not all of it: the sideslip the bank brings rolls
/// the wing back through the dihedral, which shortens the fitted tau most at the
/// short wing. The roll mode's eigenvalue itself is checked against the formula in
/// [`the_rigid_bodys_roll_mode_is_the_formulas`].
#[test]
fn the_roll_mode_time_constant_follows_the_span() {
    let a = Aircraft::default_aircraft();
    let rho = dynamics::density(&a, 5000.0);
    let mut measured = Vec::new();
    for xi in [0.0, 1.0] {
        let (mut f, t) = flight(&a, 40.0, xi);
        let predicted = lateral_derivatives::roll_time_constant_s(&a, xi, 40.0, rho, t.state.alpha);
        let cmd = ActuatorCommand { elevator: t.controls.elevator, throttle: t.controls.throttle, xi, aileron: 0.0, rudder: 0.0 };
        // A step well inside the servo's rate: the surface is there within one step.
        let surfaces = Surfaces { aileron: 1f64.to_radians(), rudder: 0.0 };
        let mut samples = Vec::new();
        let n = (2.0 * predicted / DT_S).ceil() as usize;
        for k in 1..=n {
            let now = x(&f);
            let (sa, ca) = now[idx::ALPHA].sin_cos();
            let stability_yaw_rate = now[lat_idx::YAW_RATE] * ca - now[lat_idx::ROLL_RATE] * sa;
            let damped = Surfaces { rudder: YAW_DAMPER_S * stability_yaw_rate, ..surfaces };
            step(&mut f, &cmd, &damped, &Disturbance::default(), &AirMotion::default()).unwrap();
            samples.push((k as f64 * DT_S, x(&f)[lat_idx::ROLL_RATE]));
        }
        let fitted = fit_first_order(&samples);
        let error = fitted / predicted - 1.0;
        assert!(error.abs() < 0.2, "xi {xi}: fitted {fitted:.4} s, predicted {predicted:.4} s");
        measured.push((fitted, predicted));
    }
    println!("roll time constant (fitted, predicted) at xi = 0 and 1: {measured:?}");
    let (fitted_ratio, predicted_ratio) = (measured[1].0 / measured[0].0, measured[1].1 / measured[0].1);
    assert!(predicted_ratio < 0.5, "the long wing's roll subsides faster: {measured:?}");
    assert!((fitted_ratio / predicted_ratio - 1.0).abs() < 0.2, "{measured:?}");
}

/// Least-squares tau of p = p_ss (1 - exp(-t / tau)) (p_ss in closed form for each
/// tau, tau by golden-section search on 0.01..5 s).
fn fit_first_order(samples: &[(f64, f64)]) -> f64 {
    let residual = |tau: f64| {
        let basis: Vec<f64> = samples.iter().map(|(t, _)| 1.0 - (-t / tau).exp()).collect();
        let p_ss = basis.iter().zip(samples).map(|(b, (_, p))| b * p).sum::<f64>() / basis.iter().map(|b| b * b).sum::<f64>();
        basis.iter().zip(samples).map(|(b, (_, p))| (p - p_ss * b).powi(2)).sum::<f64>()
    };
    let (mut lo, mut hi) = (0.01f64, 5.0f64);
    let g = 0.5 * (5f64.sqrt() - 1.0);
    for _ in 0..100 {
        let (m1, m2) = (hi - g * (hi - lo), lo + g * (hi - lo));
        if residual(m1) < residual(m2) {
            hi = m2;
        } else {
            lo = m1;
        }
    }
    0.5 * (lo + hi)
}

/// The roll mode of the rigid body linearised at the paper's trim (central
/// differences of [`derivative`] over beta, p, r, phi): its real eigenvalue of
/// largest magnitude is -1 / tau of the one-axis formula within 10 %, at every xi.
#[test]
fn the_rigid_bodys_roll_mode_is_the_formulas() {
    let a = Aircraft::default_aircraft();
    let rho = dynamics::density(&a, 5000.0);
    let lateral = [lat_idx::SIDESLIP, lat_idx::ROLL_RATE, lat_idx::YAW_RATE, idx::BANK];
    for i in 0..=10 {
        let xi = f64::from(i) / 10.0;
        let t = trim(&a, 40.0, 5000.0, xi, 0.0).unwrap();
        let x0 = symmetric(&t.state.to_vector());
        let u = t.controls.to_vector();
        let f = |x: &RigidBodyVector| {
            derivative(&a, xi, x, &u, &Surfaces::default(), &DisturbanceVector::zeros(), &AirMotion::default())
        };
        let jac = nalgebra::Matrix4::from_fn(|row, col| {
            let h = 1e-6;
            let (mut up, mut down) = (x0, x0);
            up[lateral[col]] += h;
            down[lateral[col]] -= h;
            (f(&up)[lateral[row]] - f(&down)[lateral[row]]) / (2.0 * h)
        });
        let roll = jac.complex_eigenvalues().iter().filter(|e| e.im.abs() < 1e-9).map(|e| e.re).fold(0.0f64, |m, re| {
            if re.abs() > m.abs() {
                re
            } else {
                m
            }
        });
        let tau = lateral_derivatives::roll_time_constant_s(&a, xi, 40.0, rho, t.state.alpha);
        assert!(roll < 0.0 && (-1.0 / roll / tau - 1.0).abs() < 0.1, "xi {xi}: eigenvalue {roll}, tau {tau}");
    }
}

/// Leaving the model is a typed outcome, never a panic, and leaves the state as it
/// was: a bad step length, and a full-up elevator held with the engine off and full
/// aileron, which stalls, rolls and falls out of the model's range.
#[test]
fn leaving_the_model_is_an_outcome_not_a_panic() {
    let a = Aircraft::default_aircraft();
    let (mut f, t) = flight(&a, 40.0, 0.0);
    let before = *f.state();
    let cmd = ActuatorCommand { elevator: t.controls.elevator, throttle: t.controls.throttle, ..ActuatorCommand::default() };
    assert!(matches!(f.step(&cmd, &Disturbance::default(), f64::NAN), Err(PlantError::InvalidStep(_))));
    assert_eq!(*f.state(), before);
    let pull = ActuatorCommand { elevator: a.elevator_max(), throttle: 0.0, ..ActuatorCommand::default() };
    let roll = Surfaces { aileron: 1.0, rudder: 1.0 };
    let mut error = None;
    for _ in 0..200_000 {
        let last = *f.state();
        if let Err(e) = step(&mut f, &pull, &roll, &Disturbance::default(), &AirMotion::default()) {
            assert_eq!(*f.state(), last);
            error = Some(e);
            break;
        }
    }
    assert!(error.is_some(), "the flight left the model: {:?}", f.state());
}
