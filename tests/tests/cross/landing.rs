//! Landing, flown through the `Vehicle` contract and headless: NAV_LAND at the end
//! of a circuit from the runway, DO_LAND_START as a command, AUTOLAND (the generic
//! identity's MAV_CMD_NAV_LAND). Each ends stopped on the runway and disarmed; the
//! plant's ground model measures the touchdown.

use autopilot::pilot::landing::law::LandingPhase;
use autopilot::vehicle::{CommandOutcome, FlightMode, Home, LandedState, Notice, Vehicle, VehicleCommand};
use missions::{Mission, MissionCommand, Start};
use morphsim::vehicle::{SimVehicle, VehicleSetup, STEP_S};
use sim::Aircraft;

fn home() -> Home {
    Home { lat_deg: 47.397742, lon_deg: 8.545594, altitude_amsl_m: 488.0, heading_rad: 0.0 }
}

/// Flies up to `seconds`, collecting notices and the landed states seen (each once,
/// in order), until `done` holds.
fn fly_until(
    v: &mut SimVehicle,
    seconds: f64,
    notices: &mut Vec<Notice>,
    states: &mut Vec<LandedState>,
    done: impl Fn(&SimVehicle) -> bool,
) {
    for _ in 0..(seconds / STEP_S).round() as usize {
        v.step();
        while let Some(n) = v.poll_notice() {
            notices.push(n);
        }
        let s = v.telemetry().landed_state;
        if states.last() != Some(&s) {
            states.push(s);
        }
        if done(v) {
            return;
        }
    }
}

fn said(notices: &[Notice], start: &str) -> bool {
    notices.iter().any(|n| n.text.starts_with(start))
}

/// `missions/examples/circuit-land.toml` headless: takeoff, circuit, NAV_LAND; it
/// passes `landed` (touchdown near the aim point, at rest and disarmed at the end)
/// and reports the touchdown in the summary.
#[test]
fn the_circuit_scenario_lands_near_its_aim_point_and_passes() {
    use autopilot::control::ControllerKind;
    use morphsim::flight::{FlightSetup, Preset};
    use morphsim::summary::summary;
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../missions/examples/circuit-land.toml");
    let sc = missions::Scenario::from_file(&path).unwrap();
    let rec = FlightSetup::new(&sc, &Aircraft::default_aircraft(), 1, Preset::Default).unwrap().fly(ControllerKind::Mpc).unwrap();
    let s = summary(&sc, std::slice::from_ref(&rec));
    let c = &s.controllers["mpc"];
    assert!(s.passed, "{:?}", c.criteria);
    let [l] = c.landings[..] else { panic!("one landing: {:?}", c.landings) };
    println!(
        "touchdown {:.1} m from the aim point, sink {:.2} m/s at {:.1} m/s",
        l.distance_from_aim_m, l.sink_rate_mps, l.airspeed_mps
    );
    assert!(!l.hard && l.sink_rate_mps < 1.0 && l.distance_from_aim_m < 100.0 && l.right_m.abs() < 5.0, "{l:?}");
    let json = serde_json::to_value(&s).unwrap();
    assert!(json["controllers"]["mpc"]["landings"][0]["distance_from_aim_m"].is_f64(), "{json}");
}

/// From the runway: arm, TAKEOFF mode, then MAV_CMD_DO_LAND_START: AUTO from the
/// mission's DO_LAND_START, its waypoint, NAV_LAND. The landed state goes ON_GROUND,
/// TAKEOFF, IN_AIR, LANDING, ON_GROUND; the motor disarms LAND_DISARMDELAY after
/// the touchdown, with ArduPlane's texts.
#[test]
fn do_land_start_lands_from_takeoff_mode_through_every_landed_state() {
    let setup = VehicleSetup {
        home: home(),
        start: Start::Ground,
        xi: 1.0,
        params: vec![("LAND_DISARMDELAY".into(), 5.0), ("RTL_AUTOLAND".into(), 2.0)],
        ..VehicleSetup::paper(Aircraft::default_aircraft())
    };
    let mut v = SimVehicle::new(setup).unwrap();
    let (mut notices, mut states) = (Vec::new(), vec![v.telemetry().landed_state]);
    let ltp = home().tangent_plane();
    let point = |north: f64, east: f64| ltp.to_geodetic(north, east);
    let (lat_wp, lon_wp) = point(-1200.0, 0.0);
    let (lat_land, lon_land) = point(200.0, 0.0);
    let mission = Mission {
        items: vec![
            MissionCommand::LoiterUnlimited { lat_deg: lat_wp, lon_deg: lon_wp, altitude_m: 600.0, radius_m: 0.0 },
            MissionCommand::LandStart,
            MissionCommand::Waypoint { lat_deg: lat_wp, lon_deg: lon_wp, altitude_m: 548.0, acceptance_radius_m: 100.0 },
            MissionCommand::Land { lat_deg: lat_land, lon_deg: lon_land, altitude_m: 488.0 },
        ],
    };
    assert_eq!(v.command(VehicleCommand::SetMission(mission)), CommandOutcome::Accepted);
    assert!(matches!(v.command(VehicleCommand::LandStart), CommandOutcome::Denied { .. }), "not on the ground");
    assert_eq!(v.command(VehicleCommand::Arm { arm: true, force: false }), CommandOutcome::Accepted);
    assert_eq!(v.command(VehicleCommand::SetMode(FlightMode::Takeoff)), CommandOutcome::Accepted);
    fly_until(&mut v, 90.0, &mut notices, &mut states, |v| v.autopilot().expect("the autopilot flies").takeoff_phase().is_none());
    assert_eq!(v.command(VehicleCommand::LandStart), CommandOutcome::Accepted);
    assert_eq!((v.telemetry().mode, v.telemetry().mission_seq), (FlightMode::Auto, 1));
    fly_until(&mut v, 400.0, &mut notices, &mut states, |v| !v.telemetry().armed);
    let t = v.telemetry();
    assert!(!t.armed && !t.in_air && t.landed_state == LandedState::OnGround, "{notices:?}");
    assert_eq!(
        states,
        [LandedState::OnGround, LandedState::Takeoff, LandedState::InAir, LandedState::Landing, LandedState::OnGround]
    );
    for text in
        ["Landing approach start at", "Landing glide slope", "Flare ", "Landed ", "Auto disarmed", "Distance from LAND point="]
    {
        assert!(said(&notices, text), "{text}: {notices:?}");
    }
    fly_until(&mut v, 5.0, &mut notices, &mut states, |_| false);
    assert_eq!(v.telemetry().airspeed_mps, 0.0, "at rest");
    let [l] = v.landings() else { panic!("{:?}", v.landings()) };
    assert!(!l.hard && l.distance_from_aim_m < 150.0, "{l:?}");
    // As on ArduPlane: in the landing sequence and no takeoff next, it does not
    // arm again, and says so once a second, until a mission starting with
    // NAV_TAKEOFF is current.
    match v.command(VehicleCommand::Arm { arm: true, force: false }) {
        CommandOutcome::Failed { reason } => assert_eq!(reason, "Arm: In landing sequence"),
        other => panic!("armed in the landing sequence: {other:?}"),
    }
    fly_until(&mut v, 1.5, &mut notices, &mut states, |_| false);
    assert_eq!(v.autopilot().expect("the autopilot").prearm_failure(), Some(autopilot::vehicle::ArmingCheck::InLandingSequence));
    let again = Mission {
        items: vec![
            MissionCommand::Takeoff { pitch_deg: 0.0, altitude_m: 600.0 },
            MissionCommand::LoiterUnlimited { lat_deg: lat_wp, lon_deg: lon_wp, altitude_m: 600.0, radius_m: 0.0 },
        ],
    };
    assert_eq!(v.command(VehicleCommand::SetMission(again)), CommandOutcome::Accepted);
    assert_eq!(v.command(VehicleCommand::Arm { arm: true, force: false }), CommandOutcome::Accepted);
}

/// In the air over home heading north, MAV_CMD_NAV_LAND (the generic identity's):
/// AUTOLAND flies to the final approach fix 3 deg of glide path behind home, turns
/// onto the runway heading and lands at home.
#[test]
fn autoland_flies_to_the_final_approach_fix_and_lands_at_home() {
    let setup = VehicleSetup {
        home: home(),
        altitude_m: 548.0,
        airspeed_mps: 35.0,
        xi: 1.0,
        params: vec![("LAND_DISARMDELAY".into(), 3.0)],
        ..VehicleSetup::paper(Aircraft::default_aircraft())
    };
    let mut v = SimVehicle::new(setup).unwrap();
    assert_eq!(v.command(VehicleCommand::Land), CommandOutcome::Accepted);
    assert_eq!(v.telemetry().mode, FlightMode::Land);
    let (mut notices, mut states) = (Vec::new(), Vec::new());
    fly_until(&mut v, 400.0, &mut notices, &mut states, |v| !v.telemetry().armed);
    assert!(!v.telemetry().armed && !v.telemetry().in_air, "{notices:?}");
    assert!(said(&notices, "AUTOLAND: final approach from 1145m"), "{notices:?}");
    assert_eq!(states, [LandedState::InAir, LandedState::Landing, LandedState::OnGround]);
    assert_eq!(v.autopilot().expect("the autopilot flies").landing_phase(), Some(LandingPhase::Rollout));
    let [l] = v.landings() else { panic!("{:?}", v.landings()) };
    println!("AUTOLAND: {l}");
    assert!(!l.hard && l.distance_from_aim_m < 150.0 && l.right_m.abs() < 10.0, "{l:?}");
    assert!(matches!(v.command(VehicleCommand::Land), CommandOutcome::Denied { .. }), "on the ground");
}

/// AUTOLAND entered off the runway's line, as MAVSDK's `action.land()` after a climb-out
/// (ahead of home, flying away) or from abeam: the base leg lines the aircraft up, so
/// it touches down on the runway (half-width 15 m of the default 30 m) within 5 deg of
/// its heading; flown straight to the fix it passed the fix crossing the line.
#[test]
fn autoland_from_off_the_line_touches_down_lined_up_on_the_runway() {
    let cases = [
        (100.0, 2000.0, 0.0, 0.0),
        (100.0, 0.0, 1500.0, 90.0),
        (100.0, -3000.0, -1200.0, 200.0),
        (50.0, 800.0, 0.0, 0.0),
        (50.0, 300.0, 200.0, 30.0),
    ];
    for (height_m, north_m, east_m, heading_deg) in cases {
        let setup = VehicleSetup {
            home: home(),
            altitude_m: 488.0 + height_m,
            airspeed_mps: 35.0,
            xi: 1.0,
            params: vec![("LAND_DISARMDELAY".into(), 3.0)],
            ..VehicleSetup::paper(Aircraft::default_aircraft())
        };
        let mut v = SimVehicle::new(setup).unwrap();
        let mut s = v.world().truth();
        (s.north, s.east, s.heading) = (north_m, east_m, f64::to_radians(heading_deg));
        v.put_at(s);
        assert_eq!(v.command(VehicleCommand::Land), CommandOutcome::Accepted);
        let (mut notices, mut states) = (Vec::new(), Vec::new());
        fly_until(&mut v, 600.0, &mut notices, &mut states, |v| !v.telemetry().in_air);
        let t = v.telemetry();
        assert!(!t.in_air, "from ({north_m}, {east_m}): never landed: {notices:?}");
        let s = v.world().truth();
        // The runway runs north from home: across it is east.
        let heading_error_deg = sim::lateral::wrap_pi(s.heading).to_degrees();
        println!("AUTOLAND from ({north_m}, {east_m}, {heading_deg} deg): {:.1} m right, {heading_error_deg:.1} deg", s.east);
        assert!(s.east.abs() < 15.0 && heading_error_deg.abs() < 5.0, "from ({north_m}, {east_m}): {s:?} {notices:?}");
        let [l] = v.landings() else { panic!("{:?}", v.landings()) };
        assert!(!l.hard && l.distance_from_aim_m < 300.0, "{l:?}");
    }
}

/// MAVSDK's takeoff_and_land.py: TAKEOFF from the runway, and a land command soon after
/// the liftoff, low and climbing out ahead of home. The landing comes round and touches
/// down lined up on the runway.
#[test]
fn a_land_command_in_the_climb_out_touches_down_lined_up_on_the_runway() {
    for after_liftoff_s in [5.0, 20.0, 40.0] {
        let setup = VehicleSetup {
            home: home(),
            start: Start::Ground,
            xi: 1.0,
            params: vec![("LAND_DISARMDELAY".into(), 3.0)],
            ..VehicleSetup::paper(Aircraft::default_aircraft())
        };
        let mut v = SimVehicle::new(setup).unwrap();
        assert_eq!(v.command(VehicleCommand::Arm { arm: true, force: false }), CommandOutcome::Accepted);
        assert_eq!(v.command(VehicleCommand::SetMode(FlightMode::Takeoff)), CommandOutcome::Accepted);
        let (mut notices, mut states) = (Vec::new(), Vec::new());
        fly_until(&mut v, 120.0, &mut notices, &mut states, |v| v.telemetry().in_air);
        fly_until(&mut v, after_liftoff_s, &mut notices, &mut states, |_| false);
        let h = v.telemetry().relative_altitude_m();
        assert_eq!(v.command(VehicleCommand::Land), CommandOutcome::Accepted, "{notices:?}");
        fly_until(&mut v, 900.0, &mut notices, &mut states, |v| !v.telemetry().in_air);
        let first: Vec<_> = notices.iter().take(12).collect();
        assert!(!v.telemetry().in_air, "{after_liftoff_s} s after liftoff: never landed: {first:?}");
        let s = v.world().truth();
        let heading_error_deg = sim::lateral::wrap_pi(s.heading).to_degrees();
        println!(
            "land {after_liftoff_s} s after liftoff at {h:.0} m: {:.1} m right, {heading_error_deg:.1} deg, {:.0} m north",
            s.east, s.north
        );
        assert!(s.east.abs() < 15.0 && heading_error_deg.abs() < 5.0, "{after_liftoff_s} s: {s:?} {notices:?}");
        let [l] = v.landings() else { panic!("{:?}", v.landings()) };
        assert!(!l.hard && l.distance_from_aim_m < 300.0, "{l:?}");
    }
}
