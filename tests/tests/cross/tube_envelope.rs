//! The robust controllers across the cruise envelope, not only at the paper's
//! 40 m/s: at every (airspeed, xi) of the grid, steady flight with no disturbance
//! needs no fallback and stays at trim. One point is the exception, for a reason:
//! at 40 m/s on the short wing (xi = 0) the trim lies 0.8 deg below the alpha
//! bound (stall angle less the margin), less than the tube's alpha half-width,
//! so the tube MPC's tightened bound is active at trim and it flies a little off
//! it (measured 0.17 m/s, 0.2 m); it must still need no fallback.

use autopilot::control::ControllerKind;
use missions::Scenario;
use morphsim::flight::{FlightSetup, Preset};
use morphsim::summary::summary;
use sim::Aircraft;

#[test]
fn tube_and_mpc_need_no_fallback_in_steady_flight_across_the_envelope() {
    let aircraft = Aircraft::default_aircraft();
    let mut failures = Vec::new();
    for airspeed in [40.0, 45.0, 50.0] {
        for xi in [0.0, 0.5, 1.0] {
            let text = format!(
                "name = \"steady-{airspeed}-{xi}\"\nduration_s = 20.0\n[initial]\naltitude_m = 5000.0\nairspeed_mps = {airspeed:.1}\nxi = {xi:.1}\n"
            );
            let sc = Scenario::from_toml_str(&text, "steady.toml").unwrap();
            let setup = FlightSetup::new(&sc, &aircraft, 1, Preset::Default).unwrap();
            let kinds = [ControllerKind::Tube, ControllerKind::Mpc];
            let records: Vec<_> = kinds.iter().map(|k| setup.fly(*k).unwrap()).collect();
            let s = summary(&sc, &records);
            for (kind, rec) in kinds.iter().zip(&records) {
                let c = &s.controllers[kind.as_str()];
                let (dv, dh) = (c.max_abs_dev["airspeed_mps"], c.max_abs_dev["altitude_m"]);
                let tight = *kind == ControllerKind::Tube && airspeed == 40.0 && xi == 0.0;
                let (dv_max, dh_max) = if tight { (0.3, 0.3) } else { (0.05, 0.05) };
                if rec.fallbacks > 0 || dv > dv_max || dh > dh_max {
                    failures.push(format!(
                        "{kind} at {airspeed} m/s, xi {xi}: {} fallbacks, |dV| {dv:.3}, |dh| {dh:.3}",
                        rec.fallbacks
                    ));
                }
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
