//! The battery monitor and failsafe through the `Vehicle` contract, as ArduPlane's:
//! the simulated pack (its voltage under load, the charge used) against
//! BATT_LOW_VOLT / BATT_CRT_MAH ..., ArduPilot's texts, the BATT_FS_*_ACT actions,
//! and ArduPlane's arming checks (battery, DO_LAND_START without RTL_AUTOLAND).

use autopilot::vehicle::{
    names, BatteryFailsafe, CommandOutcome, FlightMode, Home, Notice, Severity, SystemHealth, Vehicle, VehicleCommand,
};
use missions::{Mission, MissionCommand, Start};
use morphsim::vehicle::{SimVehicle, VehicleSetup, STEP_S};
use sim::Aircraft;

fn in_the_air(params: &[(&str, f64)]) -> SimVehicle {
    let setup = VehicleSetup {
        params: params.iter().map(|&(n, v)| (n.to_owned(), v)).collect(),
        ..VehicleSetup::paper(Aircraft::default_aircraft())
    };
    SimVehicle::new(setup).unwrap()
}

fn on_the_runway(params: &[(&str, f64)]) -> SimVehicle {
    let home = Home { lat_deg: -35.363261, lon_deg: 149.16523, altitude_amsl_m: 584.0, heading_rad: 0.0 };
    let setup = VehicleSetup {
        home,
        start: Start::Ground,
        params: params.iter().map(|&(n, v)| (n.to_owned(), v)).collect(),
        ..VehicleSetup::paper(Aircraft::default_aircraft())
    };
    SimVehicle::new(setup).unwrap()
}

fn set(v: &mut SimVehicle, name: &str, value: f64) {
    let index = v.params().index_of(name).unwrap();
    assert_eq!(v.command(VehicleCommand::SetParam { index, value }), CommandOutcome::Accepted, "{name}");
}

fn fly(v: &mut SimVehicle, seconds: f64, notices: &mut Vec<Notice>) {
    for _ in 0..(seconds / STEP_S).round() as usize {
        v.step();
        while let Some(n) = v.poll_notice() {
            notices.push(n);
        }
    }
}

fn battery_texts(notices: &[Notice]) -> Vec<&Notice> {
    notices.iter().filter(|n| n.text.starts_with("Battery")).collect()
}

/// ArduPilot's "Battery 1 is low 10.50V used 1200 mAh" for the reading `v` has now.
fn expected_text(kind: &str, v: &SimVehicle) -> String {
    let b = v.telemetry().battery;
    format!("Battery 1 is {kind} {:.2}V used {:.0} mAh", b.voltage_v, b.consumed_mah)
}

#[test]
fn a_low_voltage_warns_after_batt_low_timer_and_the_default_action_keeps_the_mode() {
    let mut v = in_the_air(&[]);
    let mut notices = Vec::new();
    fly(&mut v, 1.0, &mut notices);
    // In cruise the pack sags under load: the threshold between the loaded and the
    // open-circuit voltage is crossed only because of the load.
    let b = v.telemetry().battery;
    assert!(b.current_a > 1.0, "{b:?}");
    set(&mut v, names::BATT_LOW_VOLT, b.voltage_v + 1.0);
    fly(&mut v, 9.5, &mut notices);
    assert!(battery_texts(&notices).is_empty(), "BATT_LOW_TIMER 10 s: {notices:?}");
    assert_eq!(v.telemetry().battery_failsafe, BatteryFailsafe::None);
    fly(&mut v, 1.0, &mut notices);
    let texts = battery_texts(&notices);
    assert_eq!(texts.len(), 1, "{notices:?}");
    assert_eq!(texts[0].severity, Severity::Warning);
    // The text's reading is within one monitor period of the present one.
    let (expected, got) = (expected_text("low", &v), &texts[0].text);
    assert_eq!(expected.split(' ').take(4).collect::<Vec<_>>(), got.split(' ').take(4).collect::<Vec<_>>(), "{got}");
    let t = v.telemetry();
    assert_eq!((t.mode, t.battery_failsafe, t.health), (FlightMode::Cruise, BatteryFailsafe::Low, SystemHealth::Critical));
    // It is said once: the failsafe only rises.
    fly(&mut v, 5.0, &mut notices);
    assert_eq!(battery_texts(&notices).len(), 1, "{notices:?}");
}

#[test]
fn critical_capacity_with_batt_fs_crt_act_1_turns_home_at_once() {
    let mut v = in_the_air(&[(names::BATT_FS_CRT_ACT, 1.0)]);
    let mut notices = Vec::new();
    fly(&mut v, 1.0, &mut notices);
    let b = v.telemetry().battery;
    set(&mut v, names::BATT_CRT_MAH, b.capacity_mah - b.consumed_mah + 100.0);
    fly(&mut v, 0.2, &mut notices);
    let texts = battery_texts(&notices);
    assert_eq!(texts.len(), 1, "{notices:?}");
    assert!(texts[0].text.starts_with("Battery 1 is critical ") && texts[0].text.ends_with(" mAh"), "{texts:?}");
    let t = v.telemetry();
    assert_eq!((t.mode, t.battery_failsafe), (FlightMode::Rtl, BatteryFailsafe::Critical));
}

#[test]
fn the_land_action_flies_the_landing_sequence_or_else_rtl() {
    for with_landing in [true, false] {
        let mut v = in_the_air(&[(names::BATT_FS_LOW_ACT, 2.0)]);
        let home = v.telemetry().home;
        let ltp = home.tangent_plane();
        let (lat, lon) = ltp.to_geodetic(3000.0, 0.0);
        let mut items =
            vec![MissionCommand::Waypoint { lat_deg: lat, lon_deg: lon, altitude_m: 5000.0, acceptance_radius_m: 100.0 }];
        if with_landing {
            items.push(MissionCommand::LandStart);
            items.push(MissionCommand::Waypoint { lat_deg: lat, lon_deg: lon, altitude_m: 4900.0, acceptance_radius_m: 100.0 });
        }
        assert_eq!(v.command(VehicleCommand::SetMission(Mission { items })), CommandOutcome::Accepted);
        let mut notices = Vec::new();
        fly(&mut v, 0.5, &mut notices);
        let b = v.telemetry().battery;
        set(&mut v, names::BATT_LOW_MAH, b.capacity_mah - b.consumed_mah + 100.0);
        fly(&mut v, 0.2, &mut notices);
        assert_eq!(battery_texts(&notices).len(), 1, "{notices:?}");
        let t = v.telemetry();
        if with_landing {
            // AUTO from the DO_LAND_START (item 1), which runs at once: on to item 2.
            assert_eq!((t.mode, t.mission_seq), (FlightMode::Auto, 2), "{notices:?}");
            assert!(notices.iter().any(|n| n.text == "Mission: 2 LandStart"), "{notices:?}");
        } else {
            assert_eq!(t.mode, FlightMode::Rtl, "no DO_LAND_START: RTL, {notices:?}");
        }
    }
}

#[test]
fn arming_checks_refuse_with_arduplanes_texts() {
    // Below BATT_ARM_VOLT; ARMING_CHECK 0 and a forced arm skip the checks.
    let mut v = on_the_runway(&[(names::BATT_ARM_VOLT, 1000.0)]);
    let arm = VehicleCommand::Arm { arm: true, force: false };
    assert_eq!(v.command(arm.clone()).reason(), Some("Arm: Battery 1 below minimum arming voltage"));
    assert!(!v.telemetry().armed);
    set(&mut v, names::ARMING_CHECK, 0.0);
    assert_eq!(v.command(arm.clone()), CommandOutcome::Accepted);
    let mut v = on_the_runway(&[(names::BATT_LOW_MAH, 1e7)]);
    assert_eq!(v.command(arm.clone()).reason(), Some("Arm: Battery 1 low capacity failsafe"));
    assert_eq!(v.command(VehicleCommand::Arm { arm: true, force: true }), CommandOutcome::Accepted);

    // A DO_LAND_START while RTL_AUTOLAND is 0.
    let mut v = on_the_runway(&[]);
    let (lat, lon) = v.telemetry().home.tangent_plane().to_geodetic(2000.0, 0.0);
    let items = vec![MissionCommand::LandStart, MissionCommand::Land { lat_deg: lat, lon_deg: lon, altitude_m: 584.0 }];
    assert_eq!(v.command(VehicleCommand::SetMission(Mission { items })), CommandOutcome::Accepted);
    assert_eq!(v.command(arm.clone()).reason(), Some("Arm: DO_LAND_START set and RTL_AUTOLAND disabled"));
    set(&mut v, names::RTL_AUTOLAND, 2.0);
    assert_eq!(v.command(arm), CommandOutcome::Accepted);
}

/// RTL_AUTOLAND 2: an RTL flies the landing sequence at once (AUTO from the DO_LAND_START).
#[test]
fn rtl_autoland_2_flies_the_landing_sequence_on_rtl() {
    let mut v = in_the_air(&[(names::RTL_AUTOLAND, 2.0)]);
    let (lat, lon) = v.telemetry().home.tangent_plane().to_geodetic(3000.0, 0.0);
    let items = vec![
        MissionCommand::Waypoint { lat_deg: lat, lon_deg: lon, altitude_m: 5000.0, acceptance_radius_m: 100.0 },
        MissionCommand::LandStart,
        MissionCommand::Waypoint { lat_deg: lat, lon_deg: lon, altitude_m: 4900.0, acceptance_radius_m: 100.0 },
    ];
    assert_eq!(v.command(VehicleCommand::SetMission(Mission { items })), CommandOutcome::Accepted);
    assert_eq!(v.command(VehicleCommand::SetMode(FlightMode::Rtl)), CommandOutcome::Accepted);
    fly(&mut v, 0.1, &mut Vec::new());
    let t = v.telemetry();
    assert_eq!((t.mode, t.mission_seq), (FlightMode::Auto, 2));
}
