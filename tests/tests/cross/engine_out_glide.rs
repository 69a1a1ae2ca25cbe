//! The engine-out glide that lands (`autopilot::pilot::protection::glide`), flown
//! through the vehicle headless from `missions/faults/engine-out-*.toml`:
//!
//! - 40 m up in the climb-out on the short wing: too low to turn, a forced landing
//!   ahead; the touchdown below the gear's limit sink rate, then stopped on the
//!   brakes with the elevator neutral and disarmed;
//! - at 1500 m, 10 km from home: the short wing's best glide does not reach home,
//!   the long wing's does; the autopilot morphs to it, glides home, circles down
//!   and lands within a kilometre of home, below the limit sink rate;
//! - in CRUISE with a rally point nearer than home: the glide goes to it and circles it.

use autopilot::control::ControllerKind;
use missions::Scenario;
use morphsim::flight::{Ending, FlightRecord, FlightSetup, Preset};
use sim::events::FlightEvent;
use sim::ground::GroundSettings;
use sim::Aircraft;

fn fly(name: &str) -> (Scenario, FlightRecord) {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../missions/faults").join(format!("{name}.toml"));
    let sc = Scenario::from_file(&path).unwrap();
    let rec = FlightSetup::new(&sc, &Aircraft::default_aircraft(), 1, Preset::Default).unwrap().fly(ControllerKind::Mpc).unwrap();
    assert!(matches!(rec.ending, Ending::Completed), "{name}: {:?}", rec.ending);
    let verdict = morphsim::summary::summary(&sc, std::slice::from_ref(&rec));
    assert!(verdict.passed, "{name}: {:?}", verdict.controllers["mpc"].criteria);
    (sc, rec)
}

/// The one touchdown (a hard one is also a touchdown event): time, sink rate.
fn touchdown(rec: &FlightRecord) -> (f64, f64) {
    let downs: Vec<_> = rec
        .events
        .iter()
        .filter_map(|e| match *e {
            FlightEvent::Touchdown { time_s, sink_rate_mps, .. } => Some((time_s, sink_rate_mps)),
            _ => None,
        })
        .collect();
    let [one] = downs[..] else { panic!("one touchdown: {downs:?}") };
    one
}

fn said(rec: &FlightRecord, start: &str) -> bool {
    rec.notices.notices.iter().any(|n| n.text.starts_with(start))
}

/// After the touchdown: at rest at the end, the elevator neutral from a second
/// after the touchdown on (the rollout's pitch hold at the rest pitch, no reference
/// below the ground), the throttle idle.
fn rolls_out_on_the_brakes(rec: &FlightRecord, touchdown_s: f64) {
    let end = rec.samples.last().unwrap();
    assert!(end.state.airspeed < 0.1, "still rolling at the end: {:?}", end.state);
    for s in rec.samples.iter().filter(|s| s.time_s > touchdown_s + 1.0) {
        assert!(
            s.elevator.to_degrees().abs() < 1.0 && s.throttle < 1e-3,
            "t {:.2}: elevator {:.1} deg, throttle {}",
            s.time_s,
            s.elevator.to_degrees(),
            s.throttle
        );
    }
    assert!(said(rec, "Auto disarmed"), "{:?}", rec.notices);
}

#[test]
fn engine_failure_in_the_climb_out_lands_ahead_below_the_limit_sink_rate() {
    let (sc, rec) = fly("engine-out-climb-out");
    let fault_s = sc.fault[0].at_s;
    let at_fault = rec.samples.iter().find(|s| s.time_s >= fault_s).unwrap();
    let height = at_fault.state.altitude - rec.home.altitude_amsl_m;
    assert!((35.0..45.0).contains(&height) && at_fault.xi == 0.0, "fault at {height:.1} m, xi {}", at_fault.xi);
    let (t, sink) = touchdown(&rec);
    println!("climb-out: engine lost {height:.1} m up, touchdown at {t:.1} s sinking {sink:.2} m/s");
    assert!(sink < GroundSettings::default().hard_touchdown_sink_mps, "{sink}");
    // Morphing to the best-glide shape (the long wing).
    assert!(rec.samples.iter().any(|s| s.xi_command == 1.0), "no morph to the long wing");
    assert!(said(&rec, "Engine failure") && said(&rec, "Forced landing"), "{:?}", rec.notices);
    rolls_out_on_the_brakes(&rec, t);
}

#[test]
fn engine_failure_far_from_home_glides_home_on_the_long_wing() {
    let (sc, rec) = fly("engine-out-far");
    let a = Aircraft::default_aircraft();
    let fault_s = sc.fault[0].at_s;
    let at_fault = rec.samples.iter().find(|s| s.time_s >= fault_s).unwrap();
    let out_m = at_fault.state.north.hypot(at_fault.state.east);
    let height = at_fault.state.altitude - rec.home.altitude_amsl_m;
    // Home is beyond the short wing's glide and within the long wing's.
    let reach = |xi: f64| height * sim::stall::best_glide(&a, at_fault.state.altitude, xi).lift_to_drag;
    println!("far: {out_m:.0} m out, {height:.0} m up: short wing reaches {:.0} m, long {:.0} m", reach(0.0), reach(1.0));
    assert!((9_500.0..10_500.0).contains(&out_m) && reach(0.0) < out_m && reach(1.0) > out_m);
    assert!(said(&rec, "Glide L/D") && said(&rec, "Glide: over home"), "{:?}", rec.notices);
    let (t, sink) = touchdown(&rec);
    let down = rec.samples.iter().find(|s| s.time_s >= t).unwrap();
    let from_home_m = down.state.north.hypot(down.state.east);
    println!("far: touchdown at {t:.1} s, {from_home_m:.0} m from home, sinking {sink:.2} m/s");
    assert!(sink < GroundSettings::default().hard_touchdown_sink_mps && from_home_m < 1000.0, "{sink} {from_home_m}");
    assert!(rec.samples.iter().filter(|s| s.time_s > fault_s + 60.0 && s.time_s < t).all(|s| s.xi > 0.99));
    rolls_out_on_the_brakes(&rec, t);
}

/// In CRUISE at the paper's point, 4 km north of home, a rally point 1.5 km
/// ahead: the engine lost, the glide goes to the rally point (nearer than home),
/// announces it, and circles over it.
#[test]
fn the_glide_turns_to_the_nearer_rally_point_and_circles_it() {
    use autopilot::vehicle::{names, CommandOutcome, Home, Vehicle, VehicleCommand};
    use missions::{GeoPoint, RallyPoint};
    use morphsim::vehicle::{SimVehicle, VehicleSetup, STEP_S};
    let home = Home { lat_deg: 47.397742, lon_deg: 8.545594, altitude_amsl_m: 488.0, heading_rad: 0.0 };
    let setup = VehicleSetup { home, ..VehicleSetup::paper(Aircraft::default_aircraft()) };
    let mut v = SimVehicle::new(setup).unwrap();
    let mut texts = Vec::new();
    let fly = |v: &mut SimVehicle, seconds: f64, texts: &mut Vec<String>| {
        for _ in 0..(seconds / STEP_S).round() as usize {
            v.step();
            while let Some(n) = v.poll_notice() {
                texts.push(n.text);
            }
        }
    };
    fly(&mut v, 100.0, &mut texts);
    let s = v.world().truth();
    assert!(s.north > 3500.0 && s.east.abs() < 100.0, "{s:?}");
    let rally = Ne { north: s.north + 1500.0, east: 0.0 };
    let (lat_deg, lon_deg) = home.position_ne(rally.north, rally.east);
    let point = RallyPoint { position: GeoPoint { lat_deg, lon_deg }, altitude_rel_m: 300.0 };
    assert_eq!(v.command(VehicleCommand::SetRally(vec![point])), CommandOutcome::Accepted);
    let index = v.params().index_of(names::SIM_FLT_THR_MAX).unwrap();
    assert_eq!(v.command(VehicleCommand::SetParam { index, value: 0.0 }), CommandOutcome::Accepted);
    fly(&mut v, 150.0, &mut texts);
    assert!(texts.iter().any(|t| t.starts_with("Glide L/D") && t.contains("rally 0") && t.ends_with("reachable")), "{texts:?}");
    assert!(texts.iter().any(|t| t == "Glide: over rally 0, circling down"), "{texts:?}");
    // Circling over it from then on.
    let radius = v.params().read(names::WP_LOITER_RAD).abs();
    for _ in 0..60 {
        fly(&mut v, 1.0, &mut texts);
        let s = v.world().truth();
        let d = (s.north - rally.north).hypot(s.east - rally.east);
        assert!(d < 3.0 * radius, "{d:.0} m from the rally point: {texts:?}");
    }
}

/// North and east of home, m.
struct Ne {
    north: f64,
    east: f64,
}

/// With `STALL_PREVENTION = 0` there is no glide planner and no forced landing,
/// but a touchdown with the engine failed still ends in the rollout: brakes on,
/// elevator neutral, disarmed (no controller regulating to a reference under the ground).
#[test]
fn an_unplanned_touchdown_with_the_engine_failed_rolls_out_on_the_brakes() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../missions/faults/engine-out-climb-out.toml");
    let mut sc = Scenario::from_file(&path).unwrap();
    sc.params.insert("STALL_PREVENTION".into(), 0.0);
    let rec = FlightSetup::new(&sc, &Aircraft::default_aircraft(), 1, Preset::Default).unwrap().fly(ControllerKind::Mpc).unwrap();
    assert!(matches!(rec.ending, Ending::Completed), "{:?}", rec.ending);
    let (t, sink) = touchdown(&rec);
    println!("unprotected: touchdown at {t:.1} s sinking {sink:.2} m/s");
    assert!(said(&rec, "Touchdown off the field") && !said(&rec, "Forced landing"), "{:?}", rec.notices);
    rolls_out_on_the_brakes(&rec, t);
}
