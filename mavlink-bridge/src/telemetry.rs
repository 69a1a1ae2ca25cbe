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
    EkfStatusFlags, FenceBreach, FenceMitigate, GpsFixType, MavBatteryChargeState, MavBatteryFunction, MavBatteryType,
    MavDataStream, MavFrame, MavLandedState, MavMessage, MavProtocolCapability, MavState, MavSysStatusSensor, MavType,
    MavVtolState, MissionState, PositionTargetTypemask, ACTUATOR_OUTPUT_STATUS_DATA, ALTITUDE_DATA, ATTITUDE_DATA,
    AUTOPILOT_VERSION_DATA, BATTERY_STATUS_DATA, EKF_STATUS_REPORT_DATA, EXTENDED_SYS_STATE_DATA, FENCE_STATUS_DATA,
    GLOBAL_POSITION_INT_DATA, GPS_RAW_INT_DATA, HEARTBEAT_DATA, HOME_POSITION_DATA, LOCAL_POSITION_NED_DATA,
    MISSION_CURRENT_DATA, NAMED_VALUE_FLOAT_DATA, NAV_CONTROLLER_OUTPUT_DATA, POSITION_TARGET_GLOBAL_INT_DATA, RC_CHANNELS_DATA,
    SERVO_OUTPUT_RAW_DATA, SYSTEM_TIME_DATA, SYS_STATUS_DATA, VFR_HUD_DATA, WIND_DATA,
};
use mavlink::dialects::ardupilotmega::{MavModeFlag, PlaneMode};

use crate::identity::{base_mode, custom_mode, Identity};
use crate::startup::StartupState;
use interface::battery::MonitorKind;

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
/// NAMED_VALUE_FLOAT (XI, XI_CMD, CTRL_US, CTRL_FAIL, CTRL_FAST are sent together).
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
pub const STREAMS: [StreamSpec; 23] = [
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

fn finite(x: f64) -> f64 {
    if x.is_finite() {
        x
    } else {
        0.0
    }
}

fn f32_of(x: f64) -> f32 {
    finite(x) as f32
}

fn time_boot_ms(t: &VehicleTelemetry) -> u32 {
    (finite(t.time_s) * 1000.0) as u32
}

fn time_usec(t: &VehicleTelemetry) -> u64 {
    (finite(t.time_s) * 1e6) as u64
}

fn deg_e7(deg: f64) -> i32 {
    (finite(deg) * 1e7).round() as i32
}

fn mm(m: f64) -> i32 {
    (finite(m) * 1000.0).round() as i32
}

/// Heading in centidegrees [0, 36000).
fn heading_cdeg(t: &VehicleTelemetry) -> u16 {
    cdeg(t.heading_rad)
}

/// An angle in centidegrees [0, 36000).
fn cdeg(rad: f64) -> u16 {
    (finite(rad).to_degrees().rem_euclid(360.0) * 100.0) as u16 % 36000
}

/// A velocity in cm/s, saturated into i16.
fn cm_per_s(mps: f64) -> i16 {
    (finite(mps) * 100.0).clamp(-32767.0, 32767.0) as i16
}

/// PWM for a normalised value in [-1, 1] (1000..2000 µs).
fn pwm_signed(x: f64) -> u16 {
    (1500.0 + 500.0 * finite(x).clamp(-1.0, 1.0)).round() as u16
}

/// PWM for a value in [0, 1].
fn pwm_unit(x: f64) -> u16 {
    (1000.0 + 1000.0 * finite(x).clamp(0.0, 1.0)).round() as u16
}

/// Bank command that maps to full aileron PWM deflection, rad (the airframe's largest).
const BANK_FULL_RAD: f64 = 75.0 * std::f64::consts::PI / 180.0;

/// Elevator travel that maps to full PWM deflection, rad (the paper's +-40 deg box).
const ELEVATOR_FULL_RAD: f64 = 40.0 * std::f64::consts::PI / 180.0;

/// Sensors reported present, enabled and healthy: a simulated vehicle has them all, and
/// MAVSDK's health checks read exactly these bits (gyro, accel, mag, GPS, pre-arm).
/// SYS_STATUS's geofence bit when `on`.
fn geofence_bit(on: bool) -> MavSysStatusSensor {
    if on {
        MavSysStatusSensor::MAV_SYS_STATUS_GEOFENCE
    } else {
        MavSysStatusSensor::empty()
    }
}

/// FENCE_STATUS as ArduPilot fills it (`send_fence_status`): the boundary outranks
/// the altitudes; no mitigation is reported by planes.
fn fence_status(t: &VehicleTelemetry) -> MavMessage {
    use interface::fence::fence_type;
    let b = t.fence.breaches;
    let breach_type = if b & (fence_type::CIRCLE | fence_type::POLYGON) != 0 {
        FenceBreach::FENCE_BREACH_BOUNDARY
    } else if b & fence_type::ALT_MAX != 0 {
        FenceBreach::FENCE_BREACH_MAXALT
    } else if b & fence_type::ALT_MIN != 0 {
        FenceBreach::FENCE_BREACH_MINALT
    } else {
        FenceBreach::FENCE_BREACH_NONE
    };
    MavMessage::FENCE_STATUS(FENCE_STATUS_DATA {
        breach_time: (finite(t.fence.breach_time_s) * 1000.0).clamp(0.0, f64::from(u32::MAX)) as u32,
        breach_count: t.fence.breach_count,
        breach_status: u8::from(b != 0),
        breach_type,
        breach_mitigation: FenceMitigate::FENCE_MITIGATE_UNKNOWN,
    })
}

/// The PREARM_CHECK bit when `set`.
/// SYS_STATUS's battery bit when `set` (ArduPilot clears its health on a battery failsafe).
fn battery_bit(set: bool) -> MavSysStatusSensor {
    if set {
        MavSysStatusSensor::MAV_SYS_STATUS_SENSOR_BATTERY
    } else {
        MavSysStatusSensor::empty()
    }
}

fn prearm_bit(set: bool) -> MavSysStatusSensor {
    if set {
        MavSysStatusSensor::MAV_SYS_STATUS_PREARM_CHECK
    } else {
        MavSysStatusSensor::empty()
    }
}

fn sensors() -> MavSysStatusSensor {
    MavSysStatusSensor::MAV_SYS_STATUS_SENSOR_3D_GYRO
        | MavSysStatusSensor::MAV_SYS_STATUS_SENSOR_3D_ACCEL
        | MavSysStatusSensor::MAV_SYS_STATUS_SENSOR_3D_MAG
        | MavSysStatusSensor::MAV_SYS_STATUS_SENSOR_ABSOLUTE_PRESSURE
        | MavSysStatusSensor::MAV_SYS_STATUS_SENSOR_DIFFERENTIAL_PRESSURE
        | MavSysStatusSensor::MAV_SYS_STATUS_SENSOR_GPS
        | MavSysStatusSensor::MAV_SYS_STATUS_SENSOR_ANGULAR_RATE_CONTROL
        | MavSysStatusSensor::MAV_SYS_STATUS_SENSOR_ATTITUDE_STABILIZATION
        | MavSysStatusSensor::MAV_SYS_STATUS_SENSOR_Z_ALTITUDE_CONTROL
        | MavSysStatusSensor::MAV_SYS_STATUS_SENSOR_MOTOR_OUTPUTS
        | MavSysStatusSensor::MAV_SYS_STATUS_AHRS
        | MavSysStatusSensor::MAV_SYS_STATUS_PREARM_CHECK
        | MavSysStatusSensor::MAV_SYS_STATUS_SENSOR_BATTERY
}

/// The sensors present: as ArduPilot's, the GPS only once detected (in the start-up,
/// with its fix).
fn present_sensors(ctx: &Context) -> MavSysStatusSensor {
    if ctx.startup.gps_fix {
        sensors()
    } else {
        sensors() & !MavSysStatusSensor::MAV_SYS_STATUS_SENSOR_GPS
    }
}

/// SYS_STATUS's pack voltage in mV, clamped into the field as ArduPilot does: a pack
/// above 65.534 V reads UINT16_MAX, the field's "not sent" (BATTERY_STATUS carries it).
fn sys_status_voltage_mv(volts: f64) -> u16 {
    (finite(volts) * 1000.0).clamp(0.0, f64::from(u16::MAX)) as u16
}

/// A current in cA, saturated into i16.
fn current_ca(amps: f64) -> i16 {
    (finite(amps) * 100.0).clamp(-f64::from(i16::MAX), f64::from(i16::MAX)) as i16
}

/// Charge left in percent, 0..100.
fn remaining_pct(fraction: f64) -> i8 {
    (finite(fraction).clamp(0.0, 1.0) * 100.0).round() as i8
}

/// BATTERY_STATUS's cell voltages for a pack that reports no cells, as ArduPilot
/// sends them: the pack voltage in mV across the fields, at most 65534 in each, the
/// rest UINT16_MAX; a ground station sums the fields that are not UINT16_MAX.
fn pack_voltage_fields_mv(volts: f64) -> [u16; 10] {
    let mut left_mv = finite(volts).max(0.0) * 1000.0;
    let mut fields = [u16::MAX; 10];
    for f in &mut fields {
        if left_mv < 1.0 {
            break;
        }
        *f = left_mv.min(65534.0).round() as u16;
        left_mv -= 65534.0;
    }
    fields
}

/// WIND as ArduPilot sends it: the direction the wind comes from, deg in
/// -180..180 clockwise from north (atan2 of the negated air velocity), its speed,
/// and the vertical wind, m/s positive down (NED; a steady horizontal wind: 0).
pub fn wind(t: &VehicleTelemetry) -> MavMessage {
    let (north, east) = (finite(t.wind_ne_mps.0), finite(t.wind_ne_mps.1));
    MavMessage::WIND(WIND_DATA {
        direction: f32_of((-east).atan2(-north).to_degrees()),
        speed: f32_of(north.hypot(east)),
        speed_z: 0.0,
    })
}

/// BATTERY_STATUS of the propulsion pack, as ArduPilot's send_battery_status: a
/// voltage-only monitor sends -1 for what needs the current (charge and energy used,
/// current, charge left).
pub fn battery_status(t: &VehicleTelemetry, kind: MonitorKind) -> MavMessage {
    let b = &t.battery;
    let measured = |x: i32| if kind.measures_current() { x } else { -1 };
    // Time to empty at the present current (0: not available, as the field defines).
    let time_remaining = b.time_to_empty_s().map_or(0, |s| finite(s).clamp(0.0, f64::from(i32::MAX)).round() as i32);
    MavMessage::BATTERY_STATUS(BATTERY_STATUS_DATA {
        current_consumed: measured(finite(b.consumed_mah).clamp(0.0, f64::from(i32::MAX)).round() as i32),
        // hJ: 36 per Wh.
        energy_consumed: measured((finite(b.consumed_wh) * 36.0).clamp(0.0, f64::from(i32::MAX)).round() as i32),
        temperature: i16::MAX,
        voltages: pack_voltage_fields_mv(b.voltage_v),
        current_battery: if kind.measures_current() { current_ca(b.current_a) } else { -1 },
        id: 0,
        battery_function: MavBatteryFunction::MAV_BATTERY_FUNCTION_PROPULSION,
        mavtype: MavBatteryType::MAV_BATTERY_TYPE_LION,
        battery_remaining: if kind.measures_current() { remaining_pct(b.remaining) } else { -1 },
        time_remaining: if kind.measures_current() { time_remaining } else { 0 },
        // ArduPilot's: the failsafe reached; an empty pack (the motor stopped) is an emergency.
        charge_state: match (b.remaining > 0.0, t.battery_failsafe) {
            (false, _) => MavBatteryChargeState::MAV_BATTERY_CHARGE_STATE_EMERGENCY,
            (true, BatteryFailsafe::Critical) => MavBatteryChargeState::MAV_BATTERY_CHARGE_STATE_CRITICAL,
            (true, BatteryFailsafe::Low) => MavBatteryChargeState::MAV_BATTERY_CHARGE_STATE_LOW,
            (true, BatteryFailsafe::None) => MavBatteryChargeState::MAV_BATTERY_CHARGE_STATE_OK,
        },
        ..BATTERY_STATUS_DATA::DEFAULT
    })
}

/// HEARTBEAT's ACTIVE: flying (taking off, in the air, landing) under ArduPlane's
/// identity, armed under the generic one.
fn active(t: &VehicleTelemetry, identity: Identity) -> bool {
    match identity {
        Identity::ArdupilotPlane => t.landed_state != LandedState::OnGround,
        Identity::Generic => t.armed,
    }
}

/// HEARTBEAT for the snapshot.
pub fn heartbeat(t: &VehicleTelemetry, ctx: &Context) -> MavMessage {
    if ctx.startup.initialising {
        // ArduPlane's INITIALISING: custom_mode 16, base_mode 17, system_status 2.
        return MavMessage::HEARTBEAT(HEARTBEAT_DATA {
            custom_mode: PlaneMode::PLANE_MODE_INITIALIZING as u32,
            mavtype: MavType::MAV_TYPE_FIXED_WING,
            autopilot: ctx.identity.autopilot(),
            base_mode: MavModeFlag::MAV_MODE_FLAG_CUSTOM_MODE_ENABLED | MavModeFlag::MAV_MODE_FLAG_STABILIZE_ENABLED,
            system_status: MavState::MAV_STATE_CALIBRATING,
            mavlink_version: 3,
        });
    }
    MavMessage::HEARTBEAT(HEARTBEAT_DATA {
        custom_mode: custom_mode(t.mode),
        mavtype: MavType::MAV_TYPE_FIXED_WING,
        autopilot: ctx.identity.autopilot(),
        base_mode: base_mode(t.mode, t.armed),
        // ArduPlane (GCS_MAVLINK_Plane::vehicle_system_status) is ACTIVE while it
        // flies, armed on the runway STANDBY; PX4 is ACTIVE while armed.
        system_status: match (t.health, active(t, ctx.identity)) {
            (SystemHealth::Emergency, _) => MavState::MAV_STATE_EMERGENCY,
            (SystemHealth::Critical, _) => MavState::MAV_STATE_CRITICAL,
            (SystemHealth::Nominal, true) => MavState::MAV_STATE_ACTIVE,
            (SystemHealth::Nominal, false) => MavState::MAV_STATE_STANDBY,
        },
        mavlink_version: 3,
    })
}

/// MISSION_CURRENT: the current item in link numbering (home is item 0 under
/// ArduPilot), `total` without home (UINT16_MAX without a mission, as the message
/// defines), and the state as far as the vehicle tells it (active in AUTO; paused
/// when a started mission is left; not started otherwise).
pub fn mission_current(t: &VehicleTelemetry, identity: Identity) -> MavMessage {
    let first = crate::mission::first_seq(identity);
    let (seq, total, state) = if t.mission_count == 0 {
        (0, u16::MAX, MissionState::MISSION_STATE_NO_MISSION)
    } else {
        let state = if t.mission_complete {
            MissionState::MISSION_STATE_COMPLETE
        } else if t.mode == FlightMode::Auto {
            MissionState::MISSION_STATE_ACTIVE
        } else if t.mission_seq > 0 {
            MissionState::MISSION_STATE_PAUSED
        } else {
            MissionState::MISSION_STATE_NOT_STARTED
        };
        (t.mission_seq.saturating_add(first), t.mission_count, state)
    };
    MavMessage::MISSION_CURRENT(MISSION_CURRENT_DATA {
        seq,
        total,
        mission_state: state,
        // 1: in a mode that flies the mission, 2: suspended, 0 (unknown) after its end
        // outside AUTO, as ArduPlane reports it in the RTL that follows.
        mission_mode: match (t.mode == FlightMode::Auto, t.mission_complete) {
            (true, _) => 1,
            (false, true) => 0,
            (false, false) => 2,
        },
        ..MISSION_CURRENT_DATA::DEFAULT
    })
}

/// AUTOPILOT_VERSION with the capabilities the bridge implements: missions as
/// MISSION_ITEM and MISSION_ITEM_INT, and the fence and rally mission types (which
/// ground stations check before they offer fence and rally editing).
pub fn autopilot_version(system_id: u8) -> MavMessage {
    let capabilities = MavProtocolCapability::MAV_PROTOCOL_CAPABILITY_MISSION_INT
        | MavProtocolCapability::MAV_PROTOCOL_CAPABILITY_MISSION_FENCE
        | MavProtocolCapability::MAV_PROTOCOL_CAPABILITY_MISSION_RALLY
        | MavProtocolCapability::MAV_PROTOCOL_CAPABILITY_COMMAND_INT
        | MavProtocolCapability::MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_C_CAST
        | MavProtocolCapability::MAV_PROTOCOL_CAPABILITY_SET_POSITION_TARGET_GLOBAL_INT
        | MavProtocolCapability::MAV_PROTOCOL_CAPABILITY_MAVLINK2;
    // PARAM_FLOAT (bit 1) is PARAM_ENCODE_C_CAST's old name in older dialects; the
    // dialect marks the constant deprecated, so set the bit by value.
    let capabilities = capabilities | MavProtocolCapability::from_bits_retain(2);
    // MISSION_FLOAT (bit 0), MISSION_ITEM's, likewise deprecated in the dialect.
    let capabilities = capabilities | MavProtocolCapability::from_bits_retain(1);
    MavMessage::AUTOPILOT_VERSION(AUTOPILOT_VERSION_DATA {
        capabilities,
        // ArduPilot packs major.minor.patch.type; 4.5.0 official (type 255) tells
        // clients which ArduPilot behaviour to expect.
        flight_sw_version: (4 << 24) | (5 << 16) | 255,
        uid: 0x4D4F_5250_4853_0000 | u64::from(system_id),
        ..AUTOPILOT_VERSION_DATA::DEFAULT
    })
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
                & !prearm_bit(!ctx.startup.armable)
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
            rollspeed: 0.0,
            pitchspeed: f32_of(t.pitch_rate_radps),
            yawspeed: 0.0,
        })),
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
            // ArduPlane's default outputs: 2 elevator, 3 throttle; the morph actuator on
            // MORPH_SERVO_CH (9 by default).
            send(&MavMessage::SERVO_OUTPUT_RAW(SERVO_OUTPUT_RAW_DATA {
                time_usec: time_usec(t) as u32,
                // The aileron channel carries the bank command (the plant's roll loop).
                servo1_raw: pwm_signed(t.bank_command_rad / BANK_FULL_RAD),
                servo2_raw: pwm_signed(t.elevator_rad / ELEVATOR_FULL_RAD),
                servo3_raw: pwm_unit(t.throttle),
                servo4_raw: 1500,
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

#[cfg(test)]
mod tests {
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
}
