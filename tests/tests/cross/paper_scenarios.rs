//! The paper's experiments as files, flown on the nonlinear plant by every
//! controller, judged by the scenario's own pass criteria.

use autopilot::control::ControllerKind;
use missions::Scenario;
use morphsim::flight::{FlightSetup, Preset};
use morphsim::summary::summary;
use sim::Aircraft;

fn scenario(name: &str) -> Scenario {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../missions/paper").join(format!("{name}.toml"));
    Scenario::from_file(&path).unwrap()
}

fn fly(name: &str, kinds: &[ControllerKind]) -> morphsim::summary::Summary {
    let sc = scenario(name);
    let aircraft = Aircraft::default_aircraft();
    let setup = FlightSetup::new(&sc, &aircraft, 1, Preset::Default).unwrap();
    let records: Vec<_> = kinds.iter().map(|k| setup.fly(*k).unwrap()).collect();
    summary(&sc, &records)
}

fn assert_passed(s: &morphsim::summary::Summary) {
    for (name, c) in &s.controllers {
        for cr in &c.criteria {
            assert!(cr.passed, "{}: {name} failed {}: {}", s.scenario, cr.name, cr.detail);
        }
        assert!(!c.criteria.is_empty(), "{name} was judged by no criterion");
    }
}

const CLOSED_LOOP: [ControllerKind; 4] = [ControllerKind::Mpc, ControllerKind::Rmpc, ControllerKind::Tube, ControllerKind::Lqr];

#[test]
fn no_disturbance_every_controller_holds_airspeed_and_altitude() {
    let s = fly("no-disturbance", &CLOSED_LOOP);
    assert_passed(&s);
    for c in s.controllers.values() {
        assert!(c.max_abs_dev["airspeed_mps"] < 0.5 && c.max_abs_dev["altitude_m"] < 1.0);
    }
}

#[test]
fn controller_check_passes_for_every_controller_and_fails_open_loop() {
    let s = fly("controller-check", &[CLOSED_LOOP.as_slice(), &[ControllerKind::OpenLoop]].concat());
    for kind in CLOSED_LOOP {
        let c = &s.controllers[kind.as_str()];
        assert!(c.passed, "{kind}: {:?}", c.criteria);
        assert_eq!(c.constraint_violations, 0);
    }
    let open = &s.controllers["open-loop"];
    assert!(!open.passed && open.constraint_violations > 0, "the disturbance is strong enough to need control");
}

#[test]
fn robustness_check_passes_for_every_controller() {
    assert_passed(&fly("robustness-check", &CLOSED_LOOP));
}

#[test]
fn model_check_lpv_agrees_with_the_nonlinear_plant() {
    let s = fly("model-check", &[ControllerKind::OpenLoop]);
    assert_passed(&s);
}

/// A scenario replays bit for bit, gusts included.
#[test]
fn flights_are_deterministic() {
    let mut sc = scenario("controller-check");
    sc.duration_s = 20.0;
    sc.disturbance.push(sim::disturbance::DisturbanceSpec::Gust {
        lift_sigma_n: 40.0,
        drag_sigma_n: 20.0,
        moment_sigma_nm: 30.0,
        correlation_time_s: 0.5,
        start_s: 0.0,
        end_s: f64::INFINITY,
    });
    sc.seed = 42;
    let aircraft = Aircraft::default_aircraft();
    let setup = FlightSetup::new(&sc, &aircraft, 1, Preset::Default).unwrap();
    let a = setup.fly(ControllerKind::Mpc).unwrap();
    let b = setup.fly(ControllerKind::Mpc).unwrap();
    assert_eq!(a.samples.len(), b.samples.len());
    for (x, y) in a.samples.iter().zip(&b.samples) {
        assert_eq!(x.state.to_vector().map(f64::to_bits), y.state.to_vector().map(f64::to_bits));
        assert_eq!(x.disturbance.lift.to_bits(), y.disturbance.lift.to_bits());
    }
}

/// Offset-free control (`offset_free`, `autopilot/src/control/disturbance.rs`): with
/// the disturbance estimate at tau = 0.05 s and Q_V = Q_h = 30, the MPC and the tube
/// MPC hold the paper's controller check and robustness check within 0.3 m/s and
/// 0.5 m, which no controller does with the paper's tuning alone (docs/results.md).
#[test]
fn offset_free_mpc_and_tube_hold_the_papers_checks_to_a_third_of_a_metre_per_second() {
    for name in ["controller-check", "robustness-check"] {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../missions/paper").join(format!("{name}.toml"));
        let text = std::fs::read_to_string(&path).unwrap().replacen(
            "[controller]\n",
            "[controller]\noffset_free = { enabled = true, time_constant_s = 0.05 }\nstate_weight = [30.0, 10.0, 10.0, 10.0, 30.0]\n",
            1,
        );
        let sc = Scenario::from_toml_str(&text, name).unwrap();
        assert!(sc.controller.contains_key("offset_free"), "{name} has a [controller] table");
        let aircraft = Aircraft::default_aircraft();
        let setup = FlightSetup::new(&sc, &aircraft, 1, Preset::Default).unwrap();
        let records: Vec<_> = [ControllerKind::Mpc, ControllerKind::Tube].iter().map(|k| setup.fly(*k).unwrap()).collect();
        let s = summary(&sc, &records);
        assert_passed(&s);
        for (kind, c) in &s.controllers {
            let (dv, dh) = (c.max_abs_dev["airspeed_mps"], c.max_abs_dev["altitude_m"]);
            println!("{name} {kind}: |dV| {dv:.3} m/s, |dh| {dh:.3} m, fallbacks {}", c.solver.fallbacks);
            assert!(dv <= 0.3 && dh <= 0.5, "{name} {kind}: |dV| {dv:.3} m/s, |dh| {dh:.3} m");
            assert_eq!(c.solver.fallbacks, 0, "{name} {kind}");
        }
    }
}
