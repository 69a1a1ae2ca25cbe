//! Wind reaches the runway: the ground roll feels the wind over the wing, a
//! touchdown keeps the ground velocity along the nose (a tailwind landing rolls
//! at its airspeed plus the tailwind; the tyres take a crosswind's drift), and
//! a yawed (de-crabbed) nose is the heading the wheels roll along.

use sim::air::shear_factor;
use sim::events::FlightEvent;
use sim::ground::{GroundSettings, WING_HEIGHT_M};
use sim::lateral::wrap_pi as lateral_wrap;
use sim::{ActuatorCommand, Actuators, Aircraft, Runway, World};

const RUNWAY_M: f64 = 400.0;

/// A 3 deg glide onto the runway heading north in a wind of `speed` from `from_rad`,
/// the rudder holding the nose at `slip_rad` and the ailerons the wings level (the
/// test's own loops); returns the world the step after touchdown and
/// the air-mass airspeed (horizontal) and ground velocity the step before.
fn touch_down(speed: f64, from_rad: f64, slip_rad: f64) -> (World, f64, (f64, f64)) {
    let a = Aircraft::default_aircraft();
    let t = sim::trim(&a, 40.0, 430.0, 1.0, -3f64.to_radians()).unwrap();
    let mut w = World::at_trim(a, &t, 0.01, &[], 7).unwrap();
    w.put_at(t.state, Actuators { controls: t.controls, xi: 1.0 });
    w.set_runway(GroundSettings::default(), RUNWAY_M).unwrap();
    w.set_wind(speed, from_rad);
    for _ in 0..20_000 {
        let (s, l) = (w.plant().state(), w.plant().lateral());
        let cmd = ActuatorCommand {
            elevator: t.controls.elevator,
            throttle: t.controls.throttle,
            xi: 1.0,
            aileron: -2.0 * s.bank - 0.5 * l.roll_rate_radps,
            rudder: -3.0 * lateral_wrap(slip_rad - s.heading) + 1.5 * l.yaw_rate_radps,
        };
        let [air_n, air_e, _] = w.plant().air_velocity_ned_mps();
        let before = (air_n.hypot(air_e), w.ground_velocity_ne_mps());
        w.step(&cmd).unwrap();
        if w.on_ground() {
            return (w, before.0, before.1);
        }
    }
    panic!("no touchdown");
}

#[test]
fn a_tailwind_landing_rolls_at_airspeed_plus_tailwind() {
    let (w, air_h, _) = touch_down(5.0, std::f64::consts::PI, 0.0);
    let gs = w.groundspeed_mps();
    assert!((gs - (air_h + 5.0)).abs() < 0.2, "groundspeed {gs:.2} against {air_h:.2} + 5");
    // On the wheels the wing meets the ground speed less the tailwind at its height.
    let wing_air = gs - 5.0 * shear_factor(WING_HEIGHT_M);
    // (To 5 cm/s: the step's shear was taken from its start, above the runway.)
    assert!((w.truth().airspeed - wing_air).abs() < 0.05, "{} vs {wing_air}", w.truth().airspeed);
}

#[test]
fn the_tyres_take_the_crosswind_drift_and_roll_along_the_nose() {
    // From the west: the air moves east at 6 m/s, the aircraft with it.
    let (w, air_h, before) = touch_down(6.0, 1.5 * std::f64::consts::PI, 0.0);
    // Drifting east with the air; near the runway the shear's lighter wind holds it back a little.
    assert!(before.1 > 6.0 * shear_factor(WING_HEIGHT_M) && before.1 < 6.0, "drifting east before: {before:?}");
    let (vn, ve) = w.ground_velocity_ne_mps();
    let nose = w.truth().heading;
    assert!(
        lateral_wrap(ve.atan2(vn) - nose).abs() < 1e-9 && (vn.hypot(ve) - air_h).abs() < 0.2,
        "rolls along the nose: {vn:.2} {ve:.2}"
    );
    assert!(lateral_wrap(nose).abs() < 1f64.to_radians(), "the nose held north: {}", nose.to_degrees());
    // The nose slipped 10 deg right of the track: the wheels roll along it.
    let slip = 10f64.to_radians();
    let (w, _, _) = touch_down(6.0, 1.5 * std::f64::consts::PI, slip);
    let (vn, ve) = w.ground_velocity_ne_mps();
    let nose = w.truth().heading;
    assert!((nose - slip).abs() < 1f64.to_radians(), "{}", nose.to_degrees());
    assert!((ve.atan2(vn) - nose).abs() < 1e-6, "along the nose");
}

/// A headwind on the ground roll: the wing carries the aircraft sooner over the
/// ground, at about the same airspeed.
#[test]
fn a_headwind_shortens_the_takeoff_roll() {
    let roll = |headwind: f64| {
        let runway = Runway { elevation_m: RUNWAY_M, heading_rad: 0.0, ground: GroundSettings::default() };
        let mut w = World::on_runway(Aircraft::default_aircraft(), &runway, 1.0, 0.01, &[], 7).unwrap();
        w.set_wind(headwind, 0.0);
        w.set_brakes(false);
        let go = ActuatorCommand { elevator: -0.5, throttle: 1.0, xi: 1.0, aileron: 0.0, rudder: 0.0 };
        for _ in 0..10_000 {
            w.step(&go).unwrap();
            if let Some(FlightEvent::Liftoff { airspeed_mps, ground_roll_m, .. }) = w.events().next() {
                return (airspeed_mps, ground_roll_m);
            }
        }
        panic!("no liftoff in {headwind} m/s");
    };
    let (v_calm, calm) = roll(0.0);
    let (v_wind, windy) = roll(8.0);
    assert!(windy < 0.8 * calm, "roll {windy:.0} m in the wind, {calm:.0} m calm");
    assert!((v_wind - v_calm).abs() < 1.5, "liftoff airspeed {v_wind:.1} vs {v_calm:.1} m/s");
}
