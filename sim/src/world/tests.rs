use super::*;
use crate::atmosphere::G0;
use crate::trim::trim;

fn world(disturbances: &[DisturbanceSpec]) -> (World, Trim) {
    let a = Aircraft::default_aircraft();
    let t = trim(&a, 40.0, 5000.0, 0.0, 0.0).unwrap();
    (World::at_trim(a, &t, 0.01, disturbances, 7).unwrap(), t)
}

fn sim_controls(t: &Trim) -> crate::dynamics::Controls {
    crate::dynamics::Controls { throttle: 0.0, ..t.controls }
}

fn hold(t: &Trim) -> ActuatorCommand {
    ActuatorCommand { elevator: t.controls.elevator, throttle: t.controls.throttle, xi: t.xi, aileron: 0.0, rudder: 0.0 }
}

/// A used-up pack stops the motor: one critical event, the throttle actuator
/// goes to idle whatever is commanded (and whatever faults are set later),
/// and the aircraft decelerates or sinks on no thrust.
#[test]
fn an_exhausted_battery_stops_the_motor() {
    let (mut w, t) = world(&[]);
    // The trim's cruise draw (tens of amperes) uses 200 mAh within seconds.
    w.set_battery_capacity_mah(200.0);
    let mut exhausted_at = Vec::new();
    for _ in 0..6000 {
        w.step(&hold(&t)).unwrap();
        exhausted_at.extend(w.events().filter(|e| matches!(e, FlightEvent::BatteryExhausted { .. })).map(|e| e.time_s()));
    }
    let [at_s] = exhausted_at[..] else { panic!("one exhaustion: {exhausted_at:?}") };
    assert!(at_s > 2.0 && at_s < 30.0, "{at_s}");
    assert!(w.battery_exhausted() && w.battery().remaining == 0.0);
    assert!(w.plant().controls().throttle < 1e-6, "motor stopped: {:?}", w.plant().controls());
    w.set_actuator_faults(ActuatorFaults::default());
    for _ in 0..100 {
        w.step(&ActuatorCommand { throttle: 1.0, ..hold(&t) }).unwrap();
    }
    assert!(w.plant().controls().throttle < 1e-6, "clearing faults does not refill the pack");
    assert!(w.truth().airspeed < 40.0 - 1.0 || w.truth().altitude < 5000.0 - 20.0, "{:?}", w.truth());
    assert!(FlightEvent::BatteryExhausted { consumed_mah: 200.0, time_s: at_s }.is_critical());
}

#[test]
fn wind_moves_the_ground_track_not_the_air_path() {
    let (mut w, t) = world(&[]);
    w.set_wind(10.0, std::f64::consts::FRAC_PI_2); // from the east
    for _ in 0..1000 {
        w.step(&hold(&t)).unwrap();
    }
    let truth = w.truth();
    assert!((w.time_s() - 10.0).abs() < 1e-12);
    assert!((truth.east + 100.0).abs() < 1e-6, "drifted 100 m west: {}", truth.east);
    assert!((w.plant().state().east).abs() < 1e-9, "air path straight north");
    assert!((w.groundspeed_mps() - 40.0f64.hypot(10.0)).abs() < 1e-6);
}

#[test]
fn a_step_the_plant_refuses_keeps_airframe_and_time() {
    let (mut w, t) = world(&[]);
    // Barely flying, climbing steeply with no thrust: the step takes it below
    // the model's lowest airspeed.
    let slow = State { airspeed: 5.001, theta: t.state.alpha + 0.5, ..t.state };
    let idle = sim_controls(&t);
    w.put_at(slow, Actuators { controls: idle, xi: 0.0 });
    let before = w.clone();
    let cmd = ActuatorCommand { throttle: 0.0, ..hold(&t) };
    assert!(matches!(w.step(&cmd), Err(PlantError::AirspeedTooLow { .. })));
    assert_eq!(w.tick(), before.tick());
    assert_eq!(w.truth(), before.truth());
    assert_eq!(w.ground_distance_m(), 0.0);
}

fn runway_world(xi: f64) -> World {
    let runway = Runway { elevation_m: 400.0, heading_rad: 1.0, ground: GroundSettings::default() };
    World::on_runway(Aircraft::default_aircraft(), &runway, xi, 0.01, &[], 7).unwrap()
}

/// Full throttle with the elevator up, from rest: the aircraft rolls along its
/// heading, rotates to the tail stop and lifts off once the wing carries it,
/// reported once with its roll; the long span (xi = 1) lifts off slower and sooner.
#[test]
fn a_takeoff_roll_ends_in_a_liftoff() {
    let roll = |xi: f64| {
        let mut w = runway_world(xi);
        w.set_wind(10.0, 0.0);
        let idle = ActuatorCommand { xi, ..ActuatorCommand::default() };
        for _ in 0..300 {
            w.step(&idle).unwrap();
        }
        assert_eq!(w.truth().north, 0.0, "braked and idle, it stays put in the wind");
        w.set_brakes(false);
        let go = ActuatorCommand { elevator: -0.5, throttle: 1.0, xi, aileron: 0.3, rudder: 0.0 };
        for _ in 0..10_000 {
            w.step(&go).unwrap();
            let s = w.truth();
            if let Some(FlightEvent::Liftoff { airspeed_mps, ground_roll_m, .. }) = w.events().next() {
                assert!(!w.on_ground() && s.bank == 0.0);
                let along = s.north * 1f64.cos() + s.east * 1f64.sin();
                assert!((along - ground_roll_m).abs() < 0.5, "rolled along the heading: {along} vs {ground_roll_m}");
                return (airspeed_mps, ground_roll_m);
            }
            assert!(w.on_ground() && s.altitude == 400.0 && s.theta <= 10f64.to_radians() + 1e-12, "{s:?}");
        }
        panic!("no liftoff at xi = {xi}");
    };
    let (v0, roll0) = roll(0.0);
    let (v1, roll1) = roll(1.0);
    assert!(v1 < v0 - 3.0 && roll1 < roll0 * 0.8, "xi 0: {v0:.1} m/s {roll0:.0} m; xi 1: {v1:.1} m/s {roll1:.0} m");
    // The 1 g stall speed at sea level bounds the liftoff from below (a little
    // thrust lift and the thinner air at 400 m aside).
    let stall = |xi: f64| crate::stall::stall_speed_1g(&Aircraft::default_aircraft(), 400.0, xi);
    assert!(v0 > 0.9 * stall(0.0) && v1 > 0.9 * stall(1.0), "{v0} {v1}");
}

/// A glide onto the runway: a touchdown with its sink rate; a steep dive: a
/// hard touchdown as well. Neither flies below the runway.
#[test]
fn touchdowns_report_their_sink_rate() {
    let a = Aircraft::default_aircraft();
    let t = trim(&a, 40.0, 430.0, 1.0, -3f64.to_radians()).unwrap();
    let steep = State { altitude: 410.0, theta: t.state.alpha - 12f64.to_radians(), ..t.state };
    for (start, hard) in [(t.state, false), (steep, true)] {
        let mut w = World::at_trim(a.clone(), &t, 0.01, &[], 7).unwrap();
        w.put_at(start, Actuators { controls: t.controls, xi: 1.0 });
        w.set_runway(GroundSettings::default(), 400.0).unwrap();
        let mut events = Vec::new();
        let mut sink = 0.0;
        for _ in 0..10_000 {
            let s = w.truth();
            sink = -s.climb_rate_mps();
            w.step(&hold(&t)).unwrap();
            events.extend(w.events());
            assert!(w.truth().altitude >= 400.0);
            if w.on_ground() {
                break;
            }
        }
        let Some(FlightEvent::Touchdown { sink_rate_mps, .. }) = events.first() else { panic!("{events:?}") };
        assert!((sink_rate_mps - sink).abs() < 0.05 * sink, "{sink_rate_mps} vs {sink} a step before");
        assert_eq!(events.iter().any(|e| matches!(e, FlightEvent::HardTouchdown { .. })), hard, "{events:?}");
    }
}

#[test]
fn same_seed_same_world() {
    let gust = DisturbanceSpec::Gust {
        lift_sigma_n: 50.0,
        drag_sigma_n: 5.0,
        moment_sigma_nm: 20.0,
        correlation_time_s: 1.0,
        start_s: 0.0,
        end_s: f64::INFINITY,
    };
    let (mut a, t) = world(&[gust]);
    let (mut b, _) = world(&[gust]);
    let noise = SensorNoise { airspeed_mps: 0.5, ..SensorNoise::default() };
    a.set_sensor_noise(noise).unwrap();
    b.set_sensor_noise(noise).unwrap();
    for _ in 0..500 {
        a.step(&hold(&t)).unwrap();
        b.step(&hold(&t)).unwrap();
        assert_eq!(a.measure(), b.measure());
    }
    assert_ne!(a.truth().altitude, 5000.0, "the gusts moved it");
}

/// The IMU on the world: at rest on the runway it reads 1 g up the aircraft's
/// vertical and no rotation; a wind set in flight carries the aircraft with the air
/// mass and is felt as no acceleration.
#[test]
fn the_imu_reads_gravity_at_rest_and_no_jolt_from_a_new_wind() {
    let mut w = runway_world(0.0);
    let idle = ActuatorCommand::default();
    for _ in 0..10 {
        w.step(&idle).unwrap();
    }
    let theta = w.plant().state().theta;
    let at_rest = w.imu();
    assert!(at_rest.gyro_radps.iter().all(|r| r.abs() < 1e-9), "{at_rest:?}");
    assert!((at_rest.accel_mps2[2] + G0 * theta.cos()).abs() < 1e-6 && (at_rest.accel_mps2[0] - G0 * theta.sin()).abs() < 1e-6);
    let (mut flying, t) = world(&[]);
    flying.step(&hold(&t)).unwrap();
    let level = flying.imu();
    flying.set_wind(15.0, 1.0);
    flying.step(&hold(&t)).unwrap();
    let after = flying.imu();
    for i in 0..3 {
        assert!((after.accel_mps2[i] - level.accel_mps2[i]).abs() < 1e-6, "{level:?} then {after:?}");
    }
    assert!((level.accel_mps2[2] + G0 * t.state.theta.cos()).abs() < 1e-6, "trimmed flight reads 1 g: {level:?}");
}

/// The sideslip a vane reads: none in still air, and at rest on the runway in a
/// wind from 90 deg left of the nose the air comes from the left, -90 deg.
#[test]
fn the_sideslip_is_the_local_flows() {
    let mut w = runway_world(0.0);
    w.step(&ActuatorCommand::default()).unwrap();
    assert_eq!(w.sideslip_rad(), 0.0);
    let left = w.plant().state().heading - std::f64::consts::FRAC_PI_2;
    w.set_wind(10.0, left);
    w.step(&ActuatorCommand::default()).unwrap();
    assert!((w.sideslip_rad() + std::f64::consts::FRAC_PI_2).abs() < 1e-6, "{}", w.sideslip_rad().to_degrees());
}
