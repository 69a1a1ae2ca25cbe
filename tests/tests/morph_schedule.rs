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
