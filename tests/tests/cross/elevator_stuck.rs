//! The elevator sticks during the morph (missions/faults/elevator-stuck-morph.toml):
//! with only the throttle left no bare controller keeps control. None stalls or
//! departs by the monitor's bounds, but every one dives past the never-exceed
//! speed and out of the scenario's bands, and the verdict says so by name: the
//! always-on `no_overspeed` fails the dive even without the scenario's bands.
//!
//! In AUTO (missions/faults/elevator-stuck-morph-auto.toml) the autopilot sees the
//! elevator not following (servo position feedback), declares it, and morphs to
//! the shape whose trim needs the elevator where it stuck: every controller keeps
//! the aircraft inside the scenario's bands and passes.

use autopilot::control::ControllerKind;
use missions::Scenario;
use morphsim::flight::{FlightSetup, Preset};
use morphsim::summary::summary;
use sim::Aircraft;

const KINDS: [ControllerKind; 4] = [ControllerKind::Mpc, ControllerKind::Rmpc, ControllerKind::Tube, ControllerKind::Lqr];

/// Flies `missions/faults/{name}.toml` with every controller: each flight, the
/// names of the criteria it failed, and its verdict.
fn fly_each(name: &str) -> Vec<(ControllerKind, morphsim::flight::FlightRecord, Vec<String>, bool)> {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("../missions/faults/{name}.toml"));
    let mut sc = Scenario::from_file(&path).unwrap();
    // Every integration step in the record: the measures are maxima.
    sc.integration.output_step_s = sc.integration.step_s;
    let aircraft = Aircraft::default_aircraft();
    let setup = FlightSetup::new(&sc, &aircraft, 1, Preset::Default).unwrap();
    KINDS
        .into_iter()
        .map(|kind| {
            let rec = setup.fly(kind).unwrap();
            let s = summary(&sc, std::slice::from_ref(&rec));
            let c = &s.controllers[kind.as_str()];
            let failed = c.criteria.iter().filter(|c| !c.passed).map(|c| c.name.clone()).collect();
            (kind, rec, failed, c.passed)
        })
        .collect()
}

#[test]
fn elevator_stuck_during_the_morph_fails_by_name() {
    for (kind, rec, failed, passed) in fly_each("elevator-stuck-morph") {
        let failed: Vec<&str> = failed.iter().map(String::as_str).collect();
        let v_max = rec.samples.iter().map(|s| s.state.airspeed).fold(0.0, f64::max);
        let h_min = rec.samples.iter().map(|s| s.state.altitude).fold(f64::INFINITY, f64::min);
        eprintln!("{kind}: failed {failed:?}, V max {v_max:.1} m/s, h min {h_min:.0} m");
        assert!(!passed, "{kind}");
        assert!(
            failed.contains(&"pass[0].airspeed_band_mps")
                && failed.contains(&"pass[0].altitude_band_m")
                && failed.contains(&"no_overspeed"),
            "{kind}: {failed:?}"
        );
        assert!(!failed.contains(&"no_stall") && !failed.contains(&"no_departure"), "{kind}: {failed:?}");
        assert!(v_max > 90.0 && h_min < 4500.0, "{kind}: {v_max} m/s, {h_min} m");
    }
}

#[test]
fn in_auto_the_morph_takes_over_the_pitch_trim_and_the_flight_passes() {
    let aircraft = Aircraft::default_aircraft();
    for (kind, rec, failed, passed) in fly_each("elevator-stuck-morph-auto") {
        let declared = rec.elevator_failed_at_s.expect("the elevator failure is declared");
        let last = rec.samples.last().unwrap();
        let stuck = rec.samples.iter().find(|s| s.time_s >= 15.0).unwrap().elevator;
        let trimmed = sim::trim(&aircraft, last.state.airspeed, last.state.altitude, last.xi, 0.0).unwrap().controls.elevator;
        let h_err = rec.samples.iter().map(|s| (s.state.altitude - 5000.0).abs()).fold(0.0, f64::max);
        eprintln!(
            "{kind}: declared at {declared:.2} s, xi {:.3} (commanded 1), trim elevator there {:.2} deg vs stuck {:.2} deg, |h - 5000| max {h_err:.1} m",
            last.xi,
            trimmed.to_degrees(),
            stuck.to_degrees()
        );
        assert!(passed, "{kind}: {failed:?}");
        // Declared once the commands moved more than the 1 deg gap from the stuck
        // position (the controller asks for more elevator as the morph goes on), within 3 s.
        assert!((15.0..18.0).contains(&declared), "{kind}: {declared}");
        assert!(last.xi < 0.9 && (last.xi - last.xi_command).abs() < 0.01, "{kind}: xi {} command {}", last.xi, last.xi_command);
        // The shape flown trims the stuck elevator.
        assert!((trimmed - stuck).abs() < 0.5f64.to_radians(), "{kind}: {trimmed} vs {stuck}");
    }
}
