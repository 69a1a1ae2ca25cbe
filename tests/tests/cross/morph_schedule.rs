//! The automatic span schedule (`MORPH_MODE` 1, `autopilot::pilot::morph`), flown
//! headless: level cruise at 1000 m settles on the span of least throttle (measured
//! against flights at fixed spans), morph commands are refused in automatic mode,
//! and the target and its reason are in the telemetry and the samples.

use autopilot::control::ControllerKind;
use autopilot::vehicle::{names, CommandOutcome, MorphMode, MorphReason, Vehicle, VehicleCommand};
use missions::Scenario;
use morphsim::flight::{Ending, FlightRecord, FlightSetup, Preset};
use morphsim::vehicle::{SimVehicle, VehicleSetup, STEP_S};
use sim::Aircraft;

/// Level cruise at 1000 m and `airspeed_mps` from xi `xi`: the autopilot's schedule
/// (`automatic`), else the controller holding the span.
fn cruise(airspeed_mps: f64, xi: f64, automatic: bool, duration_s: f64) -> FlightRecord {
    let params = if automatic { "[params]\nMORPH_MODE = 1\n" } else { "" };
    let text = format!(
        "name = \"cruise\"\nduration_s = {duration_s}\ncontrollers = [\"mpc\"]\n\
         [initial]\naltitude_m = 1000.0\nairspeed_mps = {airspeed_mps}\nxi = {xi}\n{params}"
    );
    let sc = Scenario::from_toml_str(&text, "cruise.toml").unwrap();
    let rec = FlightSetup::new(&sc, &Aircraft::default_aircraft(), 1, Preset::Default).unwrap().fly(ControllerKind::Mpc).unwrap();
    assert!(matches!(rec.ending, Ending::Completed), "{:?}", rec.ending);
    rec
}

/// Mean throttle over the last `window_s` of the flight.
fn settled_throttle(rec: &FlightRecord, window_s: f64) -> f64 {
    let end = rec.samples.last().unwrap().time_s;
    let tail: Vec<f64> = rec.samples.iter().filter(|s| s.time_s > end - window_s).map(|s| s.throttle).collect();
    tail.iter().sum::<f64>() / tail.len() as f64
}

#[test]
fn automatic_cruise_settles_within_two_percent_of_the_best_fixed_span() {
    for airspeed in [40.0, 60.0] {
        // From the short wing: the schedule must find the span itself.
        let auto = cruise(airspeed, 0.0, true, 150.0);
        let auto_throttle = settled_throttle(&auto, 20.0);
        let last = auto.samples.last().unwrap();
        let fixed: Vec<(f64, f64)> = [0.0, 0.25, 0.5, 0.75, 1.0]
            .iter()
            .map(|&xi| (xi, settled_throttle(&cruise(airspeed, xi, false, 60.0), 20.0)))
            .collect();
        let (best_xi, best) = fixed.iter().copied().min_by(|a, b| a.1.total_cmp(&b.1)).unwrap();
        println!(
            "{airspeed} m/s: automatic xi {:.3} at {:.2} % throttle; fixed {:?}; best fixed xi {best_xi} at {:.2} %",
            last.xi,
            100.0 * auto_throttle,
            fixed.iter().map(|(x, t)| format!("{x}: {:.2} %", 100.0 * t)).collect::<Vec<_>>(),
            100.0 * best
        );
        assert!(auto_throttle <= 1.02 * best, "{airspeed} m/s: {auto_throttle} against {best}");
        assert_eq!(last.morph.mode, MorphMode::Automatic);
        assert_eq!(last.morph.reason, MorphReason::MinPower);
        assert!((last.xi - last.morph.target_xi).abs() < 1e-3, "{:?}", last.morph);
        assert!(auto.notices.notices.iter().any(|n| n.text.starts_with("Morph auto: xi")), "{:?}", auto.notices);
    }
}

#[test]
fn morph_commands_are_refused_in_automatic_mode_and_taken_back_in_commanded() {
    let mut v = SimVehicle::new(VehicleSetup::paper(Aircraft::default_aircraft())).unwrap();
    let index = |v: &SimVehicle, name| v.params().index_of(name).unwrap();
    let mode = index(&v, names::MORPH_MODE);
    let xi_param = index(&v, names::MORPH_XI);
    assert_eq!(v.command(VehicleCommand::SetParam { index: mode, value: 1.0 }), CommandOutcome::Accepted);
    for _ in 0..(2.0 / STEP_S) as usize {
        v.step();
    }
    let t = v.telemetry();
    assert_eq!(t.morph.mode, MorphMode::Automatic);
    assert!(t.morph.target_xi > 0.5, "the long wing costs least at 5000 m, 40 m/s: {:?}", t.morph);
    assert_eq!(t.xi_cmd, t.morph.target_xi);
    for command in [VehicleCommand::SetXi { xi: 0.0 }, VehicleCommand::SetParam { index: xi_param, value: 0.0 }] {
        match v.command(command) {
            CommandOutcome::Denied { reason } => assert!(reason.contains("MORPH_MODE 1"), "{reason}"),
            o => panic!("a morph command in automatic mode: {o:?}"),
        }
    }
    assert_eq!(v.telemetry().xi_cmd, t.morph.target_xi, "the refused command changed nothing");
    // Back to commanded: the span stays where it is until commanded.
    assert_eq!(v.command(VehicleCommand::SetParam { index: mode, value: 0.0 }), CommandOutcome::Accepted);
    v.step();
    assert_eq!(v.telemetry().morph.reason, MorphReason::Commanded);
    assert_eq!(v.command(VehicleCommand::SetXi { xi: 0.5 }), CommandOutcome::Accepted);
    v.step();
    assert_eq!(v.telemetry().xi_cmd, 0.5);
    assert_eq!(v.telemetry().morph.target_xi, 0.5);
}

fn mission_scenario() -> Scenario {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../missions/examples/morph-mission.toml");
    Scenario::from_file(&path).unwrap()
}

/// Flies `sc` with the MPC and judges it; the record and whether every criterion passed.
fn fly_judged(sc: &Scenario) -> (FlightRecord, morphsim::summary::Summary) {
    let rec = FlightSetup::new(sc, &Aircraft::default_aircraft(), 1, Preset::Default).unwrap().fly(ControllerKind::Mpc).unwrap();
    let verdict = morphsim::summary::summary(sc, std::slice::from_ref(&rec));
    (rec, verdict)
}

/// missions/examples/morph-mission.toml (takeoff, climb, legs at 35 and 55 m/s, a
/// loiter, a landing) in automatic mode, from the short wing, draws less battery
/// energy than the mission flown at the best of xi 0, 0.5 and 1, every flight passing.
#[test]
fn the_mission_in_automatic_mode_uses_less_energy_than_the_best_fixed_span() {
    let mut fixed = Vec::new();
    for xi in [0.0, 0.5, 1.0] {
        let mut sc = mission_scenario();
        sc.initial.xi = xi;
        let (rec, verdict) = fly_judged(&sc);
        assert!(verdict.passed, "xi {xi}: {:?}", verdict.controllers["mpc"].criteria);
        fixed.push((xi, rec.battery.consumed_wh));
    }
    let mut sc = mission_scenario();
    sc.initial.xi = 0.0;
    sc.params.insert(names::MORPH_MODE.into(), 1.0);
    let (rec, verdict) = fly_judged(&sc);
    assert!(verdict.passed, "automatic: {:?}", verdict.controllers["mpc"].criteria);
    let auto_wh = rec.battery.consumed_wh;
    let (best_xi, best_wh) = fixed.iter().copied().min_by(|a, b| a.1.total_cmp(&b.1)).unwrap();
    println!("mission energy: automatic {auto_wh:.0} Wh; fixed {fixed:?}; best fixed xi {best_xi} {best_wh:.0} Wh");
    assert!(auto_wh < best_wh, "automatic {auto_wh} Wh against xi {best_xi}'s {best_wh} Wh");
    // It flew more than one span, each for its phase.
    let reasons: std::collections::BTreeSet<u8> = rec.samples.iter().map(|s| s.morph.reason.code()).collect();
    for r in [MorphReason::SlowFlight, MorphReason::ClimbOut, MorphReason::Climb, MorphReason::MinPower] {
        assert!(reasons.contains(&r.code()), "{r:?} never chosen: {reasons:?}");
    }
}

/// The engine lost at 1500 m AMSL, 32 km from home (out of every shape's reach, so
/// the glide goes straight on along the leg to a forced landing ahead): in automatic
/// mode against the short wing held by a jammed actuator. Ground distance from the
/// failure to the touchdown.
fn glide_distance_m(automatic: bool) -> f64 {
    let mode = if automatic { "[params]\nMORPH_MODE = 1\n" } else { "" };
    let jam = if automatic { "" } else { "[[fault]]\nat_s = 800.0\nkind = \"morph_jam\"\n" };
    let text = format!(
        "name = \"glide\"\nduration_s = 1600.0\ncontrollers = [\"mpc\"]\nhome = \"47.397742,8.545594,488,0\"\n\
         [initial]\naltitude_m = 1500.0\nairspeed_mps = 40.0\nxi = 0.0\n{mode}\
         [[mission_item]]\nkind = \"waypoint\"\nlat_deg = 48.117\nlon_deg = 8.545594\naltitude_m = 1500.0\nacceptance_radius_m = 100.0\n\
         [[fault]]\nat_s = 800.0\nkind = \"throttle_loss\"\n{jam}"
    );
    let sc = Scenario::from_toml_str(&text, "glide.toml").unwrap();
    let (rec, verdict) = fly_judged(&sc);
    assert!(matches!(rec.ending, Ending::Completed), "{:?}", rec.ending);
    for name in ["no_stall", "stays_valid", "no_hard_landing"] {
        let c = verdict.controllers["mpc"].criteria.iter().find(|c| c.name == name).unwrap();
        assert!(c.passed, "automatic {automatic}: {c:?}");
    }
    let at_fault = rec.samples.iter().find(|s| s.time_s >= 800.0).unwrap();
    let down_s = rec
        .events
        .iter()
        .find_map(|e| match *e {
            sim::events::FlightEvent::Touchdown { time_s, .. } => Some(time_s),
            _ => None,
        })
        .expect("a touchdown");
    let down = rec.samples.iter().find(|s| s.time_s >= down_s).unwrap();
    let out_km = at_fault.state.north.hypot(at_fault.state.east) / 1000.0;
    let distance_m = (down.state.north - at_fault.state.north).hypot(down.state.east - at_fault.state.east);
    println!(
        "glide, automatic {automatic}: {out_km:.1} km out at xi {:.2}, {distance_m:.0} m to the touchdown at {down_s:.0} s, xi {:.2}",
        at_fault.xi, down.xi
    );
    distance_m
}

#[test]
fn the_engine_out_glide_in_automatic_mode_goes_at_least_1_8_times_the_short_wings() {
    let short = glide_distance_m(false);
    let auto = glide_distance_m(true);
    println!("glide from 1500 m: automatic {auto:.0} m, short wing {short:.0} m, ratio {:.2}", auto / short);
    assert!(auto >= 1.8 * short, "{auto} against {short}");
}

/// A loiter at 1000 m and 55 m/s with `STALL_MARGIN` 1.9, its 350 m radius needing
/// 41 deg of bank: on the span of least power (near xi 0.5) that bank is beyond the
/// margin's, so the circle flown there is widened; in automatic mode the schedule
/// lengthens the wing for the turn and the asked radius is flown. Mean distance from
/// the centre over the last minute, from each.
const RADIUS_M: f64 = 350.0;

fn loiter_radius_m(automatic: bool) -> (f64, FlightRecord) {
    let mode = if automatic { "MORPH_MODE = 1\n" } else { "" };
    let text = format!(
        "name = \"loiter\"\nduration_s = 300.0\ncontrollers = [\"mpc\"]\nhome = \"47.397742,8.545594,488,0\"\n\
         [initial]\naltitude_m = 1000.0\nairspeed_mps = 55.0\nxi = 0.5\n\
         [params]\nSTALL_MARGIN = 1.9\n{mode}\
         [[mission_item]]\nkind = \"loiter_unlimited\"\nlat_deg = 47.415731\nlon_deg = 8.545594\naltitude_m = 1000.0\nradius_m = {RADIUS_M}\n"
    );
    let sc = Scenario::from_toml_str(&text, "loiter.toml").unwrap();
    let (rec, verdict) = fly_judged(&sc);
    for name in ["no_stall", "stays_valid"] {
        let c = verdict.controllers["mpc"].criteria.iter().find(|c| c.name == name).unwrap();
        assert!(c.passed, "automatic {automatic}: {c:?}");
    }
    let center_north_m = 2000.0;
    let last: Vec<f64> =
        rec.samples.iter().filter(|s| s.time_s > 240.0).map(|s| (s.state.north - center_north_m).hypot(s.state.east)).collect();
    (last.iter().sum::<f64>() / last.len() as f64, rec)
}

#[test]
fn a_loiter_tighter_than_the_least_power_span_banks_is_flown_on_a_longer_span() {
    let (commanded_m, commanded) = loiter_radius_m(false);
    let (auto_m, auto) = loiter_radius_m(true);
    let end = |r: &FlightRecord| *r.samples.last().unwrap();
    println!(
        "loiter of {RADIUS_M} m at 55 m/s, STALL_MARGIN 1.9: commanded xi {:.2} circles at {commanded_m:.0} m; automatic xi {:.2} ({:?}) at {auto_m:.0} m",
        end(&commanded).xi,
        end(&auto).xi,
        end(&auto).morph.reason
    );
    // Widened by the circles' radius margin at least.
    assert!(commanded_m > 1.1 * RADIUS_M, "the short span's circle is widened: {commanded_m}");
    assert!((auto_m - RADIUS_M).abs() < 0.05 * RADIUS_M, "the asked radius: {auto_m}");
    // Lengthened for the turn; the roll-in's overshoot can take the span a step past
    // what the steady turn needs, and the schedule then holds it rather than shorten
    // the wing at the bank flown (reason Held).
    let reason = end(&auto).morph.reason;
    assert!(
        end(&auto).xi > end(&commanded).xi + 0.05 && matches!(reason, MorphReason::Turn | MorphReason::Held),
        "{:?}",
        end(&auto).morph
    );
}

/// A scenario that both ramps the morph and asks the schedule to choose it is refused
/// with the reason, before anything flies.
#[test]
fn morph_ramps_and_the_automatic_schedule_exclude_each_other() {
    let text = "name = \"both\"\nduration_s = 10.0\n[initial]\naltitude_m = 5000.0\nairspeed_mps = 40.0\nxi = 0.0\n\
                [[morph]]\nstart_s = 1.0\nend_s = 5.0\nxi = 0.5\n[params]\nMORPH_MODE = 1\n";
    let sc = Scenario::from_toml_str(text, "both.toml").unwrap();
    let Err(e) = FlightSetup::new(&sc, &Aircraft::default_aircraft(), 1, Preset::Default) else { panic!("accepted") };
    let e = e.to_string();
    assert!(e.contains("MORPH_MODE") && e.contains("[[morph]]"), "{e}");
}
