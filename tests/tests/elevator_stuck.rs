//! The elevator sticks during the morph (missions/faults/elevator-stuck-morph.toml):
//! with only the throttle left no bare controller keeps control. None stalls or
//! departs by the monitor's bounds, but every one dives past the never-exceed
//! speed and out of the scenario's bands, and the verdict says so by name: the
//! always-on `no_overspeed` fails the dive even without the scenario's bands.

use autopilot::control::ControllerKind;
use missions::Scenario;
use morphsim::flight::{FlightSetup, Preset};
use morphsim::summary::summary;
use sim::Aircraft;

#[test]
fn elevator_stuck_during_the_morph_fails_by_name() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../missions/faults/elevator-stuck-morph.toml");
    let sc = Scenario::from_file(&path).unwrap();
    let aircraft = Aircraft::default_aircraft();
    let setup = FlightSetup::new(&sc, &aircraft, 1, Preset::Default).unwrap();
    for kind in [ControllerKind::Mpc, ControllerKind::Rmpc, ControllerKind::Tube, ControllerKind::Lqr] {
        let rec = setup.fly(kind).unwrap();
        let s = summary(&sc, std::slice::from_ref(&rec));
        let c = &s.controllers[kind.as_str()];
        let failed: Vec<&str> = c.criteria.iter().filter(|c| !c.passed).map(|c| c.name.as_str()).collect();
        let v_max = rec.samples.iter().map(|s| s.state.airspeed).fold(0.0, f64::max);
        let h_min = rec.samples.iter().map(|s| s.state.altitude).fold(f64::INFINITY, f64::min);
        eprintln!("{kind}: failed {failed:?}, V max {v_max:.1} m/s, h min {h_min:.0} m");
        assert!(!c.passed, "{kind}");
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
