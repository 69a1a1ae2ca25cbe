//! Manual flying through the `Vehicle` contract, as the bridge drives it: FBWA
//! from RC overrides banks and pitches to the angles the sticks ask for, with the
//! aircraft's own longitudinal dynamics; without RC input the manual modes are
//! refused in the air, and losing it there ends in the RC failsafe's LOITER.

use autopilot::pilot::manual::rc::{StickAxis, StickInput, Sticks};
use autopilot::vehicle::{CommandOutcome, FlightMode, Notice, Vehicle, VehicleCommand};
use mavlink_bridge::rc::{
    stick_from_pulse, throttle_from_pulse, RcOverride, DEAD_ZONE_US, PULSE_MAX_US, PULSE_MIN_US, PULSE_TRIM_US,
};
use morphsim::vehicle::{SimVehicle, VehicleSetup, STEP_S};
use sim::events::FlightEvent;
use sim::Aircraft;

/// The pulse, us, that puts a centred stick at `stick` (0..1 above trim).
fn pulse_for(stick: f64) -> u16 {
    let high = PULSE_TRIM_US + DEAD_ZONE_US;
    (high + stick * (PULSE_MAX_US - high)).round() as u16
}

fn in_air(xi: f64) -> SimVehicle {
    SimVehicle::new(VehicleSetup { xi, ..VehicleSetup::paper(Aircraft::default_aircraft()) }).unwrap()
}

/// Flies `seconds`, sending `rc` once a second (inside RC_OVERRIDE_TIME's 3 s);
/// returns the bank and pitch at the end, rad, and panics on a stall.
fn fly(v: &mut SimVehicle, rc: Option<[u16; 8]>, seconds: f64, notices: &mut Vec<Notice>) -> (f64, f64) {
    let steps = (seconds / STEP_S).round() as usize;
    let per_second = (1.0 / STEP_S).round() as usize;
    for i in 0..steps {
        if let (Some(raw), 0) = (rc, i % per_second) {
            assert_eq!(v.command(VehicleCommand::Sticks(RcOverride::from_raw(raw).stick_input())), CommandOutcome::Accepted);
        }
        v.step();
        while let Some(n) = v.poll_notice() {
            notices.push(n);
        }
        for e in v.world().events() {
            assert!(!matches!(e, FlightEvent::StallStarted { .. } | FlightEvent::DepartureStarted { .. }), "{e}");
        }
    }
    let t = v.telemetry();
    (t.roll_rad, t.theta_rad)
}

#[test]
fn fbwa_banks_and_pitches_to_the_stick_angles() {
    let mut v = in_air(1.0);
    let mut notices = Vec::new();
    // Without RC input FBWA is accepted, as ArduPlane: centred sticks and idle throttle,
    // wings level, and no RC failsafe (no overrides were lost).
    assert_eq!(v.command(VehicleCommand::SetMode(FlightMode::Fbwa)), CommandOutcome::Accepted);
    let (bank, _) = fly(&mut v, None, 6.0, &mut notices);
    assert_eq!(v.telemetry().mode, FlightMode::Fbwa, "{notices:?}");
    assert!(bank.abs() < 1f64.to_radians(), "bank {} deg", bank.to_degrees());
    // Roll stick at 0.5 of ROLL_LIMIT_DEG's 45 deg: 22.5 deg right; pitch stick for
    // 5 deg (PTCH_LIM_MAX_DEG 20); throttle at 80 %.
    let roll = pulse_for(0.5);
    let pitch = pulse_for(0.25);
    let throttle = 1900 - (0.2f64 * (1900.0 - 1130.0)).round() as u16;
    let rc = [roll, pitch, throttle, 1500, 0, 0, 0, 0];
    assert_eq!(v.command(VehicleCommand::Sticks(RcOverride::from_raw(rc).stick_input())), CommandOutcome::Accepted);
    assert_eq!(v.command(VehicleCommand::SetMode(FlightMode::Fbwa)), CommandOutcome::Accepted);
    let (bank, theta) = fly(&mut v, Some(rc), 15.0, &mut notices);
    let want_bank = stick_from_pulse(f64::from(roll)) * 45f64.to_radians();
    let want_theta = stick_from_pulse(f64::from(pitch)) * 20f64.to_radians();
    println!(
        "bank {:.2} deg (asked {:.2}), pitch {:.2} deg (asked {:.2})",
        bank.to_degrees(),
        want_bank.to_degrees(),
        theta.to_degrees(),
        want_theta.to_degrees()
    );
    assert!((bank - want_bank).abs() < 0.5f64.to_radians(), "bank {} deg", bank.to_degrees());
    assert!((theta - want_theta).abs() < 1f64.to_radians(), "pitch {} deg", theta.to_degrees());
    // Sticks centred: wings level.
    let centred = [1500, pitch, throttle, 1500, 0, 0, 0, 0];
    let (bank, _) = fly(&mut v, Some(centred), 8.0, &mut notices);
    assert!(bank.abs() < 0.5f64.to_radians(), "bank {} deg", bank.to_degrees());
    let want = Sticks {
        roll: 0.0,
        pitch: stick_from_pulse(f64::from(pitch)),
        throttle: throttle_from_pulse(f64::from(throttle)),
        yaw: 0.0,
    };
    assert_eq!((v.telemetry().sticks, v.telemetry().sticks_live), (want, true));
    // The RC stops: after RC_OVERRIDE_TIME (3 s) and the 1.5 s failsafe, LOITER.
    fly(&mut v, None, 6.0, &mut notices);
    assert_eq!(v.telemetry().mode, FlightMode::Loiter);
    assert!(notices.iter().any(|n| n.text.starts_with("RC failsafe")), "{notices:?}");
    assert_eq!((v.telemetry().sticks, v.telemetry().sticks_live), (Sticks::default(), false));
}

#[test]
fn a_stick_out_of_range_is_refused_whole() {
    let mut v = in_air(1.0);
    for bad in [StickAxis::Set(1.5), StickAxis::Set(f64::NAN), StickAxis::Set(-1.01)] {
        let input = StickInput { roll: StickAxis::Set(0.5), pitch: bad, throttle: StickAxis::Keep, yaw: StickAxis::Keep };
        let outcome = v.command(VehicleCommand::Sticks(input));
        assert!(matches!(&outcome, CommandOutcome::Denied { reason } if reason.contains("pitch stick")), "{outcome:?}");
    }
    let throttle =
        StickInput { roll: StickAxis::Keep, pitch: StickAxis::Keep, throttle: StickAxis::Set(-0.1), yaw: StickAxis::Keep };
    assert!(matches!(v.command(VehicleCommand::Sticks(throttle)), CommandOutcome::Denied { .. }));
    v.step();
    assert_eq!((v.telemetry().sticks, v.telemetry().sticks_live), (Sticks::default(), false), "nothing taken");
}

/// MANUAL: the roll stick moves the ailerons (ArduPlane's MANUAL: the sticks drive
/// the surfaces), the aircraft rolls, and centred it keeps its bank but for the
/// spiral mode; STABILIZE: centred sticks level the wings.
#[test]
fn manual_holds_the_bank_and_stabilize_levels_it() {
    let mut v = in_air(0.0);
    let mut notices = Vec::new();
    let throttle = 1900 - (0.2f64 * (1900.0 - 1130.0)).round() as u16;
    let trim_pitch = 1500;
    let right = [pulse_for(0.3), trim_pitch, throttle, 1500, 0, 0, 0, 0];
    assert_eq!(v.command(VehicleCommand::Sticks(RcOverride::from_raw(right).stick_input())), CommandOutcome::Accepted);
    assert_eq!(v.command(VehicleCommand::SetMode(FlightMode::Manual)), CommandOutcome::Accepted);
    // 0.3 of full stick for 1 s: 0.3 of the aileron's travel.
    fly(&mut v, Some(right), 1.0, &mut notices);
    let aileron = v.telemetry().aileron;
    assert!((aileron - 0.3).abs() < 0.01, "the aileron follows the stick: {aileron}");
    let centred = [1500, trim_pitch, throttle, 1500, 0, 0, 0, 0];
    let (held, _) = fly(&mut v, Some(centred), 1.0, &mut notices);
    let (later, _) = fly(&mut v, Some(centred), 1.0, &mut notices);
    assert!(held.to_degrees() > 10.0, "banked {} deg", held.to_degrees());
    // The short wing at the paper's point (C_L 1.4) is spirally unstable: centred, the
    // bank creeps on (measured: 20 then 27 deg a second later), it does not snap back.
    assert!(later > held && later - held < 10f64.to_radians(), "{} then {} deg", held.to_degrees(), later.to_degrees());
    assert_eq!(v.command(VehicleCommand::SetMode(FlightMode::Stabilize)), CommandOutcome::Accepted);
    let (level, _) = fly(&mut v, Some(centred), 4.0, &mut notices);
    assert!(level.abs() < 1f64.to_radians(), "bank {} deg", level.to_degrees());
    // An automatic mode takes over from where the pilot left.
    assert_eq!(v.command(VehicleCommand::SetMode(FlightMode::Cruise)), CommandOutcome::Accepted);
    fly(&mut v, None, 10.0, &mut notices);
    assert_eq!(v.telemetry().mode, FlightMode::Cruise);
}

/// FBWA with the sticks centred and the throttle at the trim's: with PTCH_TRIM_DEG at
/// the pitch of level flight (the trim's, 40 m/s at 5000 m) the aircraft flies level;
/// with ArduPlane's default 0 it holds zero pitch, a descent at the trim angle of attack.
#[test]
fn fbwa_centred_sticks_fly_level_at_the_pitch_trim() {
    let aircraft = Aircraft::default_aircraft();
    let trim = sim::trim(&aircraft, 40.0, 5000.0, 0.0, 0.0).unwrap();
    let low = PULSE_MIN_US + DEAD_ZONE_US;
    let throttle = (low + trim.controls.throttle * (PULSE_MAX_US - low)).round() as u16;
    let rc = [1500, 1500, throttle, 1500, 0, 0, 0, 0];
    let mut climbs = Vec::new();
    for pitch_trim_deg in [trim.state.theta.to_degrees(), 0.0] {
        let mut v = in_air(0.0);
        let index = v.params().index_of("PTCH_TRIM_DEG").expect("PTCH_TRIM_DEG");
        assert_eq!(v.command(VehicleCommand::SetParam { index, value: pitch_trim_deg }), CommandOutcome::Accepted);
        assert_eq!(v.command(VehicleCommand::Sticks(RcOverride::from_raw(rc).stick_input())), CommandOutcome::Accepted);
        assert_eq!(v.command(VehicleCommand::SetMode(FlightMode::Fbwa)), CommandOutcome::Accepted);
        let start_m = v.telemetry().altitude_amsl_m;
        let mut notices = Vec::new();
        let (_, theta) = fly(&mut v, Some(rc), 40.0, &mut notices);
        let climb_m = v.telemetry().altitude_amsl_m - start_m;
        println!("PTCH_TRIM_DEG {pitch_trim_deg:.2}: pitch {:.2} deg, {climb_m:.1} m in 40 s", theta.to_degrees());
        assert!((theta.to_degrees() - pitch_trim_deg).abs() < 1.0, "pitch {} deg", theta.to_degrees());
        climbs.push(climb_m);
    }
    assert!(climbs[0].abs() < 20.0, "trimmed: {:.1} m in 40 s", climbs[0]);
    assert!(climbs[1] < -50.0, "untrimmed: {:.1} m in 40 s", climbs[1]);
}
