//! The example missions (`missions/examples/*.toml`) flown headless in AUTO by
//! the autopilot with the tube MPC (the default controller) in the loop, judged
//! by their own pass criteria and by what the flight record shows.

use autopilot::control::ControllerKind;
use missions::Scenario;
use morphsim::flight::{FlightRecord, FlightSetup, Preset};
use morphsim::summary::summary;
use sim::Aircraft;

fn fly(name: &str) -> (Scenario, FlightRecord) {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../missions/examples").join(format!("{name}.toml"));
    let mut sc = Scenario::from_file(&path).unwrap();
    // Every integration step in the record (the morph's end to 0.01 s).
    sc.integration.output_step_s = sc.integration.step_s;
    let aircraft = Aircraft::default_aircraft();
    let record = FlightSetup::new(&sc, &aircraft, 1, Preset::Default).unwrap().fly(ControllerKind::Mpc).unwrap();
    let s = summary(&sc, std::slice::from_ref(&record));
    for c in s.controllers.values() {
        assert!(c.criteria.len() >= 4, "judged by the file's criteria");
        for cr in &c.criteria {
            assert!(cr.passed, "{name}: {} failed: {}", cr.name, cr.detail);
        }
    }
    (sc, record)
}

#[test]
fn rectangle_with_morph_speed_change_and_jump() {
    let (_, rec) = fly("rectangle-morph");
    let seqs: Vec<u16> = rec.reached.iter().map(|r| r.seq).collect();
    // Items 1-5 twice (DO_JUMP repeats once), then the jump itself completes.
    assert_eq!(seqs, vec![0, 1, 2, 3, 4, 5, 1, 2, 3, 4, 5, 6]);
    let morph_at = rec.reached.iter().find(|r| r.seq == 3).unwrap().time_s;
    let full_span = rec.samples.iter().find(|s| s.xi >= 1.0 - 1e-9).expect("the morph ran").time_s;
    // The morph actuator takes 30 s from xi = 0 to 1.
    assert!((full_span - morph_at - 30.0).abs() < 0.1, "morph from {morph_at} s to {full_span} s");
    let last = rec.samples.last().unwrap();
    assert!(last.state.bank > 0.2, "circling at the end (clockwise): bank {}", last.state.bank);
    // Measured: altitude 4997.0..5002.0 m and airspeed 44.4..46.9 m/s through the
    // turns (the file's bands are 5 m and 2 m/s around 5000 m and 45 m/s).
    let worst_h = rec.samples.iter().filter(|s| s.time_s > 40.0).map(|s| (s.state.altitude - 5000.0).abs()).fold(0.0, f64::max);
    assert!(worst_h < 4.0, "{worst_h}");
}

#[test]
fn climb_loiter_turns_and_return_to_launch() {
    let (_, rec) = fly("climb-and-loiter");
    let seqs: Vec<u16> = rec.reached.iter().map(|r| r.seq).collect();
    assert_eq!(seqs, vec![0, 1, 2, 3, 4], "every item completes, RTL last");
    let at = |seq: u16| rec.reached.iter().find(|r| r.seq == seq).unwrap().time_s;
    // Two turns of a 500 m circle at 40 m/s take 2 x 78.5 s once the circle is captured.
    let loiter_s = at(3) - at(2);
    assert!(loiter_s > 157.0 && loiter_s < 260.0, "loiter took {loiter_s} s");
    let top = rec.samples.iter().map(|s| s.state.altitude).fold(0.0, f64::max);
    assert!((top - 5100.0).abs() < 2.0, "climbed to the waypoint's 5100 m: {top}");
    // RTL ends the mission circling home on the 400 m default loiter.
    let last = rec.samples.last().unwrap();
    let r = last.state.north.hypot(last.state.east);
    assert!(at(4) < 500.0 && (r - 400.0).abs() < 20.0, "RTL at {} s, then {r} m from home", at(4));
}

/// `no_failsafe` fails, naming the failsafe, when the engine quits mid-mission:
/// the autopilot declares the engine failure and glides.
#[test]
fn no_failsafe_criterion_fails_on_an_engine_failure() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../missions/examples/climb-and-loiter.toml");
    let text = std::fs::read_to_string(&path).unwrap();
    let text = format!("{text}\n[[fault]]\nat_s = 20.0\nkind = \"throttle_loss\"\n");
    let sc = Scenario::from_toml_str(&text, "engine-out.toml").unwrap();
    let record =
        FlightSetup::new(&sc, &Aircraft::default_aircraft(), 1, Preset::Default).unwrap().fly(ControllerKind::Mpc).unwrap();
    let s = summary(&sc, std::slice::from_ref(&record));
    let c = &s.controllers["mpc"];
    let failsafe = c.criteria.iter().find(|cr| cr.name.ends_with("no_failsafe")).expect("criterion judged");
    assert!(!failsafe.passed && failsafe.detail.contains("engine failure"), "{failsafe:?}");
    assert!(record.engine_failed_at_s.unwrap() > 20.0);
}

/// A 10 m/s wind across the circuit: the air mass drifts, the guidance (which sees
/// the ground position) corrects, every waypoint is still reached within the file's
/// distance, and the ground track is not the calm one.
#[test]
fn the_circuit_in_a_crosswind_still_reaches_every_waypoint() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../missions/examples/rectangle-morph.toml");
    let text = std::fs::read_to_string(&path).unwrap();
    let windy = format!("{text}\n[wind]\nspeed_mps = 10.0\nfrom_deg = 270.0\n");
    let fly = |text: &str| {
        let sc = Scenario::from_toml_str(text, &path.display().to_string()).unwrap();
        let rec =
            FlightSetup::new(&sc, &Aircraft::default_aircraft(), 1, Preset::Default).unwrap().fly(ControllerKind::Mpc).unwrap();
        (summary(&sc, std::slice::from_ref(&rec)), rec)
    };
    let (s, windy_rec) = fly(&windy);
    let c = &s.controllers["mpc"];
    let reached = c.criteria.iter().find(|cr| cr.name.ends_with("waypoints_reached")).unwrap();
    assert!(reached.passed, "{reached:?}");
    let (_, calm) = fly(&text);
    let at_end = |r: &FlightRecord| {
        let last = r.samples.last().unwrap();
        (last.state.north, last.state.east)
    };
    let (a, b) = (at_end(&windy_rec), at_end(&calm));
    assert!((a.0 - b.0).hypot(a.1 - b.1) > 50.0, "the wind moved the track: {a:?} vs {b:?}");
}
