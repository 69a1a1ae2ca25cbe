//! A hot day at a high field: `missions/examples/takeoff.toml` moved to a 2500 m runway
//! and flown at ISA and at ISA+30 (`[atmosphere] isa_offset_c`). The hot air is thinner
//! at the same pressure by sigma = T_isa / (T_isa + 30): the liftoff true airspeed
//! grows as 1 / sqrt(sigma), and the roll at least as 1 / sigma (the liftoff's kinetic
//! energy), more for the thrust the thin air also takes.

use autopilot::control::ControllerKind;
use morphsim::flight::{FlightSetup, Preset};
use morphsim::summary::{summary, GroundContact};
use sim::Aircraft;

const FIELD_M: f64 = 2500.0;
const HOT_C: f64 = 30.0;

/// The file's flight from a runway at `FIELD_M`, every altitude moved with it.
fn at_the_high_field(isa_offset_c: f64) -> missions::Scenario {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../missions/examples/takeoff.toml");
    let text = std::fs::read_to_string(&path).unwrap();
    let shift = FIELD_M - 488.0;
    let mut moved = text.replace("47.397742,8.545594,488,0", &format!("47.397742,8.545594,{FIELD_M},0"));
    for h in [588.0, 538.0, 600.0] {
        moved = moved.replace(&format!("altitude_m = {h:.1}"), &format!("altitude_m = {:.1}", h + shift));
    }
    assert!(!moved.contains("altitude_m = 588.0") && moved.contains("2500,0"), "{moved}");
    moved.push_str(&format!("\n[atmosphere]\nisa_offset_c = {isa_offset_c}\n"));
    let mut sc = missions::Scenario::from_toml_str(&moved, "takeoff-high.toml").unwrap();
    sc.duration_s = 60.0;
    sc.pass.clear();
    sc
}

/// (liftoff true airspeed m/s, ground roll m).
fn liftoff(sc: &missions::Scenario) -> (f64, f64) {
    let rec = FlightSetup::new(sc, &Aircraft::default_aircraft(), 1, Preset::Default).unwrap().fly(ControllerKind::Mpc).unwrap();
    let s = summary(sc, std::slice::from_ref(&rec));
    let c = &s.controllers["mpc"];
    assert!(s.passed, "{:?}", c.criteria);
    let [GroundContact::Liftoff { airspeed_mps, ground_roll_m, .. }] = c.ground_contacts[..] else {
        panic!("one liftoff, no touchdown: {:?}", c.ground_contacts)
    };
    (airspeed_mps, ground_roll_m)
}

#[test]
fn a_hot_day_at_a_high_field_lengthens_the_roll_as_the_density_predicts() {
    let (v_std, roll_std) = liftoff(&at_the_high_field(0.0));
    let (v_hot, roll_hot) = liftoff(&at_the_high_field(HOT_C));
    let t_isa = sim::atmosphere::isa(FIELD_M).unwrap().temperature;
    let sigma = t_isa / (t_isa + HOT_C);
    let speed_ratio = v_hot / v_std;
    assert!((speed_ratio - sigma.powf(-0.5)).abs() < 0.01, "liftoff {v_std:.2} -> {v_hot:.2} m/s, sigma {sigma:.4}");
    let roll_ratio = roll_hot / roll_std;
    println!("ISA: {v_std:.2} m/s after {roll_std:.1} m; ISA+{HOT_C}: {v_hot:.2} m/s after {roll_hot:.1} m; sigma {sigma:.4}");
    assert!(roll_ratio > 1.0 / sigma && roll_ratio < sigma.powf(-2.0), "roll {roll_std:.0} -> {roll_hot:.0} m, sigma {sigma:.4}");
}

/// V_NE is an equivalent airspeed. A true airspeed 3 % past it, 100 m up, is an
/// overspeed on a standard day; on an ISA+30 day the air there is thinner
/// (sigma = T_isa / (T_isa + 30)) and the same true airspeed is below V_NE in
/// equivalent airspeed: the overspeed check reads the day's density.
#[test]
fn the_overspeed_check_judges_the_days_equivalent_airspeed() {
    for (isa_offset_c, overspeed) in [(0.0, true), (HOT_C, false)] {
        let aircraft = Aircraft { isa_offset_k: isa_offset_c, ..Aircraft::default_aircraft() };
        let vne = aircraft.never_exceed_eas_mps();
        let trim = sim::trim(&aircraft, 40.0, 100.0, 0.0, 0.0).unwrap();
        let mut world = sim::World::at_trim(aircraft, &trim, 0.01, &[], 1).unwrap();
        let fast = sim::State { airspeed: 1.03 * vne, ..trim.state };
        world.put_at(fast, sim::Actuators { controls: trim.controls, xi: trim.xi });
        let hold = sim::ActuatorCommand {
            elevator: trim.controls.elevator,
            throttle: trim.controls.throttle,
            xi: trim.xi,
            ..Default::default()
        };
        world.step(&hold).unwrap();
        let said = world.events().any(|e| matches!(e, sim::events::FlightEvent::OverspeedStarted { .. }));
        assert_eq!((world.overspeed(), said), (overspeed, overspeed), "ISA{isa_offset_c:+}: V_NE {vne:.1} m/s EAS");
    }
}
