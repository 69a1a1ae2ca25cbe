//! The served vehicle flies missions in AUTO: plant, lateral guidance, mission
//! executor and the MPC (the default controller) through the `Vehicle` contract.

use autopilot::vehicle::{CommandOutcome, FlightMode, Home, Vehicle, VehicleCommand};
use missions::{Mission, MissionCommand};
use morphsim::vehicle::{SimVehicle, VehicleSetup, STEP_S};
use sim::Aircraft;

fn wp(home: &Home, north: f64, east: f64, altitude_m: f64) -> MissionCommand {
    let (lat_deg, lon_deg) = home.position_ne(north, east);
    MissionCommand::Waypoint { lat_deg, lon_deg, altitude_m, acceptance_radius_m: 100.0 }
}

#[test]
fn auto_flies_a_circuit_with_speed_change_morph_and_jump() {
    let home = Home::default();
    let mut v = SimVehicle::new(VehicleSetup::paper(Aircraft::default_aircraft())).unwrap();
    let mission = Mission {
        items: vec![
            MissionCommand::ChangeSpeed { airspeed_mps: 45.0 },
            wp(&home, 3000.0, 0.0, 5000.0),
            MissionCommand::SetMorph { xi: 1.0 },
            wp(&home, 3000.0, 2000.0, 5000.0),
            wp(&home, 0.0, 2000.0, 5000.0),
            wp(&home, 0.0, 0.0, 5000.0),
            MissionCommand::Jump { target: 1, repeat: 1 },
        ],
    };
    assert_eq!(v.command(VehicleCommand::SetMode(FlightMode::Auto)).reason().map(|r| r.contains("no mission")), Some(true));
    assert_eq!(v.set_mission(mission), CommandOutcome::Accepted);
    assert_eq!(v.command(VehicleCommand::SetMode(FlightMode::Auto)), CommandOutcome::Accepted);
    let mut reached = Vec::new();
    let (mut worst_h, mut v_lo, mut v_hi, mut max_bank, mut max_xi) = (0.0f64, f64::INFINITY, 0.0f64, 0.0f64, 0.0f64);
    let mut max_nav_roll = 0.0f64;
    for _ in 0..(600.0 / STEP_S) as usize {
        v.step();
        while let Some(seq) = v.poll_reached() {
            reached.push(seq);
        }
        let t = v.telemetry();
        if t.time_s > 40.0 {
            // After the 40 -> 45 m/s speed change has settled.
            worst_h = worst_h.max((t.altitude_amsl_m - 5000.0).abs());
            v_lo = v_lo.min(t.airspeed_mps);
            v_hi = v_hi.max(t.airspeed_mps);
        }
        max_bank = max_bank.max(t.roll_rad.abs());
        max_nav_roll = max_nav_roll.max(t.nav_roll_rad.abs());
        max_xi = max_xi.max(t.xi);
    }
    let t = v.telemetry();
    // Every item once, the circuit (items 1-5) twice: the jump repeats once.
    assert_eq!(reached, vec![0, 1, 2, 3, 4, 5, 1, 2, 3, 4, 5, 6]);
    assert!((max_xi - 1.0).abs() < 1e-9, "the morph ran: xi {max_xi}");
    // Measured: 2.95 m and 44.4..46.9 m/s through eight 90 deg turns at up to 45 deg
    // bank (the rigid body's roll-in to 45 deg costs height before the pull catches up).
    assert!(worst_h < 4.0, "altitude held within {worst_h} m through the turns");
    assert!(v_lo > 43.5 && v_hi < 47.5, "airspeed {v_lo}..{v_hi} m/s");
    // The demand stays inside ROLL_LIMIT_DEG; the roll loop overshoots it by a few degrees.
    assert!(max_nav_roll <= 45f64.to_radians() + 1e-6, "bank limit: {} deg", max_nav_roll.to_degrees());
    assert!(max_bank <= 50f64.to_radians(), "bank flown: {} deg", max_bank.to_degrees());
    // At the end: circling the last position on the 400 m default loiter.
    assert_eq!(t.mission_seq, 6);
    assert!((t.wp_distance_m - 400.0).abs() < 10.0 && t.roll_rad > 0.2, "loitering: {t:?}");
    // The default controller (MPC) flies the whole circuit without a fallback.
    assert_eq!(t.ctrl_fail_count, 0, "controller fallbacks in the circuit");
}

#[test]
fn rtl_flies_home_and_circles_it() {
    // RTL_ALTITUDE -1: home at the altitude flown.
    let setup = VehicleSetup { params: vec![("RTL_ALTITUDE".into(), -1.0)], ..VehicleSetup::paper(Aircraft::default_aircraft()) };
    let mut v = SimVehicle::new(setup).unwrap();
    assert_eq!(v.command(VehicleCommand::SetXi { xi: 1.0 }), CommandOutcome::Accepted);
    // Fly north for two minutes, then come home.
    for _ in 0..(120.0 / STEP_S) as usize {
        v.step();
    }
    let out = v.telemetry();
    assert!(out.lat_deg > Home::default().lat_deg + 0.04, "flew north: {}", out.lat_deg);
    assert_eq!(v.command(VehicleCommand::SetMode(FlightMode::Rtl)), CommandOutcome::Accepted);
    let home = Home::default().tangent_plane();
    let mut closest = f64::INFINITY;
    for _ in 0..(300.0 / STEP_S) as usize {
        v.step();
        let t = v.telemetry();
        let (n, e) = home.to_local(t.lat_deg, t.lon_deg);
        closest = closest.min(n.hypot(e));
    }
    let t = v.telemetry();
    let (n, e) = home.to_local(t.lat_deg, t.lon_deg);
    assert!(closest < 100.0, "passed over home: closest {closest} m");
    assert!((n.hypot(e) - 400.0).abs() < 15.0, "circling home at 400 m: {} m", n.hypot(e));
    assert!((t.altitude_amsl_m - 5000.0).abs() < 2.0, "at the altitude it left at: {}", t.altitude_amsl_m);
}

/// As ArduPlane: RTL climbs or descends to RTL_ALTITUDE above home (100 m by default)
/// and circles home at RTL_RADIUS (0: WP_LOITER_RAD), from a sea-level home too; an
/// altitude the aircraft cannot fly at its airspeed is refused with a warning and RTL
/// keeps the altitude flown.
#[test]
fn rtl_goes_to_rtl_altitude_and_circles_at_rtl_radius() {
    let home = Home::default();
    let setup = VehicleSetup {
        altitude_m: 900.0,
        airspeed_mps: 35.0,
        xi: 1.0,
        params: vec![("RTL_RADIUS".into(), -300.0)],
        ..VehicleSetup::paper(Aircraft::default_aircraft())
    };
    let mut v = SimVehicle::new(setup).unwrap();
    for _ in 0..(60.0 / STEP_S) as usize {
        v.step();
    }
    assert_eq!(v.command(VehicleCommand::SetMode(FlightMode::Rtl)), CommandOutcome::Accepted);
    // 2 km out and above it: the descent follows the slope from where RTL began.
    let target_m = v.autopilot().expect("the autopilot flies").tracked_setpoints().altitude_amsl_m;
    assert!((target_m - v.telemetry().altitude_amsl_m).abs() < 0.5, "{target_m} m");
    for _ in 0..(400.0 / STEP_S) as usize {
        v.step();
    }
    let t = v.telemetry();
    let (n, e) = home.tangent_plane().to_local(t.lat_deg, t.lon_deg);
    assert!((t.altitude_amsl_m - (home.altitude_amsl_m + 100.0)).abs() < 3.0, "at RTL_ALTITUDE: {:.1} m", t.altitude_amsl_m);
    assert!((n.hypot(e) - 300.0).abs() < 20.0 && t.roll_rad < -0.05, "counter-clockwise at 300 m: {:.0} m", n.hypot(e));

    // A sea-level home: RTL_ALTITUDE above it, no floor of the envelope's own.
    let sea_level = Home { altitude_amsl_m: 0.0, ..home };
    let setup = VehicleSetup {
        home: sea_level,
        altitude_m: 900.0,
        airspeed_mps: 35.0,
        xi: 1.0,
        ..VehicleSetup::paper(Aircraft::default_aircraft())
    };
    let mut v = SimVehicle::new(setup.clone()).unwrap();
    v.step();
    assert_eq!(v.command(VehicleCommand::SetMode(FlightMode::Rtl)), CommandOutcome::Accepted);
    assert!((v.autopilot().expect("the autopilot flies").tracked_setpoints().altitude_amsl_m - 100.0).abs() < 1e-9);

    // 9000 m above home needs more than the 35 m/s flown on the short wing: the
    // altitude flown, said why.
    let setup = VehicleSetup { xi: 0.0, params: vec![("RTL_ALTITUDE".into(), 9000.0)], ..setup };
    let mut v = SimVehicle::new(setup).unwrap();
    v.step();
    assert_eq!(v.command(VehicleCommand::SetMode(FlightMode::Rtl)), CommandOutcome::Accepted);
    assert!((v.autopilot().expect("the autopilot flies").tracked_setpoints().altitude_amsl_m - 900.0).abs() < 1e-9);
    v.step();
    let mut said = false;
    while let Some(n) = v.poll_notice() {
        said |= n.text.starts_with("RTL_ALTITUDE refused");
    }
    assert!(said, "the refusal is said");
}

/// A leg north in an 8 m/s wind from the west: the L1 guidance is fed the ground
/// velocity, so the aircraft crabs and tracks the leg over the ground (fed the air
/// velocity, it settled L1 sin(crab) off the line: 38 m here).
#[test]
fn auto_tracks_a_leg_over_the_ground_in_a_crosswind() {
    let home = Home::default();
    let mut v = SimVehicle::new(VehicleSetup::paper(Aircraft::default_aircraft())).unwrap();
    let index = v.params().index_of("SIM_WIND_SPD").unwrap();
    assert_eq!(v.command(VehicleCommand::SetParam { index, value: 8.0 }), CommandOutcome::Accepted);
    let index = v.params().index_of("SIM_WIND_DIR").unwrap();
    assert_eq!(v.command(VehicleCommand::SetParam { index, value: 270.0 }), CommandOutcome::Accepted);
    let mission = Mission { items: vec![wp(&home, 9000.0, 0.0, 5000.0)] };
    assert_eq!(v.set_mission(mission), CommandOutcome::Accepted);
    assert_eq!(v.command(VehicleCommand::SetMode(FlightMode::Auto)), CommandOutcome::Accepted);
    let plane = home.tangent_plane();
    let (mut worst, mut heading_sum, mut n) = (0.0f64, 0.0, 0usize);
    for _ in 0..(180.0 / STEP_S) as usize {
        v.step();
        let t = v.telemetry();
        let (north, east) = plane.to_local(t.lat_deg, t.lon_deg);
        // Settled on the leg.
        if t.time_s > 100.0 && north < 8500.0 {
            worst = worst.max(east.abs());
            heading_sum += sim::lateral::wrap_pi(v.plant().state().heading);
            n += 1;
        }
    }
    let crab_deg = (heading_sum / n as f64).to_degrees();
    println!("cross-track at most {worst:.1} m; mean heading {crab_deg:.1} deg");
    assert!(n > 0 && worst < 5.0, "cross-track {worst:.1} m in the crosswind");
    // Into the wind: the air heading points left of north by asin(8 / 40) = 11.5 deg.
    assert!((crab_deg + 11.5).abs() < 1.5, "crab {crab_deg:.1} deg");
}
