//! The status messages: HEARTBEAT, SYS_STATUS's sensor bits, the battery, the wind,
//! the fence, the mission's current item and AUTOPILOT_VERSION.

#![allow(deprecated)]

use mavlink::dialects::ardupilotmega::*;

use super::*;

/// SYS_STATUS's geofence bit when `on`.
pub(super) fn geofence_bit(on: bool) -> MavSysStatusSensor {
    if on {
        MavSysStatusSensor::MAV_SYS_STATUS_GEOFENCE
    } else {
        MavSysStatusSensor::empty()
    }
}

/// FENCE_STATUS as ArduPilot fills it (`send_fence_status`): the boundary outranks
/// the altitudes; no mitigation is reported by planes.
pub(super) fn fence_status(t: &VehicleTelemetry) -> MavMessage {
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
pub(super) fn battery_bit(set: bool) -> MavSysStatusSensor {
    if set {
        MavSysStatusSensor::MAV_SYS_STATUS_SENSOR_BATTERY
    } else {
        MavSysStatusSensor::empty()
    }
}

pub(super) fn prearm_bit(set: bool) -> MavSysStatusSensor {
    if set {
        MavSysStatusSensor::MAV_SYS_STATUS_PREARM_CHECK
    } else {
        MavSysStatusSensor::empty()
    }
}

/// Sensors reported present, enabled and healthy: a simulated vehicle has them all, and
/// MAVSDK's health checks read exactly these bits (gyro, accel, mag, GPS, pre-arm).
pub(super) fn sensors() -> MavSysStatusSensor {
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
pub(super) fn present_sensors(ctx: &Context) -> MavSysStatusSensor {
    if ctx.startup.gps_fix {
        sensors()
    } else {
        sensors() & !MavSysStatusSensor::MAV_SYS_STATUS_SENSOR_GPS
    }
}

/// SYS_STATUS's pack voltage in mV, clamped into the field as ArduPilot does: a pack
/// above 65.534 V reads UINT16_MAX, the field's "not sent" (BATTERY_STATUS carries it).
pub(super) fn sys_status_voltage_mv(volts: f64) -> u16 {
    (finite(volts) * 1000.0).clamp(0.0, f64::from(u16::MAX)) as u16
}

/// A current in cA, saturated into i16.
pub(super) fn current_ca(amps: f64) -> i16 {
    (finite(amps) * 100.0).clamp(-f64::from(i16::MAX), f64::from(i16::MAX)) as i16
}

/// Charge left in percent, 0..100.
pub(super) fn remaining_pct(fraction: f64) -> i8 {
    (finite(fraction).clamp(0.0, 1.0) * 100.0).round() as i8
}

/// BATTERY_STATUS's cell voltages for a pack that reports no cells, as ArduPilot
/// sends them: the pack voltage in mV across the fields, at most 65534 in each, the
/// rest UINT16_MAX; a ground station sums the fields that are not UINT16_MAX.
pub(super) fn pack_voltage_fields_mv(volts: f64) -> [u16; 10] {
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
pub(super) fn active(t: &VehicleTelemetry, identity: Identity) -> bool {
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
