//! The automatic span schedule is safe where the other tests fly: the paper's
//! scenarios, the gust scenarios and the takeoff and landing missions, flown with
//! `MORPH_MODE` 1 (the scenario's own `[[morph]]` ramps dropped: the schedule
//! chooses the span), by every controller each lists that the autopilot flies.
//! No flight may stall (`no_stall`), leave the model's validity (`stays_valid`) or
//! end early; most flights morph (the schedule is in the loop, not idle).

use autopilot::control::ControllerKind;
use autopilot::vehicle::{names, MorphMode};
use missions::Scenario;
use morphsim::flight::{Ending, FlightSetup, Preset};
use sim::Aircraft;

const SCENARIOS: [&str; 15] = [
    "paper/controller-check",
    "paper/model-check",
    "paper/no-disturbance",
    "paper/robustness-check",
    "robust/controller-check-offset-free",
    "robust/paper-point-gust-light",
    "robust/paper-point-gust-moderate",
    "robust/paper-point-gust-moderate-offset-free",
    "robust/paper-point-periodic-100",
    "robust/paper-point-periodic-120",
    "robust/robustness-check-offset-free",
    "examples/takeoff",
    "examples/takeoff-short-span",
    "examples/circuit-land",
    "examples/climb-and-loiter",
];

#[test]
fn no_automatic_morph_stalls_or_leaves_validity() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../missions");
    let aircraft = Aircraft::default_aircraft();
    let mut failures = Vec::new();
    let (mut flown, mut morphed) = (0, 0);
    for name in SCENARIOS {
        let mut sc = Scenario::from_file(&root.join(format!("{name}.toml"))).unwrap();
        sc.morph.clear();
        sc.params.insert(names::MORPH_MODE.into(), 1.0);
        let kinds: Vec<ControllerKind> = sc
            .controllers
            .iter()
            .map(|c| c.parse::<ControllerKind>().unwrap())
            .filter(|k| autopilot::pilot::param_for_controller(*k).is_some())
            .collect();
        // model-check is open loop only: the autopilot flies it with the MPC.
        let kinds = if kinds.is_empty() { vec![ControllerKind::Mpc] } else { kinds };
        let setup = FlightSetup::new(&sc, &aircraft, 1, Preset::Default).unwrap();
        for kind in kinds {
            let rec = setup.fly(kind).unwrap();
            flown += 1;
            let verdict = morphsim::summary::summary(&sc, std::slice::from_ref(&rec));
            let criteria = &verdict.controllers[kind.as_str()].criteria;
            let judged = |n: &str| criteria.iter().find(|c| c.name == n).map(|c| (c.passed, c.detail.clone()));
            let xi_range = rec.samples.iter().fold((1.0_f64, 0.0_f64), |(lo, hi), s| (lo.min(s.xi), hi.max(s.xi)));
            let automatic = rec.samples.last().is_some_and(|s| s.morph.mode == MorphMode::Automatic);
            println!("{name} {kind}: xi {:.2}..{:.2}, ending {:?}", xi_range.0, xi_range.1, rec.ending);
            for n in ["no_stall", "stays_valid"] {
                match judged(n) {
                    Some((true, _)) => {}
                    other => failures.push(format!("{name} {kind}: {n} {other:?}")),
                }
            }
            morphed += usize::from(xi_range.1 - xi_range.0 > 0.1);
            if !matches!(rec.ending, Ending::Completed) || !automatic {
                failures.push(format!("{name} {kind}: ending {:?}, automatic {automatic}, xi {xi_range:?}", rec.ending));
            }
        }
    }
    // The paper's point is on the short wing, the schedule's least power on a longer one.
    assert!(flown > 30 && morphed * 2 > flown, "{flown} flights, {morphed} morphed");
    assert!(failures.is_empty(), "{failures:#?}");
}
