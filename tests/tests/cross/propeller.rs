//! The propeller and the motor on a recorded flight: TAKEOFF mode from a sea-level
//! field and a high one, step by step. At full throttle the thrust falls as the
//! airspeed rises on the roll and is lower in the thinner air of the high field, and
//! the electrical power drawn never exceeds the motor's limit (which full throttle
//! reaches).

use autopilot::vehicle::{CommandOutcome, FlightMode, Home, Vehicle, VehicleCommand};
use missions::Start;
use morphsim::vehicle::{SimVehicle, VehicleSetup, STEP_S};
use sim::Aircraft;

/// (airspeed m/s, altitude m, thrust N) at full throttle on the roll, and the most
/// electrical power drawn over the whole takeoff, W.
fn takeoff_from(elevation_m: f64) -> (Vec<(f64, f64, f64)>, f64) {
    let home = Home { lat_deg: 47.397742, lon_deg: 8.545594, altitude_amsl_m: elevation_m, heading_rad: 0.0 };
    let setup = VehicleSetup { home, start: Start::Ground, ..VehicleSetup::paper(Aircraft::default_aircraft()) };
    let mut v = SimVehicle::new(setup).unwrap();
    assert_eq!(v.command(VehicleCommand::Arm { arm: true, force: false }), CommandOutcome::Accepted);
    assert_eq!(v.command(VehicleCommand::SetMode(FlightMode::Takeoff)), CommandOutcome::Accepted);
    let (mut roll, mut most_power_w) = (Vec::new(), 0.0f64);
    for _ in 0..(60.0 / STEP_S) as usize {
        v.step();
        while v.poll_notice().is_some() {}
        let w = v.world();
        let (s, throttle) = (w.truth(), w.plant().controls().throttle);
        most_power_w = most_power_w.max(w.battery().power_w);
        if w.on_ground() && throttle > 0.999 && s.airspeed > 0.5 {
            roll.push((s.airspeed, s.altitude, sim::dynamics::thrust(w.plant().aircraft(), throttle, s.airspeed, s.altitude)));
        }
    }
    (roll, most_power_w)
}

#[test]
fn full_throttle_thrust_falls_with_airspeed_and_altitude_and_the_power_stays_in_the_motors_limit() {
    let a = Aircraft::default_aircraft();
    let limit_w = a.motor_shaft_power_max_w() / a.propulsion.motor_efficiency;
    let (low, low_power_w) = takeoff_from(0.0);
    let (high, high_power_w) = takeoff_from(2500.0);
    for (roll, power_w) in [(&low, low_power_w), (&high, high_power_w)] {
        assert!(roll.len() > 100, "a recorded roll at full throttle: {} steps", roll.len());
        for pair in roll.windows(2) {
            if pair[1].0 > pair[0].0 {
                assert!(pair[1].2 < pair[0].2, "faster, less thrust: {pair:?}");
            }
        }
        let (first, last) = (roll[0], roll[roll.len() - 1]);
        assert!(last.2 < 0.9 * first.2, "from {first:?} to {last:?}");
        assert!(power_w <= limit_w * (1.0 + 1e-9), "{power_w} W drawn, limit {limit_w} W");
        assert!(power_w > 0.99 * limit_w, "full throttle draws the limit: {power_w} W of {limit_w} W");
    }
    // The same airspeed on the high field's roll: less thrust in thinner air.
    let at = |roll: &[(f64, f64, f64)], v: f64| roll.iter().find(|r| r.0 >= v).copied().unwrap();
    for v in [5.0, 15.0, 25.0] {
        let (l, h) = (at(&low, v), at(&high, v));
        let same_speed = a.available_thrust_n(h.0, 0.0);
        assert!(h.2 < 0.98 * same_speed && l.2 > h.2, "{v} m/s: sea level {l:?}, 2500 m {h:?}");
    }
}
