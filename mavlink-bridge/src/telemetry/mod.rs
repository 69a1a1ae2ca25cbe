//! Telemetry messages built from a [`VehicleTelemetry`] snapshot, and the table of
//! streamed messages with their rates.
//!
//! Every value sent is finite-checked and clamped to its field (Rust's float-to-int
//! `as` saturates and maps NaN to 0, so no input can panic here). Times are simulation
//! time: `time_boot_ms` is milliseconds since the simulation started.

// Ground stations still use the legacy messages and commands the dialect marks
// deprecated (SET_MODE, REQUEST_DATA_STREAM, PING, GET_MESSAGE_INTERVAL): serve them.
#![allow(deprecated)]

use std::time::Duration;

use interface::{BatteryFailsafe, FlightMode, LandedState, SystemHealth, VehicleTelemetry};
use mavlink::dialects::ardupilotmega::{
    EkfStatusFlags, GpsFixType, MavDataStream, MavFrame, MavLandedState, MavMessage, MavVtolState, PositionTargetTypemask,
    ACTUATOR_OUTPUT_STATUS_DATA, ALTITUDE_DATA, ATTITUDE_DATA, EKF_STATUS_REPORT_DATA, EXTENDED_SYS_STATE_DATA,
    GLOBAL_POSITION_INT_DATA, GPS_RAW_INT_DATA, HOME_POSITION_DATA, LOCAL_POSITION_NED_DATA, NAMED_VALUE_FLOAT_DATA,
    NAV_CONTROLLER_OUTPUT_DATA, POSITION_TARGET_GLOBAL_INT_DATA, RAW_IMU_DATA, RC_CHANNELS_DATA, SCALED_IMU_DATA,
    SERVO_OUTPUT_RAW_DATA, SYSTEM_TIME_DATA, SYS_STATUS_DATA, VFR_HUD_DATA,
};

use crate::identity::{base_mode, custom_mode, Identity};
use crate::startup::StartupState;
use interface::battery::MonitorKind;

mod status;
#[cfg(test)]
mod tests;
mod units;

pub use status::*;
use units::*;

/// Message ids used by name elsewhere.
pub const HEARTBEAT_ID: u32 = 0;
/// SYS_STATUS.
pub const SYS_STATUS_ID: u32 = 1;
/// SYSTEM_TIME.
pub const SYSTEM_TIME_ID: u32 = 2;
/// GPS_RAW_INT.
pub const GPS_RAW_INT_ID: u32 = 24;
/// ATTITUDE.
pub const ATTITUDE_ID: u32 = 30;
/// GLOBAL_POSITION_INT.
pub const GLOBAL_POSITION_INT_ID: u32 = 33;
/// LOCAL_POSITION_NED.
pub const LOCAL_POSITION_NED_ID: u32 = 32;
/// Default rate of the position group (GLOBAL_POSITION_INT, LOCAL_POSITION_NED), Hz.
const POSITION_HZ: f64 = 5.0;
/// SERVO_OUTPUT_RAW.
pub const SERVO_OUTPUT_RAW_ID: u32 = 36;
/// RC_CHANNELS.
pub const RC_CHANNELS_ID: u32 = 65;
/// MISSION_CURRENT.
pub const MISSION_CURRENT_ID: u32 = 42;
/// NAV_CONTROLLER_OUTPUT (setpoint errors: how a GCS sees the tracked setpoints).
pub const NAV_CONTROLLER_OUTPUT_ID: u32 = 62;
/// VFR_HUD.
pub const VFR_HUD_ID: u32 = 74;
/// AUTOPILOT_VERSION.
pub const AUTOPILOT_VERSION_ID: u32 = 148;
/// ALTITUDE.
pub const ALTITUDE_ID: u32 = 141;
/// HOME_POSITION.
pub const HOME_POSITION_ID: u32 = 242;
/// EXTENDED_SYS_STATE.
pub const EXTENDED_SYS_STATE_ID: u32 = 245;
/// NAMED_VALUE_FLOAT (XI, XI_CMD, MORPH_TGT, CTRL_US, CTRL_FAIL, CTRL_FAST are sent together).
pub const NAMED_VALUE_FLOAT_ID: u32 = 251;
/// ACTUATOR_OUTPUT_STATUS.
pub const ACTUATOR_OUTPUT_STATUS_ID: u32 = 375;
/// POSITION_TARGET_GLOBAL_INT.
pub const POSITION_TARGET_GLOBAL_INT_ID: u32 = 87;
/// EKF_STATUS_REPORT (ArduPilot's; dronekit's `is_armable` waits for it).
pub const EKF_STATUS_REPORT_ID: u32 = 193;
/// BATTERY_STATUS.
pub const BATTERY_STATUS_ID: u32 = 147;
/// WIND (ArduPilot's).
pub const WIND_ID: u32 = 168;
/// FENCE_STATUS (sent while the fence is enabled, at once on a breach).
pub const FENCE_STATUS_ID: u32 = 162;
/// RAW_IMU (on ArduPilot the first IMU, scaled: mG and mrad/s).
pub const RAW_IMU_ID: u32 = 27;
/// SCALED_IMU (ArduPilot's are RAW_IMU's values; on request).
pub const SCALED_IMU_ID: u32 = 26;

/// A streamed message: id, default rate, and the legacy REQUEST_DATA_STREAM group it
/// belongs to (ArduPilot's grouping, so MAVProxy's "all streams at 4 Hz" covers it).
#[derive(Debug, Clone, Copy)]
pub struct StreamSpec {
    /// Message id.
    pub id: u32,
    /// Default rate, Hz.
    pub default_hz: f64,
    /// REQUEST_DATA_STREAM group.
    pub group: MavDataStream,
}

const fn spec(id: u32, default_hz: f64, group: MavDataStream) -> StreamSpec {
    StreamSpec { id, default_hz, group }
}

/// Every streamed message, in a fixed order (the index is the stream's slot).
pub const STREAMS: [StreamSpec; 25] = [
    spec(HEARTBEAT_ID, 1.0, MavDataStream::MAV_DATA_STREAM_ALL),
    spec(SYS_STATUS_ID, 1.0, MavDataStream::MAV_DATA_STREAM_EXTENDED_STATUS),
    spec(SYSTEM_TIME_ID, 1.0, MavDataStream::MAV_DATA_STREAM_EXTRA3),
    spec(GPS_RAW_INT_ID, 2.0, MavDataStream::MAV_DATA_STREAM_EXTENDED_STATUS),
    spec(ATTITUDE_ID, 10.0, MavDataStream::MAV_DATA_STREAM_EXTRA1),
    spec(GLOBAL_POSITION_INT_ID, POSITION_HZ, MavDataStream::MAV_DATA_STREAM_POSITION),
    // North, east, down of home (ArduPlane's EKF origin), in ArduPlane's group.
    spec(LOCAL_POSITION_NED_ID, POSITION_HZ, MavDataStream::MAV_DATA_STREAM_POSITION),
    spec(SERVO_OUTPUT_RAW_ID, 2.0, MavDataStream::MAV_DATA_STREAM_RC_CHANNELS),
    spec(RC_CHANNELS_ID, 2.0, MavDataStream::MAV_DATA_STREAM_RC_CHANNELS),
    spec(MISSION_CURRENT_ID, 1.0, MavDataStream::MAV_DATA_STREAM_EXTENDED_STATUS),
    spec(VFR_HUD_ID, 5.0, MavDataStream::MAV_DATA_STREAM_EXTRA2),
    spec(NAV_CONTROLLER_OUTPUT_ID, 2.0, MavDataStream::MAV_DATA_STREAM_EXTENDED_STATUS),
    spec(ALTITUDE_ID, 2.0, MavDataStream::MAV_DATA_STREAM_EXTRA3),
    spec(HOME_POSITION_ID, 0.5, MavDataStream::MAV_DATA_STREAM_EXTRA3),
    spec(EXTENDED_SYS_STATE_ID, 1.0, MavDataStream::MAV_DATA_STREAM_EXTENDED_STATUS),
    spec(NAMED_VALUE_FLOAT_ID, 2.0, MavDataStream::MAV_DATA_STREAM_EXTRA3),
    spec(ACTUATOR_OUTPUT_STATUS_ID, 2.0, MavDataStream::MAV_DATA_STREAM_RC_CHANNELS),
    // Sent in GUIDED only (the point flown to), in ArduPlane's group.
    spec(POSITION_TARGET_GLOBAL_INT_ID, 1.0, MavDataStream::MAV_DATA_STREAM_EXTENDED_STATUS),
    spec(EKF_STATUS_REPORT_ID, 1.0, MavDataStream::MAV_DATA_STREAM_EXTRA3),
    spec(BATTERY_STATUS_ID, 1.0, MavDataStream::MAV_DATA_STREAM_EXTRA3),
    spec(WIND_ID, 1.0, MavDataStream::MAV_DATA_STREAM_EXTRA3),
    // Sent while the fence is enabled, in ArduPlane's group.
    spec(FENCE_STATUS_ID, 1.0, MavDataStream::MAV_DATA_STREAM_EXTENDED_STATUS),
    // The inertial sensors, in ArduPlane's group; SCALED_IMU on request, as ArduPilot's.
    spec(RAW_IMU_ID, 2.0, MavDataStream::MAV_DATA_STREAM_RAW_SENSORS),
    spec(SCALED_IMU_ID, 0.0, MavDataStream::MAV_DATA_STREAM_RAW_SENSORS),
    // AUTOPILOT_VERSION is on request only: rate 0 means off by default.
    spec(AUTOPILOT_VERSION_ID, 0.0, MavDataStream::MAV_DATA_STREAM_ALL),
];

/// The heartbeat goes out at least this often whatever a client asks (ground stations
/// drop a link after a few seconds without one).
pub const HEARTBEAT_MAX_INTERVAL: Duration = Duration::from_secs(1);
/// Fastest accepted stream rate: bounds the traffic a client can ask for.
pub const MIN_INTERVAL: Duration = Duration::from_millis(10);
/// Slowest stream rate kept as asked; longer intervals are clamped to it, which also
/// keeps `Instant + interval` far from overflow.
pub const MAX_INTERVAL: Duration = Duration::from_secs(3600);

/// The stream interval for `seconds`, clamped to [`MIN_INTERVAL`, `MAX_INTERVAL`];
/// never panics (NaN and negative give the fastest rate, huge values the slowest).
pub fn interval_from_secs(seconds: f64) -> Duration {
    Duration::try_from_secs_f64(seconds)
        .unwrap_or(if seconds > 0.0 { MAX_INTERVAL } else { MIN_INTERVAL })
        .clamp(MIN_INTERVAL, MAX_INTERVAL)
}

/// The slot of message `id` in [`STREAMS`].
pub fn stream_slot(id: u32) -> Option<usize> {
    STREAMS.iter().position(|s| s.id == id)
}

/// Everything besides the snapshot that the messages need.
#[derive(Debug, Clone, Copy)]
pub struct Context {
    /// HEARTBEAT identity.
    pub identity: Identity,
    /// Unix time at which simulation time 0 happened, µs.
    pub unix_epoch_us: u64,
    /// Datagrams received that held no valid frame (SYS_STATUS errors_comm).
    pub rx_errors: u64,
    /// Percentage of received datagrams that were garbage, in c% (SYS_STATUS).
    pub rx_drop_rate_cpct: u16,
    /// With a signing key, frames ignored by the signing checks so far
    /// (NAMED_VALUE_FLOAT `SIG_REJ`); `None` without a key.
    pub signing_rejects: Option<u64>,
    /// Where ArduPlane's start-up is ([`crate::startup`]; READY without one).
    pub startup: StartupState,
    /// What the battery monitor measures (`BATT_MONITOR`).
    pub battery_monitor: MonitorKind,
    /// The RC overrides in force per channel 1..8, us (0: none).
    pub rc_pulses_us: [u16; crate::rc::RC_CHANNELS],
}

/// Calls `send` with each message of stream `id` (several for NAMED_VALUE_FLOAT, none
/// for ids that are not streamed).
pub fn for_each(id: u32, t: &VehicleTelemetry, ctx: &Context, system_id: u8, mut send: impl FnMut(&MavMessage)) {
    let (lat, lon) = (t.lat_deg, t.lon_deg);
    let heading = finite(t.heading_rad);
    let gs = finite(t.groundspeed_mps);
    match id {
        HEARTBEAT_ID => send(&heartbeat(t, ctx)),
        SYS_STATUS_ID => send(&MavMessage::SYS_STATUS(SYS_STATUS_DATA {
            onboard_control_sensors_present: present_sensors(ctx) | geofence_bit(t.fence.present),
            // As ArduPilot's: the battery present always, enabled with a monitor,
            // healthy with one and no failsafe.
            onboard_control_sensors_enabled: (present_sensors(ctx) | geofence_bit(t.fence.acting))
                & !battery_bit(ctx.battery_monitor == MonitorKind::Off),
            // As ArduPilot: healthy unless breached, present or not (MAVProxy reads a
            // missing health bit as a breach).
            onboard_control_sensors_health: (present_sensors(ctx) | geofence_bit(t.fence.breaches == 0))
                & !prearm_bit(!(ctx.startup.armable && (t.armed || t.arming_check.is_none())))
                & !battery_bit(t.battery_failsafe != BatteryFailsafe::None || ctx.battery_monitor == MonitorKind::Off),
            // Main-loop load in d% (per-mille): the longest control step of the last
            // second over its wall-time budget (1000: the whole sample time).
            load: (finite(t.ctrl_load) * 1000.0).clamp(0.0, f64::from(u16::MAX)) as u16,
            // Without a monitor 0 mV; what needs the current -1 without its sensor.
            voltage_battery: if ctx.battery_monitor == MonitorKind::Off { 0 } else { sys_status_voltage_mv(t.battery.voltage_v) },
            current_battery: if ctx.battery_monitor.measures_current() { current_ca(t.battery.current_a) } else { -1 },
            battery_remaining: if ctx.battery_monitor.measures_current() { remaining_pct(t.battery.remaining) } else { -1 },
            drop_rate_comm: ctx.rx_drop_rate_cpct,
            errors_comm: ctx.rx_errors.min(u64::from(u16::MAX)) as u16,
            ..SYS_STATUS_DATA::DEFAULT
        })),
        SYSTEM_TIME_ID => send(&MavMessage::SYSTEM_TIME(SYSTEM_TIME_DATA {
            time_unix_usec: ctx.unix_epoch_us.saturating_add(time_usec(t)),
            time_boot_ms: time_boot_ms(t),
        })),
        GPS_RAW_INT_ID => send(&MavMessage::GPS_RAW_INT(GPS_RAW_INT_DATA {
            time_usec: time_usec(t),
            lat: deg_e7(lat),
            lon: deg_e7(lon),
            alt: mm(t.altitude_amsl_m),
            eph: 80,
            epv: 120,
            vel: (gs * 100.0).clamp(0.0, 65534.0) as u16,
            cog: heading_cdeg(t),
            // Before the start-up's fix: no GPS detected yet, as ArduPlane reports it.
            fix_type: if ctx.startup.gps_fix { GpsFixType::GPS_FIX_TYPE_3D_FIX } else { GpsFixType::GPS_FIX_TYPE_NO_GPS },
            satellites_visible: if ctx.startup.gps_fix { 14 } else { 0 },
            ..GPS_RAW_INT_DATA::DEFAULT
        })),
        ATTITUDE_ID => send(&MavMessage::ATTITUDE(ATTITUDE_DATA {
            time_boot_ms: time_boot_ms(t),
            roll: f32_of(t.roll_rad),
            pitch: f32_of(t.theta_rad),
            yaw: f32_of(heading),
            // Body rates, as ArduPilot's (the gyros').
            rollspeed: f32_of(t.imu.gyro_radps[0]),
            pitchspeed: f32_of(t.imu.gyro_radps[1]),
            yawspeed: f32_of(t.imu.gyro_radps[2]),
        })),
        RAW_IMU_ID => {
            let (acc, gyro) = imu_fields(t);
            send(&MavMessage::RAW_IMU(RAW_IMU_DATA {
                time_usec: time_usec(t),
                xacc: acc[0],
                yacc: acc[1],
                zacc: acc[2],
                xgyro: gyro[0],
                ygyro: gyro[1],
                zgyro: gyro[2],
                // No magnetometer or IMU temperature is modelled: 0 is "not provided".
                ..RAW_IMU_DATA::DEFAULT
            }))
        }
        SCALED_IMU_ID => {
            let (acc, gyro) = imu_fields(t);
            send(&MavMessage::SCALED_IMU(SCALED_IMU_DATA {
                time_boot_ms: time_boot_ms(t),
                xacc: acc[0],
                yacc: acc[1],
                zacc: acc[2],
                xgyro: gyro[0],
                ygyro: gyro[1],
                zgyro: gyro[2],
                ..SCALED_IMU_DATA::DEFAULT
            }))
        }
        GLOBAL_POSITION_INT_ID => {
            send(&MavMessage::GLOBAL_POSITION_INT(GLOBAL_POSITION_INT_DATA {
                time_boot_ms: time_boot_ms(t),
                lat: deg_e7(lat),
                lon: deg_e7(lon),
                alt: mm(t.altitude_amsl_m),
                relative_alt: mm(t.relative_altitude_m()),
                vx: cm_per_s(t.velocity_north_mps),
                vy: cm_per_s(t.velocity_east_mps),
                // NED: down is positive.
                vz: (-finite(t.climb_rate_mps) * 100.0) as i16,
                hdg: heading_cdeg(t),
            }))
        }
        LOCAL_POSITION_NED_ID => {
            let (north, east) = t.home.tangent_plane().to_local(lat, lon);
            send(&MavMessage::LOCAL_POSITION_NED(LOCAL_POSITION_NED_DATA {
                time_boot_ms: time_boot_ms(t),
                x: f32_of(north),
                y: f32_of(east),
                z: f32_of(-t.relative_altitude_m()),
                vx: f32_of(t.velocity_north_mps),
                vy: f32_of(t.velocity_east_mps),
                vz: f32_of(-t.climb_rate_mps),
            }))
        }
        SERVO_OUTPUT_RAW_ID => {
            // ArduPlane's default outputs: 1 aileron, 2 elevator, 3 throttle, 4 rudder;
            // the morph actuator on MORPH_SERVO_CH (9 by default).
            send(&MavMessage::SERVO_OUTPUT_RAW(SERVO_OUTPUT_RAW_DATA {
                time_usec: time_usec(t) as u32,
                servo1_raw: pwm_signed(t.aileron),
                servo2_raw: pwm_signed(t.elevator_rad / ELEVATOR_FULL_RAD),
                servo3_raw: pwm_unit(t.throttle),
                servo4_raw: pwm_signed(t.rudder),
                servo9_raw: pwm_unit(t.xi),
                ..SERVO_OUTPUT_RAW_DATA::DEFAULT
            }))
        }
        RC_CHANNELS_ID => {
            // The overrides in force (0: none), as ArduPilot reports its RC input.
            let c = ctx.rc_pulses_us;
            send(&MavMessage::RC_CHANNELS(RC_CHANNELS_DATA {
                time_boot_ms: time_boot_ms(t),
                chan1_raw: c[0],
                chan2_raw: c[1],
                chan3_raw: c[2],
                chan4_raw: c[3],
                chan5_raw: c[4],
                chan6_raw: c[5],
                chan7_raw: c[6],
                chan8_raw: c[7],
                chancount: if c.iter().any(|&v| v != 0) { c.len() as u8 } else { 0 },
                // MAVLink: 255 invalid or unknown.
                rssi: u8::MAX,
                ..RC_CHANNELS_DATA::DEFAULT
            }))
        }
        MISSION_CURRENT_ID => send(&mission_current(t, ctx.identity)),
        NAV_CONTROLLER_OUTPUT_ID => send(&MavMessage::NAV_CONTROLLER_OUTPUT(NAV_CONTROLLER_OUTPUT_DATA {
            nav_roll: f32_of(t.nav_roll_rad.to_degrees()),
            nav_pitch: f32_of(t.theta_rad.to_degrees()),
            // ArduPilot's sign: positive when the target is above / faster.
            alt_error: f32_of(t.setpoints.altitude_amsl_m - t.altitude_amsl_m),
            aspd_error: f32_of(t.setpoints.airspeed_mps - t.airspeed_mps),
            xtrack_error: f32_of(t.xtrack_error_m),
            nav_bearing: (heading_cdeg(t) / 100) as i16,
            target_bearing: (cdeg(t.target_bearing_rad) / 100) as i16,
            wp_dist: finite(t.wp_distance_m).clamp(0.0, 65535.0) as u16,
        })),
        VFR_HUD_ID => send(&MavMessage::VFR_HUD(VFR_HUD_DATA {
            airspeed: f32_of(t.airspeed_mps),
            groundspeed: f32_of(gs),
            alt: f32_of(t.altitude_amsl_m),
            climb: f32_of(t.climb_rate_mps),
            heading: (heading_cdeg(t) / 100) as i16,
            throttle: (finite(t.throttle).clamp(0.0, 1.0) * 100.0).round() as u16,
        })),
        ALTITUDE_ID => send(&MavMessage::ALTITUDE(ALTITUDE_DATA {
            time_usec: time_usec(t),
            altitude_monotonic: f32_of(t.altitude_amsl_m),
            altitude_amsl: f32_of(t.altitude_amsl_m),
            altitude_local: f32_of(t.relative_altitude_m()),
            altitude_relative: f32_of(t.relative_altitude_m()),
            // No terrain model: "unknown" per the message definition.
            altitude_terrain: f32::NAN,
            bottom_clearance: f32::NAN,
        })),
        // As ArduPilot's send_home_position: nothing while home is not set.
        HOME_POSITION_ID if ctx.startup.home_set => send(&MavMessage::HOME_POSITION(HOME_POSITION_DATA {
            latitude: deg_e7(t.home.lat_deg),
            longitude: deg_e7(t.home.lon_deg),
            altitude: mm(t.home.altitude_amsl_m),
            q: [1.0, 0.0, 0.0, 0.0],
            time_usec: time_usec(t),
            ..HOME_POSITION_DATA::DEFAULT
        })),
        EXTENDED_SYS_STATE_ID => send(&MavMessage::EXTENDED_SYS_STATE(EXTENDED_SYS_STATE_DATA {
            vtol_state: MavVtolState::MAV_VTOL_STATE_UNDEFINED,
            landed_state: match t.landed_state {
                LandedState::OnGround => MavLandedState::MAV_LANDED_STATE_ON_GROUND,
                LandedState::Takeoff => MavLandedState::MAV_LANDED_STATE_TAKEOFF,
                LandedState::InAir => MavLandedState::MAV_LANDED_STATE_IN_AIR,
                LandedState::Landing => MavLandedState::MAV_LANDED_STATE_LANDING,
            },
        })),
        NAMED_VALUE_FLOAT_ID => {
            let values = [
                ("XI", t.xi),
                ("XI_CMD", t.xi_cmd),
                // The automatic schedule's target (the command in MORPH_MODE 0).
                ("MORPH_TGT", t.morph.target_xi),
                ("CTRL_US", t.ctrl_solve_time_s * 1e6),
                ("CTRL_FAIL", t.ctrl_fail_count as f64),
                ("CTRL_FAST", t.ctrl_fast_path_share),
                // Control steps over their wall-time budget (a count; exact in f32 up to 2^24).
                ("DL_MISS", t.ctrl_deadline_misses as f64),
            ];
            let signing = ctx.signing_rejects.map(|n| ("SIG_REJ", n as f64));
            for (name, value) in values.into_iter().chain(signing) {
                send(&MavMessage::NAMED_VALUE_FLOAT(NAMED_VALUE_FLOAT_DATA {
                    time_boot_ms: time_boot_ms(t),
                    value: f32_of(value),
                    name: name.into(),
                }));
            }
        }
        EKF_STATUS_REPORT_ID => {
            // No estimator: navigation uses the truth, so every solution is good and
            // its variances are zero (ArduPilot's healthy report, no constant-position mode).
            use EkfStatusFlags as E;
            let flags = E::EKF_ATTITUDE
                | E::EKF_VELOCITY_HORIZ
                | E::EKF_VELOCITY_VERT
                | E::EKF_POS_HORIZ_REL
                | E::EKF_POS_HORIZ_ABS
                | E::EKF_POS_VERT_ABS
                | E::EKF_PRED_POS_HORIZ_REL
                | E::EKF_PRED_POS_HORIZ_ABS;
            // During ArduPlane's start-up: its EKF's flags as it converges.
            let flags = ctx.startup.ekf_flags.unwrap_or(flags);
            send(&MavMessage::EKF_STATUS_REPORT(EKF_STATUS_REPORT_DATA { flags, ..Default::default() }))
        }
        FENCE_STATUS_ID if t.fence.enabled => send(&fence_status(t)),
        POSITION_TARGET_GLOBAL_INT_ID => {
            if let Some(g) = t.guided_target {
                // A position target: velocities, accelerations and yaw are not set.
                use PositionTargetTypemask as M;
                let position_only = M::POSITION_TARGET_TYPEMASK_VX_IGNORE
                    | M::POSITION_TARGET_TYPEMASK_VY_IGNORE
                    | M::POSITION_TARGET_TYPEMASK_VZ_IGNORE
                    | M::POSITION_TARGET_TYPEMASK_AX_IGNORE
                    | M::POSITION_TARGET_TYPEMASK_AY_IGNORE
                    | M::POSITION_TARGET_TYPEMASK_AZ_IGNORE
                    | M::POSITION_TARGET_TYPEMASK_YAW_IGNORE
                    | M::POSITION_TARGET_TYPEMASK_YAW_RATE_IGNORE;
                send(&MavMessage::POSITION_TARGET_GLOBAL_INT(POSITION_TARGET_GLOBAL_INT_DATA {
                    time_boot_ms: time_boot_ms(t),
                    lat_int: deg_e7(g.lat_deg),
                    lon_int: deg_e7(g.lon_deg),
                    alt: f32_of(g.altitude_amsl_m),
                    coordinate_frame: MavFrame::MAV_FRAME_GLOBAL_INT,
                    type_mask: position_only,
                    ..Default::default()
                }))
            }
        }
        ACTUATOR_OUTPUT_STATUS_ID => {
            // Normalised outputs: [0] elevator in [-1, 1], [1] throttle in [0, 1],
            // [2] morph actuator in [-1, 1] (the DO_SET_ACTUATOR scale).
            let mut actuator = [0f32; 32];
            actuator[0] = f32_of((t.elevator_rad / ELEVATOR_FULL_RAD).clamp(-1.0, 1.0));
            actuator[1] = f32_of(t.throttle.clamp(0.0, 1.0));
            actuator[2] = f32_of(2.0 * t.xi.clamp(0.0, 1.0) - 1.0);
            send(&MavMessage::ACTUATOR_OUTPUT_STATUS(ACTUATOR_OUTPUT_STATUS_DATA {
                time_usec: time_usec(t),
                active: 0b111,
                actuator,
            }))
        }
        AUTOPILOT_VERSION_ID => send(&autopilot_version(system_id)),
        // ArduPilot sends BATTERY_STATUS for the monitors it has, none with BATT_MONITOR 0.
        BATTERY_STATUS_ID if ctx.battery_monitor != MonitorKind::Off => send(&battery_status(t, ctx.battery_monitor)),
        WIND_ID => send(&wind(t)),
        _ => {}
    }
}
