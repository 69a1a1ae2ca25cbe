//! The served autopilot's gust margin (autopilot/src/pilot/protection/gust.rs) on the
//! short wing at the paper's point, 1.036 x the stall speed, flying into turbulence
//! that worsens (missions/robust/paper-point-turbulence-auto*.toml: light from 10 s,
//! moderate from 30 s, each met as a sharp edge). With the margin the autopilot senses
//! the light turbulence from the measured angle of attack, says so once, and has
//! raised its airspeed before the moderate edge, which then stalls nobody; without it
//! (`STALL_PREVENTION = 0`) the same edge stalls the wing and the verdict says
//! `no_stall` by name. `--nocapture` prints what each flight measured.

use autopilot::control::ControllerKind;
use missions::Scenario;
use morphsim::flight::{Ending, FlightRecord, FlightSetup, Preset};
use sim::events::FlightEvent;
use sim::Aircraft;

const KINDS: [ControllerKind; 3] = [ControllerKind::Mpc, ControllerKind::Tube, ControllerKind::Lqr];
const LIGHT_S: f64 = 10.0;
const MODERATE_S: f64 = 30.0;
const NOTICE: &str = "Turbulence: airspeed raised to";

/// The flight and the scenario verdict's `no_stall` criterion (passed, detail).
fn fly(name: &str, kind: ControllerKind) -> (FlightRecord, bool, String) {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../missions/robust").join(format!("{name}.toml"));
    let sc = Scenario::from_file(&path).unwrap();
    let aircraft = Aircraft::default_aircraft();
    let rec = FlightSetup::new(&sc, &aircraft, 1, Preset::Default).unwrap().fly(kind).unwrap();
    assert!(matches!(rec.ending, Ending::Completed), "{name} {kind}: {:?}", rec.ending);
    let verdict = morphsim::summary::summary(&sc, std::slice::from_ref(&rec));
    let no_stall = verdict.controllers[kind.as_str()].criteria.iter().find(|c| c.name == "no_stall").unwrap().clone();
    (rec, no_stall.passed, no_stall.detail)
}

fn stalls(rec: &FlightRecord) -> usize {
    rec.events.iter().filter(|e| matches!(e, FlightEvent::StallStarted { .. })).count()
}

/// The reference airspeed at `t` s, m/s.
fn reference_airspeed_at(rec: &FlightRecord, t: f64) -> f64 {
    rec.samples.iter().find(|s| s.time_s >= t).map(|s| s.reference[0]).unwrap()
}

#[test]
fn the_margin_is_raised_in_light_turbulence_and_the_moderate_edge_stalls_nobody() {
    for kind in KINDS {
        let (rec, no_stall, detail) = fly("paper-point-turbulence-auto", kind);
        let raised: Vec<_> = rec.notices.notices.iter().filter(|n| n.text.starts_with(NOTICE)).collect();
        let v_moderate = reference_airspeed_at(&rec, MODERATE_S);
        eprintln!(
            "{kind}: {} stalls, {} fallbacks, reference {v_moderate:.1} m/s at {MODERATE_S} s, {:?}",
            stalls(&rec),
            rec.fallbacks,
            raised.iter().map(|n| (n.time_s, n.text.as_str())).collect::<Vec<_>>()
        );
        assert!(no_stall && stalls(&rec) == 0, "{kind}: {detail}");
        // Said once, after the light turbulence began and before the moderate.
        assert_eq!(raised.len(), 1, "{kind}: {:?}", rec.notices.notices);
        assert!(raised[0].time_s > LIGHT_S && raised[0].time_s < MODERATE_S, "{kind}: {:?}", raised[0]);
        assert!(v_moderate > 42.0, "{kind}: reference {v_moderate} m/s at the moderate edge");
    }
}

#[test]
fn without_the_margin_the_moderate_edge_fails_no_stall_by_name() {
    for kind in KINDS {
        let (rec, no_stall, detail) = fly("paper-point-turbulence-auto-unprotected", kind);
        eprintln!("{kind} unprotected: {detail}");
        assert!(!no_stall && detail.contains("STALL: AoA"), "{kind}: {detail}");
        assert!(!rec.notices.notices.iter().any(|n| n.text.starts_with(NOTICE)), "{kind}: no margin without STALL_PREVENTION");
        // The first stall is the moderate edge's.
        let first = rec.events.iter().find_map(|e| match e {
            FlightEvent::StallStarted { time_s, .. } => Some(*time_s),
            _ => None,
        });
        assert!(first.is_some_and(|t| t >= MODERATE_S), "{kind}: {first:?}");
    }
}
