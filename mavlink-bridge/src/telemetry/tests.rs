use mavlink::dialects::ardupilotmega::*;

use super::*;
use interface::Home;

#[test]
fn every_stream_builds_even_from_nan() {
    let mut t = VehicleTelemetry::level_at(5000.0, 40.0, Home::default());
    let ctx = Context {
        identity: Identity::ArdupilotPlane,
        unix_epoch_us: 1_700_000_000_000_000,
        rx_errors: 3,
        rx_drop_rate_cpct: 0,
        signing_rejects: Some(2),
        startup: StartupState::READY,
        battery_monitor: MonitorKind::VoltageAndCurrent,
        rc_pulses_us: [0; crate::rc::RC_CHANNELS],
    };
    // In GUIDED, so that POSITION_TARGET_GLOBAL_INT has a point to report.
    t.guided_target = Some(interface::GuidedPoint { lat_deg: 47.4, lon_deg: 8.5, altitude_amsl_m: 5000.0 });
    // With the fence enabled, so that FENCE_STATUS is sent.
    t.fence = interface::FenceStatus { present: true, enabled: true, breaches: 4, ..Default::default() };
    for s in STREAMS {
        let mut n = 0;
        for_each(s.id, &t, &ctx, 1, |m| {
            assert_eq!(mavlink::Message::message_id(m), s.id);
            n += 1;
        });
        assert!(n >= 1, "{}", s.id);
    }
    t.altitude_amsl_m = f64::NAN;
    t.airspeed_mps = f64::INFINITY;
    t.downrange_m = f64::NEG_INFINITY;
    t.lat_deg = f64::NAN;
    t.heading_rad = f64::INFINITY;
    t.velocity_north_mps = 1e9;
    t.time_s = f64::NAN;
    t.fence.breach_time_s = f64::INFINITY;
    for s in STREAMS {
        for_each(s.id, &t, &ctx, 1, |_| {});
    }
}

/// ArduPilot's conventions: a pack above one field's 65.534 V spreads over the cell
/// fields (SYS_STATUS reads "not sent"); WIND gives where the wind comes from.
#[test]
fn battery_and_wind_follow_ardupilot() {
    let mut t = VehicleTelemetry::level_at(5000.0, 40.0, Home::default());
    t.battery.voltage_v = 380.123;
    t.battery.current_a = 80.0;
    t.wind_ne_mps = (0.0, -8.0); // blowing west: from the east
    let MavMessage::BATTERY_STATUS(b) = battery_status(&t, MonitorKind::VoltageAndCurrent) else { unreachable!() };
    let fields: Vec<u16> = b.voltages.iter().copied().filter(|v| *v != u16::MAX).collect();
    assert_eq!(fields.iter().map(|v| u32::from(*v)).sum::<u32>(), 380_123, "{fields:?}");
    assert!(fields.iter().all(|v| *v <= 65534) && fields.len() == 6);
    assert_eq!(b.current_battery, 8000);
    assert_eq!(sys_status_voltage_mv(380.123), u16::MAX);
    assert_eq!(sys_status_voltage_mv(50.4), 50_400);
    let MavMessage::WIND(w) = wind(&t) else { unreachable!() };
    assert!((w.direction - 90.0).abs() < 1e-4 && (w.speed - 8.0).abs() < 1e-6 && w.speed_z == 0.0, "{w:?}");
    t.wind_ne_mps = (8.0, 0.0); // blowing north: from the south (ArduPilot's atan2 gives -180)
    let MavMessage::WIND(w) = wind(&t) else { unreachable!() };
    assert!((w.direction.abs() - 180.0).abs() < 1e-4, "{w:?}");
}

#[test]
fn intervals_are_clamped_never_panic() {
    assert_eq!(interval_from_secs(0.05), Duration::from_millis(50));
    assert_eq!(interval_from_secs(1e-9), MIN_INTERVAL);
    assert_eq!(interval_from_secs(3.4e32), MAX_INTERVAL);
    assert_eq!(interval_from_secs(f64::INFINITY), MAX_INTERVAL);
    assert_eq!(interval_from_secs(f64::NAN), MIN_INTERVAL);
    assert_eq!(interval_from_secs(-1.0), MIN_INTERVAL);
}

#[test]
fn heartbeat_is_ardupilot_plane() {
    let t = VehicleTelemetry::level_at(5000.0, 40.0, Home::default());
    let ctx = Context {
        identity: Identity::ArdupilotPlane,
        unix_epoch_us: 0,
        rx_errors: 0,
        rx_drop_rate_cpct: 0,
        signing_rejects: None,
        startup: StartupState::READY,
        battery_monitor: MonitorKind::VoltageAndCurrent,
        rc_pulses_us: [0; crate::rc::RC_CHANNELS],
    };
    let MavMessage::HEARTBEAT(hb) = heartbeat(&t, &ctx) else { unreachable!() };
    assert_eq!(hb.custom_mode, 7);
    assert_eq!(hb.mavtype, MavType::MAV_TYPE_FIXED_WING);
    assert!(hb.base_mode.contains(mavlink::dialects::ardupilotmega::MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED));
    assert_eq!(hb.system_status, MavState::MAV_STATE_ACTIVE);
    // Armed on the runway: STANDBY until the takeoff starts, as ArduPlane.
    let runway = VehicleTelemetry { in_air: false, landed_state: LandedState::OnGround, ..t };
    let MavMessage::HEARTBEAT(hb) = heartbeat(&runway, &ctx) else { unreachable!() };
    assert!(runway.armed && hb.system_status == MavState::MAV_STATE_STANDBY, "{hb:?}");
    let rolling = VehicleTelemetry { landed_state: LandedState::Takeoff, ..runway };
    let MavMessage::HEARTBEAT(hb) = heartbeat(&rolling, &ctx) else { unreachable!() };
    assert_eq!(hb.system_status, MavState::MAV_STATE_ACTIVE);
    let generic = Context { identity: Identity::Generic, ..ctx };
    let MavMessage::HEARTBEAT(hb) = heartbeat(&runway, &generic) else { unreachable!() };
    assert_eq!(hb.system_status, MavState::MAV_STATE_ACTIVE);
    let critical = VehicleTelemetry { health: SystemHealth::Critical, ..t };
    let MavMessage::HEARTBEAT(hb) = heartbeat(&critical, &ctx) else { unreachable!() };
    assert_eq!(hb.system_status, MavState::MAV_STATE_CRITICAL);
}

#[test]
fn deadline_misses_and_load_are_reported() {
    let t = VehicleTelemetry {
        ctrl_deadline_misses: 7,
        ctrl_load: 1.25,
        ..VehicleTelemetry::level_at(5000.0, 40.0, Home::default())
    };
    let ctx = Context {
        identity: Identity::ArdupilotPlane,
        unix_epoch_us: 0,
        rx_errors: 0,
        rx_drop_rate_cpct: 0,
        signing_rejects: None,
        startup: StartupState::READY,
        battery_monitor: MonitorKind::VoltageAndCurrent,
        rc_pulses_us: [0; crate::rc::RC_CHANNELS],
    };
    let (mut misses, mut load) = (None, None);
    for id in [NAMED_VALUE_FLOAT_ID, SYS_STATUS_ID] {
        for_each(id, &t, &ctx, 1, |m| match m {
            MavMessage::NAMED_VALUE_FLOAT(v) if v.name.to_str().is_ok_and(|n| n == "DL_MISS") => misses = Some(v.value),
            MavMessage::SYS_STATUS(s) => load = Some(s.load),
            _ => {}
        });
    }
    assert_eq!((misses, load), (Some(7.0), Some(1250)));
}

/// RAW_IMU and SCALED_IMU carry the IMU as ArduPilot scales it (mG, mrad/s), and
/// ATTITUDE the body rates: in steady straight flight 1 g up the aircraft's vertical.
#[test]
fn the_imu_goes_out_in_milli_g_and_milliradians() {
    let mut t = VehicleTelemetry::level_at(5000.0, 40.0, Home::default());
    let ctx = Context {
        identity: Identity::ArdupilotPlane,
        unix_epoch_us: 0,
        rx_errors: 0,
        rx_drop_rate_cpct: 0,
        signing_rejects: None,
        startup: StartupState::READY,
        battery_monitor: MonitorKind::VoltageAndCurrent,
        rc_pulses_us: [0; crate::rc::RC_CHANNELS],
    };
    let mut raw = None;
    for_each(RAW_IMU_ID, &t, &ctx, 1, |m| raw = Some(m.clone()));
    let Some(MavMessage::RAW_IMU(r)) = raw else { panic!("no RAW_IMU: {raw:?}") };
    let theta = t.theta_rad;
    assert_eq!((r.xacc, r.yacc, r.zacc), ((1000.0 * theta.sin()).round() as i16, 0, (-1000.0 * theta.cos()).round() as i16));
    t.imu.gyro_radps = [0.1, -0.02, 0.3];
    t.imu.accel_mps2 = [0.0, 1e9, f64::NAN];
    let (mut scaled, mut attitude) = (None, None);
    for_each(SCALED_IMU_ID, &t, &ctx, 1, |m| scaled = Some(m.clone()));
    for_each(ATTITUDE_ID, &t, &ctx, 1, |m| attitude = Some(m.clone()));
    let Some(MavMessage::SCALED_IMU(s)) = scaled else { panic!("no SCALED_IMU") };
    assert_eq!((s.xgyro, s.ygyro, s.zgyro), (100, -20, 300));
    assert_eq!((s.yacc, s.zacc), (32767, 0), "saturated, and NaN sent as 0");
    let Some(MavMessage::ATTITUDE(a)) = attitude else { panic!("no ATTITUDE") };
    assert_eq!((a.rollspeed, a.pitchspeed, a.yawspeed), (0.1, -0.02, 0.3));
}
