//! A ground start flown through the `Vehicle` contract, as the bridge drives it:
//! on the runway at home, disarmed, MANUAL; arming and disarming as ArduPlane
//! does; TAKEOFF mode rolling, rotating, the controller climbing out to TKOFF_ALT, circling.

use autopilot::pilot::takeoff::law::{TakeoffPhase, CLIMB_ACCELERATION_MAX_MPS2, CLIMB_STALL_FACTOR};
use autopilot::vehicle::{CommandOutcome, FlightMode, Home, Notice, Severity, Vehicle, VehicleCommand};
use missions::Start;
use morphsim::vehicle::{SimVehicle, VehicleSetup, STEP_S};
use sim::Aircraft;

/// The home ArduPlane's reference measurements were made at (CMAC, 584 m, 353 deg).
fn cmac() -> Home {
    Home { lat_deg: -35.363261, lon_deg: 149.16523, altitude_amsl_m: 584.0, heading_rad: 353f64.to_radians() }
}

fn on_ground(xi: f64) -> SimVehicle {
    let setup = VehicleSetup { home: cmac(), start: Start::Ground, xi, ..VehicleSetup::paper(Aircraft::default_aircraft()) };
    SimVehicle::new(setup).unwrap()
}

fn fly(v: &mut SimVehicle, seconds: f64, notices: &mut Vec<Notice>) {
    for _ in 0..(seconds / STEP_S).round() as usize {
        v.step();
        while let Some(n) = v.poll_notice() {
            notices.push(n);
        }
    }
}

#[test]
fn a_ground_start_waits_disarmed_in_manual_and_stays_put() {
    let mut v = on_ground(0.0);
    let mut notices = Vec::new();
    fly(&mut v, 5.0, &mut notices);
    let t = v.telemetry();
    assert_eq!((t.mode, t.armed, t.in_air), (FlightMode::Manual, false, false));
    assert_eq!((t.altitude_amsl_m, t.airspeed_mps, t.downrange_m), (584.0, 0.0, 0.0));
    assert!((t.heading_rad - 353f64.to_radians()).abs() < 1e-9);
    assert!((t.lat_deg - cmac().lat_deg).abs() < 1e-12 && (t.lon_deg - cmac().lon_deg).abs() < 1e-12);
    // Flying modes need the aircraft in the air; MANUAL and TAKEOFF do not.
    assert!(matches!(v.command(VehicleCommand::SetMode(FlightMode::Cruise)), CommandOutcome::Denied { .. }));
    // Arming in MANUAL leaves the engine at idle (no RC input): still at rest.
    assert_eq!(v.command(VehicleCommand::Arm { arm: true, force: false }), CommandOutcome::Accepted);
    fly(&mut v, 3.0, &mut notices);
    assert!(v.telemetry().armed && v.telemetry().airspeed_mps == 0.0);
    assert!(notices.iter().any(|n| n.text == "Throttle armed"), "{notices:?}");
    assert_eq!(v.command(VehicleCommand::Arm { arm: false, force: false }), CommandOutcome::Accepted, "disarm on the ground");
    assert!(!v.telemetry().armed);
}

/// Arm, TAKEOFF: the roll, the liftoff, the climb-out to TKOFF_ALT (50 m above home) and
/// the circle there; disarming in the air is refused unless forced.
#[test]
fn takeoff_mode_climbs_to_tkoff_alt_and_circles() {
    let mut v = on_ground(0.0);
    let mut notices = Vec::new();
    assert_eq!(v.command(VehicleCommand::Arm { arm: true, force: false }), CommandOutcome::Accepted);
    assert_eq!(v.command(VehicleCommand::SetMode(FlightMode::Takeoff)), CommandOutcome::Accepted);
    assert_eq!(v.autopilot().expect("the autopilot flies").takeoff_phase(), Some(TakeoffPhase::Roll));
    fly(&mut v, 10.0, &mut notices);
    assert!(!v.telemetry().in_air && v.telemetry().airspeed_mps > 10.0, "rolling: {:?}", v.telemetry().airspeed_mps);
    let mut lowest_airborne = f64::INFINITY;
    for _ in 0..60 {
        fly(&mut v, 1.0, &mut notices);
        let t = v.telemetry();
        if t.in_air {
            lowest_airborne = lowest_airborne.min(t.airspeed_mps);
        }
        if v.autopilot().expect("the autopilot flies").takeoff_phase().is_none() {
            break;
        }
    }
    assert!(v.autopilot().expect("the autopilot flies").takeoff_phase().is_none(), "climb-out done: {:?}", v.telemetry());
    // ArduPlane's text, as measured on its SITL at this home.
    assert!(notices.iter().any(|n| n.text == "Takeoff to 50m for 200.0m heading 353.0 deg"), "{notices:?}");
    assert!(notices.iter().any(|n| n.text.starts_with("Liftoff at")), "{notices:?}");
    assert!(notices.iter().any(|n| n.text.starts_with("Takeoff level-off starting at ")), "{notices:?}");
    assert!(!notices.iter().any(|n| n.text.starts_with("Takeoff complete")), "AUTO's text only: {notices:?}");
    fly(&mut v, 60.0, &mut notices);
    let t = v.telemetry();
    assert_eq!(t.mode, FlightMode::Takeoff);
    assert!((t.relative_altitude_m() - 50.0).abs() < 5.0, "holds TKOFF_ALT: {:.1} m", t.relative_altitude_m());
    assert!(t.roll_rad.abs() > 5f64.to_radians(), "circling: bank {:.1} deg", t.roll_rad.to_degrees());
    // Around the point TKOFF_DIST (200 m) ahead of the start on the runway heading, at WP_LOITER_RAD.
    let (n, e) = cmac().tangent_plane().to_local(t.lat_deg, t.lon_deg);
    let heading = 353f64.to_radians();
    let from_center = (n - 200.0 * heading.cos()).hypot(e - 200.0 * heading.sin());
    assert!((from_center - 400.0).abs() < 30.0, "{from_center:.0} m from the TKOFF_DIST point");
    assert!(lowest_airborne > 30.0, "never slow in the air: {lowest_airborne:.1} m/s");
    assert!(!notices.iter().any(|n| n.text.contains("STALL") || n.text.contains("Model limit")), "{notices:?}");
    assert!(matches!(v.command(VehicleCommand::Arm { arm: false, force: false }), CommandOutcome::Failed { .. }));
    assert!(v.telemetry().armed);
    assert_eq!(v.command(VehicleCommand::Arm { arm: false, force: true }), CommandOutcome::Accepted, "forced");
    assert!(!v.telemetry().armed);
}

/// `missions/examples/takeoff.toml` headless: from the runway, NAV_TAKEOFF in AUTO,
/// then the waypoint; it passes, lifts off once, and never touches down. Flown at
/// xi = 1 (the file's) and xi = 0: the long span lifts off slower after a shorter roll.
#[test]
fn the_takeoff_scenario_passes_and_the_long_span_rolls_shorter() {
    use autopilot::control::ControllerKind;
    use morphsim::flight::{FlightSetup, Preset};
    use morphsim::summary::{summary, GroundContact};
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../missions/examples/takeoff.toml");
    let mut rolls = Vec::new();
    for xi in [1.0, 0.0] {
        let mut sc = missions::Scenario::from_file(&path).unwrap();
        sc.initial.xi = xi;
        // The file's flight reaches its waypoint at 90 s; the short span's is flown
        // only to its liftoff and climb-out, judged by the always-on criteria.
        sc.duration_s = if xi == 1.0 { 110.0 } else { 50.0 };
        if xi == 0.0 {
            sc.pass.clear();
        }
        let rec =
            FlightSetup::new(&sc, &Aircraft::default_aircraft(), 1, Preset::Default).unwrap().fly(ControllerKind::Mpc).unwrap();
        let s = summary(&sc, std::slice::from_ref(&rec));
        let c = &s.controllers["mpc"];
        assert!(s.passed, "xi {xi}: {:?}", c.criteria);
        let [GroundContact::Liftoff { airspeed_mps, ground_roll_m, .. }] = c.ground_contacts[..] else {
            panic!("xi {xi}: one liftoff, no touchdown: {:?}", c.ground_contacts)
        };
        println!("xi {xi}: liftoff at {airspeed_mps:.1} m/s after a {ground_roll_m:.0} m roll");
        rolls.push((airspeed_mps, ground_roll_m));
    }
    let [(v1, roll1), (v0, roll0)] = rolls[..] else { unreachable!() };
    assert!(v1 < v0 - 5.0 && roll1 < 0.7 * roll0, "xi 1: {v1:.1} m/s {roll1:.0} m; xi 0: {v0:.1} m/s {roll0:.0} m");
}

/// After the liftoff the longitudinal controller flies the climb-out, regulating to
/// the steady climb at the takeoff throttle and `TKOFF_LVL_PITCH` re-solved every
/// sample at the reference's altitude, then levels off at TKOFF_ALT. The long wing
/// has the thrust for 12 deg; the short one climbs at its minimum climb speed
/// (1.2 V_s) at a lower pitch. The takeoff law flies only on the wheels.
#[test]
fn the_controller_climbs_out_on_the_re_trimmed_climb() {
    let a = Aircraft::default_aircraft();
    for xi in [1.0, 0.0] {
        let mut v = on_ground(xi);
        let mut notices = Vec::new();
        assert_eq!(v.command(VehicleCommand::Arm { arm: true, force: false }), CommandOutcome::Accepted);
        assert_eq!(v.command(VehicleCommand::SetMode(FlightMode::Takeoff)), CommandOutcome::Accepted);
        let target = cmac().altitude_amsl_m + 50.0;
        // The plan the autopilot built from the parameters' defaults.
        let plan = v.autopilot().expect("the autopilot flies").takeoff_plan().expect("a takeoff under way");
        assert_eq!((plan.throttle, plan.climb_pitch_rad, plan.target_altitude_amsl_m), (1.0, 12f64.to_radians(), target));
        let v_min = CLIMB_STALL_FACTOR * sim::stall::stall_speed_1g(&a, cmac().altitude_amsl_m, xi);
        let (mut phases, mut liftoff_s, mut climb_samples) = (vec![TakeoffPhase::Roll], None, 0);
        let (mut reference_altitudes, mut reference_airspeeds) = (Vec::new(), Vec::new());
        let mut highest_after = f64::NEG_INFINITY;
        let mut bank_max_deg: f64 = 0.0;
        for step in 0..(120.0 / STEP_S) as usize {
            let t_s = step as f64 * STEP_S;
            v.step();
            while let Some(n) = v.poll_notice() {
                notices.push(n);
            }
            let phase = v.autopilot().expect("the autopilot flies").takeoff_phase();
            let ran = v.last_step().ran_controller;
            match phase {
                Some(p) if phases.last() != Some(&p) => phases.push(p),
                None if phases.last() != Some(&TakeoffPhase::Complete) => phases.push(TakeoffPhase::Complete),
                _ => {}
            }
            let s = v.world().truth();
            match phase {
                Some(TakeoffPhase::Roll | TakeoffPhase::Rotate) => assert!(!ran, "xi {xi}: the law flies on the wheels"),
                Some(TakeoffPhase::Climb) => {
                    let liftoff = *liftoff_s.get_or_insert(t_s);
                    if ran {
                        climb_samples += 1;
                        // The trim flown is the plan's at the reference altitude, re-solved now.
                        let r = *v.autopilot().expect("the autopilot flies").reference();
                        let expected = plan.climb_trim(&a, r.state.altitude, xi, r.state.airspeed).unwrap();
                        assert!((r.state.airspeed - expected.state.airspeed).abs() < 0.01, "xi {xi}: {r:?} {expected:?}");
                        // Short of the climb airspeed the pitch is lowered to make it up (never raised).
                        let lowered = expected.state.theta - r.state.theta;
                        let most = CLIMB_ACCELERATION_MAX_MPS2 / sim::atmosphere::G0 + 1e-3;
                        assert!((-1e-3..=most).contains(&lowered), "xi {xi}: {r:?} {expected:?}");
                        if s.airspeed >= expected.state.airspeed + 0.5 {
                            assert!(lowered.abs() < 1e-3, "xi {xi}: at the climb airspeed, the trim's pitch: {r:?}");
                        }
                        assert!((r.state.altitude - s.altitude).abs() < 1.0, "xi {xi}: the reference stays at the aircraft");
                        reference_altitudes.push(r.state.altitude);
                        reference_airspeeds.push(r.state.airspeed);
                    }
                    if t_s > liftoff + 10.0 {
                        // Established: the climb pitch (or, short of thrust, V_min) on the takeoff throttle.
                        let throttle = v.world().plant().controls().throttle;
                        assert!(throttle > 0.99, "xi {xi} at {t_s:.1} s: throttle {throttle}");
                        assert!(s.airspeed > 0.97 * v_min, "xi {xi} at {t_s:.1} s: {s:?}");
                        if xi == 1.0 {
                            assert!((s.theta.to_degrees() - 12.0).abs() < 1.0, "xi {xi} at {t_s:.1} s: {s:?}");
                        } else {
                            assert!((s.airspeed - v_min).abs() < 1.0, "xi {xi} at {t_s:.1} s: {s:?}");
                        }
                    }
                }
                Some(TakeoffPhase::Complete) => unreachable!("Complete hands over in the same step"),
                None => highest_after = highest_after.max(s.altitude),
            }
            bank_max_deg = bank_max_deg.max(s.bank.abs().to_degrees());
        }
        assert_eq!(phases, [TakeoffPhase::Roll, TakeoffPhase::Rotate, TakeoffPhase::Climb, TakeoffPhase::Complete], "xi {xi}");
        let climb_s = reference_altitudes.len() as f64 * 0.1;
        assert!(climb_samples > 50 && climb_s > 5.0, "xi {xi}: {climb_samples} samples");
        let climbed = reference_altitudes.last().unwrap() - reference_altitudes.first().unwrap();
        // The reference climbs with the aircraft (less while it makes up airspeed after the liftoff).
        assert!(climbed > 20.0, "xi {xi}: the reference climbed {climbed:.1} m");
        // Thinner air higher up: a faster climb airspeed for the same pitch (or a faster V_min).
        assert!(reference_airspeeds.last().unwrap() > reference_airspeeds.first().unwrap(), "xi {xi}");
        // The level-off comes as the takeoff's loiter starts to circle (at up to 45 deg of
        // bank): measured 2.04 m at xi 1 with the rigid body's roll-in.
        assert!(
            highest_after < target + 2.5,
            "xi {xi}: level-off overshoot to {:.3} m (bank max {:.1} deg)",
            highest_after - target,
            bank_max_deg
        );
        assert_eq!(v.autopilot().expect("the autopilot flies").controller_stats().fallbacks, 0, "xi {xi}");
        assert!(!notices.iter().any(|n| n.text.contains("STALL") || n.text.contains("trim kept")), "{notices:?}");
        println!(
            "xi {xi}: climb-out {climb_samples} controller samples, reference {:.2} -> {:.2} m/s over {climbed:.0} m, level-off peak {:+.1} m",
            reference_airspeeds.first().unwrap(),
            reference_airspeeds.last().unwrap(),
            highest_after - target
        );
    }
}

/// In the air, NAV_TAKEOFF climbs to its altitude and completes, as ArduPlane: the
/// controller climbs out on the takeoff throttle from where the item starts (1000 m,
/// 35 m/s, the long wing), levels off at 1100 m and the mission goes on.
#[test]
fn nav_takeoff_in_the_air_climbs_to_its_altitude_and_completes() {
    use missions::{Mission, MissionCommand};
    let home = Home { lat_deg: 47.397742, lon_deg: 8.545594, altitude_amsl_m: 488.0, heading_rad: 0.0 };
    let setup = VehicleSetup {
        home,
        altitude_m: 1000.0,
        airspeed_mps: 35.0,
        xi: 1.0,
        ..VehicleSetup::paper(Aircraft::default_aircraft())
    };
    let mut v = SimVehicle::new(setup).unwrap();
    let (lat, lon) = home.tangent_plane().to_geodetic(8000.0, 0.0);
    let mission = Mission {
        items: vec![
            MissionCommand::Takeoff { pitch_deg: 0.0, altitude_m: 1100.0 },
            MissionCommand::Waypoint { lat_deg: lat, lon_deg: lon, altitude_m: 1100.0, acceptance_radius_m: 100.0 },
        ],
    };
    assert_eq!(v.command(VehicleCommand::SetMission(mission)), CommandOutcome::Accepted);
    assert_eq!(v.command(VehicleCommand::SetMode(FlightMode::Auto)), CommandOutcome::Accepted);
    let mut notices = Vec::new();
    let (mut climbed_out, mut throttle_min, mut pitch_error_deg) = (false, 1.0f64, 0.0f64);
    for _ in 0..(60.0 / STEP_S) as usize {
        v.step();
        if v.autopilot().expect("the autopilot flies").takeoff_phase() == Some(TakeoffPhase::Climb) {
            climbed_out = true;
            // Established after the slow-down from 35 m/s to the climb's airspeed.
            if v.telemetry().altitude_amsl_m > 1030.0 {
                throttle_min = throttle_min.min(v.world().plant().controls().throttle);
                pitch_error_deg = pitch_error_deg.max((v.world().truth().theta.to_degrees() - 12.0).abs());
            }
        }
        while let Some(n) = v.poll_notice() {
            notices.push(n);
        }
    }
    fly(&mut v, 60.0, &mut notices);
    let t = v.telemetry();
    assert!(climbed_out && throttle_min > 0.99, "the climb-out on the takeoff throttle: {throttle_min}");
    assert!(pitch_error_deg < 0.5, "at TKOFF_LVL_PITCH: {pitch_error_deg:.2} deg off");
    assert!(v.autopilot().expect("the autopilot flies").takeoff_phase().is_none(), "{notices:?}");
    assert!(notices.iter().filter(|n| n.text.starts_with("Takeoff to 612m")).count() == 1, "{notices:?}");
    // At the item's altitude, as ArduPlane's "Takeoff complete at 80.37m" for 80 m.
    let complete = notices.iter().find_map(|n| n.text.strip_prefix("Takeoff complete at ")).expect("completed");
    let at_m: f64 = complete.trim_end_matches('m').parse().unwrap();
    assert!((at_m - 612.0).abs() <= autopilot::pilot::TAKEOFF_COMPLETE_BAND_M, "{complete}");
    assert_eq!((t.mode, t.mission_seq), (FlightMode::Auto, 1), "on to the waypoint");
    assert!((t.altitude_amsl_m - 1100.0).abs() < 3.0, "{:.1} m", t.altitude_amsl_m);
    assert_eq!(v.autopilot().expect("the autopilot flies").controller_stats().fallbacks, 0);
}

/// NAV_TAKEOFF as a command (the generic identity's) from a runway 3 m above sea
/// level, 2.5 m above home as MAVSDK asks: raised to TKOFF_ALT with PX4's warning,
/// and flown there. No altitude floor of the model's own refuses it.
#[test]
fn a_takeoff_command_below_tkoff_alt_is_raised_to_it_near_sea_level() {
    let home = Home { altitude_amsl_m: 3.0, ..cmac() };
    let setup = VehicleSetup { home, start: Start::Ground, ..VehicleSetup::paper(Aircraft::default_aircraft()) };
    let mut v = SimVehicle::new(setup).unwrap();
    let mut notices = Vec::new();
    assert_eq!(v.command(VehicleCommand::Arm { arm: true, force: false }), CommandOutcome::Accepted);
    assert_eq!(v.command(VehicleCommand::Takeoff { altitude_amsl_m: Some(5.5) }), CommandOutcome::Accepted);
    assert_eq!(v.autopilot().expect("the autopilot flies").takeoff_plan().map(|p| p.target_altitude_amsl_m), Some(53.0));
    fly(&mut v, 0.1, &mut notices);
    let warning = notices.iter().find(|n| n.text == "Using minimum takeoff altitude: 50.00 m");
    assert!(warning.is_some_and(|n| n.severity == Severity::Warning), "{notices:?}");
    for _ in 0..90 {
        fly(&mut v, 1.0, &mut notices);
        if v.autopilot().expect("the autopilot flies").takeoff_phase().is_none() {
            break;
        }
    }
    fly(&mut v, 30.0, &mut notices);
    let t = v.telemetry();
    assert!((t.relative_altitude_m() - 50.0).abs() < 5.0, "holds TKOFF_ALT: {:.1} m", t.relative_altitude_m());
    assert!(!notices.iter().any(|n| n.text.contains("refused") || n.text.contains("STALL")), "{notices:?}");
    // A target at or above TKOFF_ALT is flown as asked, without the warning.
    let mut v = SimVehicle::new(VehicleSetup { home, start: Start::Ground, ..VehicleSetup::paper(Aircraft::default_aircraft()) })
        .unwrap();
    assert_eq!(v.command(VehicleCommand::Arm { arm: true, force: false }), CommandOutcome::Accepted);
    assert_eq!(v.command(VehicleCommand::Takeoff { altitude_amsl_m: Some(83.0) }), CommandOutcome::Accepted);
    assert_eq!(v.autopilot().expect("the autopilot flies").takeoff_plan().map(|p| p.target_altitude_amsl_m), Some(83.0));
    let mut later = Vec::new();
    fly(&mut v, 0.1, &mut later);
    assert!(!later.iter().any(|n| n.text.starts_with("Using minimum")), "{later:?}");
}

/// Armed on a high field's runway (2500 m) and left in MANUAL at idle, either span:
/// the motor delivers what it is asked, so no engine failure is declared.
#[test]
fn arming_on_a_high_field_declares_no_engine_failure() {
    for xi in [0.0, 1.0] {
        let home = Home { altitude_amsl_m: 2500.0, ..cmac() };
        let setup = VehicleSetup { home, start: Start::Ground, xi, ..VehicleSetup::paper(Aircraft::default_aircraft()) };
        let mut v = SimVehicle::new(setup).unwrap();
        let mut notices = Vec::new();
        assert_eq!(v.command(VehicleCommand::Arm { arm: true, force: false }), CommandOutcome::Accepted);
        fly(&mut v, 5.0, &mut notices);
        assert!(!notices.iter().any(|n| n.text.starts_with("Engine failure")), "xi {xi}: {notices:?}");
    }
}

/// ArduPlane's leniency on the runway: GUIDED is accepted and waits there, idle with the
/// brakes on; a land command during the takeoff roll aborts the takeoff (idle, brakes)
/// and is accepted, and the motor disarms after LAND_DISARMDELAY as after a landing.
#[test]
fn guided_waits_on_the_runway_and_a_land_command_aborts_the_takeoff_roll() {
    let mut v = on_ground(0.0);
    let mut notices = Vec::new();
    assert_eq!(v.command(VehicleCommand::Arm { arm: true, force: false }), CommandOutcome::Accepted);
    assert_eq!(v.command(VehicleCommand::SetMode(FlightMode::Guided)), CommandOutcome::Accepted);
    fly(&mut v, 5.0, &mut notices);
    let t = v.telemetry();
    assert_eq!((t.mode, t.armed, t.in_air, t.airspeed_mps), (FlightMode::Guided, true, false, 0.0));
    assert!(t.throttle < 1e-6, "idle: {}", t.throttle);
    assert!(v.autopilot().expect("the autopilot flies").braking());
    // The roll, then a land command 8 s into it.
    assert_eq!(v.command(VehicleCommand::SetMode(FlightMode::Takeoff)), CommandOutcome::Accepted);
    fly(&mut v, 8.0, &mut notices);
    let rolling_mps = v.telemetry().airspeed_mps;
    assert!(!v.telemetry().in_air && rolling_mps > 5.0, "rolling at {rolling_mps:.1} m/s");
    assert_eq!(v.command(VehicleCommand::Land), CommandOutcome::Accepted);
    assert!(
        v.autopilot().expect("the autopilot flies").takeoff_phase().is_none()
            && v.autopilot().expect("the autopilot flies").braking()
    );
    use autopilot::vehicle::Severity;
    let alarms = |n: &&Notice| matches!(n.severity, Severity::Critical | Severity::Error | Severity::Warning);
    assert!(!notices.iter().any(|n| alarms(&n)), "no alarm on the runway: {notices:?}");
    fly(&mut v, 25.0, &mut notices);
    let t = v.telemetry();
    assert!(!t.in_air && t.airspeed_mps == 0.0 && t.throttle < 1e-6, "stopped on the runway: {t:?}");
    assert!(!t.armed, "disarmed after LAND_DISARMDELAY: {notices:?}");
    assert!(notices.iter().any(|n| n.text.starts_with("Takeoff aborted")), "{notices:?}");
}

/// A mission's DO_CHANGE_SPEED outside the airspeed limits is stored, as ArduPlane's,
/// and ignored with a text when it runs; the mission goes on.
#[test]
fn an_out_of_range_change_speed_is_stored_and_ignored_when_run() {
    use missions::{Mission, MissionCommand};
    let mut v = SimVehicle::new(VehicleSetup { home: cmac(), ..VehicleSetup::paper(Aircraft::default_aircraft()) }).unwrap();
    let (lat, lon) = cmac().tangent_plane().to_geodetic(3000.0, 0.0);
    let mission = Mission {
        items: vec![
            MissionCommand::ChangeSpeed { airspeed_mps: 10.0 },
            MissionCommand::Waypoint { lat_deg: lat, lon_deg: lon, altitude_m: 5000.0, acceptance_radius_m: 0.0 },
        ],
    };
    assert_eq!(v.command(VehicleCommand::SetMission(mission)), CommandOutcome::Accepted);
    assert_eq!(v.command(VehicleCommand::SetMode(FlightMode::Auto)), CommandOutcome::Accepted);
    let mut notices = Vec::new();
    fly(&mut v, 2.0, &mut notices);
    let t = v.telemetry();
    assert_eq!((t.mode, t.mission_seq), (FlightMode::Auto, 1), "on to the waypoint");
    assert!((t.setpoints.airspeed_mps - 40.0).abs() < 1e-9, "the speed kept: {:?}", t.setpoints);
    assert!(notices.iter().any(|n| n.text.starts_with("Change speed ignored: airspeed 10.0 m/s")), "{notices:?}");
}

/// A climb-out that reaches its speed: 10 s after the liftoff the airspeed is within
/// 1 m/s of the climb trim the controller regulates to (TKOFF_ALT 150 m, so the
/// climb-out is still under way then), on both wings.
#[test]
fn ten_seconds_after_liftoff_the_climb_out_flies_its_trim_airspeed() {
    for xi in [1.0, 0.0] {
        let mut v = on_ground(xi);
        let index = v.params().index_of("TKOFF_ALT").unwrap();
        assert_eq!(v.command(VehicleCommand::SetParam { index, value: 150.0 }), CommandOutcome::Accepted);
        assert_eq!(v.command(VehicleCommand::Arm { arm: true, force: false }), CommandOutcome::Accepted);
        assert_eq!(v.command(VehicleCommand::SetMode(FlightMode::Takeoff)), CommandOutcome::Accepted);
        let mut liftoff_s = None;
        for step in 0..(120.0 / STEP_S) as usize {
            let t_s = step as f64 * STEP_S;
            v.step();
            while v.poll_notice().is_some() {}
            let phase = v.autopilot().expect("the autopilot flies").takeoff_phase();
            if phase == Some(TakeoffPhase::Climb) && liftoff_s.is_none() {
                liftoff_s = Some(t_s);
            }
            let Some(liftoff) = liftoff_s else { continue };
            if t_s >= liftoff + 10.0 {
                assert_eq!(phase, Some(TakeoffPhase::Climb), "xi {xi}: still climbing out");
                let trim = v.autopilot().expect("the autopilot flies").reference().state.airspeed;
                let airspeed = v.world().truth().airspeed;
                println!("xi {xi}: {airspeed:.2} m/s 10 s after the liftoff, climb trim {trim:.2} m/s");
                assert!((airspeed - trim).abs() < 1.0, "xi {xi}: {airspeed:.2} m/s against the trim's {trim:.2} m/s");
                break;
            }
        }
        assert!(liftoff_s.is_some(), "xi {xi}: no liftoff");
    }
}
