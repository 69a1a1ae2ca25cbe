//! MAVLink commands to domain requests. Pure functions of the command and the current
//! telemetry and parameters; the server carries the result out and sends the one ACK.
//!
//! Units are converted here (relative altitude to AMSL, actuator [-1, 1] and PWM to
//! xi); domain ranges (altitude and airspeed limits, xi in [0, 1]) are checked by the
//! vehicle with [`interface::VehicleCommand::validate`]. NaN in a parameter a
//! command does not use is ignored; NaN where a value is needed is a denial.
//!
//! MAV_CMD_INJECT_FAILURE (when `SIM_FAIL_EN` is 1, as PX4 gates it with
//! SYS_FAILURE_EN; otherwise DENIED) becomes the write of the fault parameter it
//! stands for, so a parameter and the command are one way in:
//!
//! | unit (instance) | OK | other types |
//! | --- | --- | --- |
//! | SYSTEM_MOTOR | `SIM_FLT_THR_MAX` 1 | OFF: `SIM_FLT_THR_MAX` 0 (thrust lost) |
//! | SYSTEM_SERVO 2 (elevator, ArduPlane's output) | `SIM_FLT_ELEV` 0 | STUCK: `SIM_FLT_ELEV` 1 |
//! | SYSTEM_SERVO `MORPH_SERVO_CH` | `SIM_FLT_MORPH` 0 | STUCK: `SIM_FLT_MORPH` 1 |
//! | SENSOR_AIRSPEED | `SIM_ARSPD_RND` 0 | GARBAGE: `SIM_ARSPD_RND` 2 m/s |
//! | SENSOR_BARO | `SIM_BARO_RND` 0 | GARBAGE: `SIM_BARO_RND` 10 m |
//! | SENSOR_GYRO | `SIM_GYR_RND_DPS` 0 | GARBAGE: `SIM_GYR_RND_DPS` 5 deg/s |
//!
//! Anything else (other units, types, servo instances, instance 0 "all" of the
//! servos) is UNSUPPORTED with a STATUSTEXT naming it. Elevator travel limits and
//! the solver fault have no MAVLink unit: their parameters set them.

// Ground stations still use the legacy messages and commands the dialect marks
// deprecated (SET_MODE, REQUEST_DATA_STREAM, PING, GET_MESSAGE_INTERVAL): serve them.
#![allow(deprecated)]

use interface::{names, FenceEnable, FlightMode, GuidedTarget, ParamTable, VehicleCommand, VehicleTelemetry};
use mavlink::dialects::ardupilotmega::{
    MavCmd, MavFrame, MavModeFlag, MavResult, PositionTargetTypemask, SET_POSITION_TARGET_GLOBAL_INT_DATA,
};

use crate::identity::{mode_from_custom, Identity, ModeRequest};
use crate::wire::RawCommand;

/// What to do with a command.
#[derive(Debug, Clone, PartialEq)]
pub enum Action {
    /// Hand to the vehicle; its outcome becomes the ACK.
    Vehicle(VehicleCommand),
    /// Answer at once, with a reason for the operator when there is one.
    Reply(MavResult, Option<String>),
    /// MAV_CMD_SET_MESSAGE_INTERVAL: message id, interval in µs (-1 off, 0 default).
    SetMessageInterval { message_id: u32, interval_us: f32 },
    /// MAV_CMD_GET_MESSAGE_INTERVAL.
    GetMessageInterval { message_id: u32 },
    /// MAV_CMD_REQUEST_MESSAGE (and the older REQUEST_AUTOPILOT_CAPABILITIES and
    /// GET_HOME_POSITION): send that message once to the requester.
    RequestMessage { message_id: u32 },
    /// MAV_CMD_DO_SET_MISSION_CURRENT: continue at this item, link numbering (the
    /// server knows whether item 0 is home).
    SetMissionCurrent { seq: u16 },
}

fn deny(reason: impl Into<String>) -> Action {
    Action::Reply(MavResult::MAV_RESULT_DENIED, Some(reason.into()))
}

// Command numbers, spelled once (the dialect's enum as the source of truth).
const DO_SET_MODE: u16 = MavCmd::MAV_CMD_DO_SET_MODE as u16;
const COMPONENT_ARM_DISARM: u16 = MavCmd::MAV_CMD_COMPONENT_ARM_DISARM as u16;
const NAV_TAKEOFF: u16 = MavCmd::MAV_CMD_NAV_TAKEOFF as u16;
const NAV_LAND: u16 = MavCmd::MAV_CMD_NAV_LAND as u16;
const DO_LAND_START: u16 = MavCmd::MAV_CMD_DO_LAND_START as u16;
const NAV_RTL: u16 = MavCmd::MAV_CMD_NAV_RETURN_TO_LAUNCH as u16;
const NAV_LOITER_UNLIM: u16 = MavCmd::MAV_CMD_NAV_LOITER_UNLIM as u16;
const MISSION_START: u16 = MavCmd::MAV_CMD_MISSION_START as u16;
const DO_CHANGE_ALTITUDE: u16 = MavCmd::MAV_CMD_DO_CHANGE_ALTITUDE as u16;
const GUIDED_CHANGE_ALTITUDE: u16 = MavCmd::MAV_CMD_GUIDED_CHANGE_ALTITUDE as u16;
const DO_REPOSITION: u16 = MavCmd::MAV_CMD_DO_REPOSITION as u16;
const DO_CHANGE_SPEED: u16 = MavCmd::MAV_CMD_DO_CHANGE_SPEED as u16;
const GUIDED_CHANGE_SPEED: u16 = MavCmd::MAV_CMD_GUIDED_CHANGE_SPEED as u16;
const DO_SET_ACTUATOR: u16 = MavCmd::MAV_CMD_DO_SET_ACTUATOR as u16;
const DO_SET_SERVO: u16 = MavCmd::MAV_CMD_DO_SET_SERVO as u16;
const SET_MESSAGE_INTERVAL: u16 = MavCmd::MAV_CMD_SET_MESSAGE_INTERVAL as u16;
const GET_MESSAGE_INTERVAL: u16 = MavCmd::MAV_CMD_GET_MESSAGE_INTERVAL as u16;
const REQUEST_MESSAGE: u16 = MavCmd::MAV_CMD_REQUEST_MESSAGE as u16;
const REQUEST_AUTOPILOT_CAPABILITIES: u16 = MavCmd::MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES as u16;
const GET_HOME_POSITION: u16 = MavCmd::MAV_CMD_GET_HOME_POSITION as u16;
const DO_SET_HOME: u16 = MavCmd::MAV_CMD_DO_SET_HOME as u16;
const DO_SET_MISSION_CURRENT: u16 = MavCmd::MAV_CMD_DO_SET_MISSION_CURRENT as u16;
const INJECT_FAILURE: u16 = MavCmd::MAV_CMD_INJECT_FAILURE as u16;
const DO_FENCE_ENABLE: u16 = MavCmd::MAV_CMD_DO_FENCE_ENABLE as u16;

// FAILURE_UNIT and FAILURE_TYPE (common.xml; work in progress there, so spelled here).
const FAILURE_UNIT_SENSOR_GYRO: f32 = 0.0;
const FAILURE_UNIT_SENSOR_BARO: f32 = 3.0;
const FAILURE_UNIT_SENSOR_AIRSPEED: f32 = 8.0;
const FAILURE_UNIT_SYSTEM_MOTOR: f32 = 101.0;
const FAILURE_UNIT_SYSTEM_SERVO: f32 = 102.0;
const FAILURE_TYPE_OK: f32 = 0.0;
const FAILURE_TYPE_OFF: f32 = 1.0;
const FAILURE_TYPE_STUCK: f32 = 2.0;
const FAILURE_TYPE_GARBAGE: f32 = 3.0;
/// The elevator's output under ArduPlane's default servo functions.
const ELEVATOR_SERVO: f32 = 2.0;
/// Noise of a GARBAGE sensor: airspeed m/s, altitude m, pitch rate deg/s (1 sigma).
const GARBAGE_AIRSPEED_MPS: f64 = 2.0;
const GARBAGE_BARO_M: f64 = 10.0;
const GARBAGE_GYRO_DPS: f64 = 5.0;

/// MAVLink's magic number for "force" in COMPONENT_ARM_DISARM.
const FORCE_MAGIC: f32 = 21196.0;

/// Translates one command, answering as the `identity` does where they differ.
pub fn translate(cmd: &RawCommand, telemetry: &VehicleTelemetry, params: &ParamTable, identity: Identity) -> Action {
    let p = cmd.params;
    match cmd.command {
        DO_SET_MODE => set_mode(p[0], p[1]),
        COMPONENT_ARM_DISARM => {
            if p[0] == 1.0 || p[0] == 0.0 {
                Action::Vehicle(VehicleCommand::Arm { arm: p[0] == 1.0, force: p[1] == FORCE_MAGIC })
            } else {
                deny("arm: param1 must be 0 or 1")
            }
        }
        NAV_TAKEOFF => takeoff(cmd, telemetry, identity),
        // ArduPlane answers UNSUPPORTED (it lands from a mission's NAV_LAND).
        NAV_LAND if identity == Identity::ArdupilotPlane => Action::Reply(MavResult::MAV_RESULT_UNSUPPORTED, None),
        NAV_LAND => Action::Vehicle(VehicleCommand::Land),
        DO_LAND_START => Action::Vehicle(VehicleCommand::LandStart),
        NAV_RTL => Action::Vehicle(VehicleCommand::SetMode(FlightMode::Rtl)),
        NAV_LOITER_UNLIM => Action::Vehicle(VehicleCommand::SetMode(FlightMode::Loiter)),
        MISSION_START => Action::Vehicle(VehicleCommand::SetMode(FlightMode::Auto)),
        DO_CHANGE_ALTITUDE => {
            // param2 is the frame; NaN/0 is the default (AMSL, MAV_FRAME_GLOBAL).
            let frame = if p[1].is_nan() { 0.0 } else { p[1] };
            if frame.fract() != 0.0 || !(0.0..=255.0).contains(&frame) {
                return deny("altitude frame invalid");
            }
            altitude(p[0], frame as u8, telemetry)
        }
        GUIDED_CHANGE_ALTITUDE => {
            // COMMAND_INT carries the frame; COMMAND_LONG has none: take AMSL.
            altitude(p[6], cmd.frame.unwrap_or(0), telemetry)
        }
        DO_REPOSITION => match cmd.frame {
            Some(frame) => reposition(cmd, frame, telemetry),
            // As ArduPlane: the position needs COMMAND_INT's integer latitude and longitude.
            None => Action::Reply(MavResult::MAV_RESULT_UNSUPPORTED, Some("DO_REPOSITION: send it as COMMAND_INT".into())),
        },
        DO_CHANGE_SPEED | GUIDED_CHANGE_SPEED => speed(p[0], p[1], params),
        DO_SET_ACTUATOR => {
            // Actuator 1 of set 0 is the morph actuator; NaN means "no change" for
            // every slot, so only p1 matters. p7 is the actuator-set index (NaN: set
            // 0, as in a mission item).
            if !p[6].is_nan() && p[6] != 0.0 {
                return deny("DO_SET_ACTUATOR: only actuator set 0 exists");
            }
            let value = p[0];
            if value.is_nan() {
                return Action::Reply(MavResult::MAV_RESULT_ACCEPTED, None);
            }
            if !(-1.0..=1.0).contains(&value) {
                return deny(format!("actuator {value} outside [-1, 1]"));
            }
            Action::Vehicle(VehicleCommand::SetXi { xi: (f64::from(value) + 1.0) / 2.0 })
        }
        DO_SET_SERVO => {
            let channel = params.read(names::MORPH_SERVO_CH);
            if f64::from(p[0]) != channel {
                return deny(format!("servo {} is not the morph servo {channel}", p[0]));
            }
            let pwm = p[1];
            if !(1000.0..=2000.0).contains(&pwm) {
                return deny(format!("PWM {pwm} outside [1000, 2000] us"));
            }
            Action::Vehicle(VehicleCommand::SetXi { xi: (f64::from(pwm) - 1000.0) / 1000.0 })
        }
        SET_MESSAGE_INTERVAL => match message_id(p[0]) {
            Some(message_id) if p[1].is_finite() => Action::SetMessageInterval { message_id, interval_us: p[1] },
            _ => deny("SET_MESSAGE_INTERVAL: bad message id or interval"),
        },
        GET_MESSAGE_INTERVAL => match message_id(p[0]) {
            Some(message_id) => Action::GetMessageInterval { message_id },
            None => deny("GET_MESSAGE_INTERVAL: bad message id"),
        },
        REQUEST_MESSAGE => match message_id(p[0]) {
            Some(message_id) => Action::RequestMessage { message_id },
            None => deny("REQUEST_MESSAGE: bad message id"),
        },
        REQUEST_AUTOPILOT_CAPABILITIES => Action::RequestMessage { message_id: crate::telemetry::AUTOPILOT_VERSION_ID },
        GET_HOME_POSITION => Action::RequestMessage { message_id: crate::telemetry::HOME_POSITION_ID },
        DO_SET_HOME => {
            // param1 1: at the current position; else the point (COMMAND_INT: x, y degE7).
            let point = match cmd.frame {
                Some(_) => (f64::from(cmd.x) * 1e-7, f64::from(cmd.y) * 1e-7),
                None => (f64::from(p[4]), f64::from(p[5])),
            };
            set_home("DO_SET_HOME", (p[0] != 1.0).then_some(point))
        }
        DO_SET_MISSION_CURRENT => {
            // p1 -1 keeps the current item (only p2's reset would apply: jump counters,
            // which restart with the item anyway).
            if p[0] == -1.0 {
                Action::Reply(MavResult::MAV_RESULT_ACCEPTED, None)
            } else if p[0].is_finite() && p[0].fract() == 0.0 && (0.0..=f32::from(u16::MAX)).contains(&p[0]) {
                Action::SetMissionCurrent { seq: p[0] as u16 }
            } else {
                deny(format!("mission item {} is not an item number", p[0]))
            }
        }
        INJECT_FAILURE => inject_failure(p[0], p[1], p[2], p[3], params),
        // As ArduPilot: 0 off, 1 on, 2 the floor off; anything else FAILED.
        DO_FENCE_ENABLE => match p[0] {
            0.0 => Action::Vehicle(VehicleCommand::FenceEnable(FenceEnable::Disable)),
            1.0 => Action::Vehicle(VehicleCommand::FenceEnable(FenceEnable::Enable)),
            2.0 => Action::Vehicle(VehicleCommand::FenceEnable(FenceEnable::DisableFloor)),
            other => {
                Action::Reply(MavResult::MAV_RESULT_FAILED, Some(format!("DO_FENCE_ENABLE {other}: 0 off, 1 on, 2 floor off")))
            }
        },
        _ => Action::Reply(MavResult::MAV_RESULT_UNSUPPORTED, None),
    }
}

/// Home is where the flight's plane is anchored, fixed at the start (`--home`, the
/// scenario's `home`): a new one is UNSUPPORTED, after a point off the globe is
/// DENIED with its reason (`what` names the request).
pub fn set_home(what: &str, point: Option<(f64, f64)>) -> Action {
    if let Some((lat, lon)) = point {
        if !(lat.is_finite() && (-90.0..=90.0).contains(&lat)) {
            return deny(format!("{what}: latitude {lat} outside -90..90"));
        }
        if !(lon.is_finite() && (-180.0..=180.0).contains(&lon)) {
            return deny(format!("{what}: longitude {lon} outside -180..180"));
        }
    }
    Action::Reply(MavResult::MAV_RESULT_UNSUPPORTED, Some(format!("{what}: home is fixed at the start (--home or the scenario)")))
}

/// MAV_CMD_INJECT_FAILURE: unit, type, instance (NaN: the single bit of the bitmask).
fn inject_failure(unit: f32, kind: f32, instance: f32, bitmask: f32, params: &ParamTable) -> Action {
    if params.read(names::SIM_FAIL_EN) < 1.0 {
        return deny("Failure injection disabled (SIM_FAIL_EN 0)");
    }
    let instance = if instance.is_nan() && bitmask.is_finite() && bitmask >= 1.0 && bitmask < 2f32.powi(24) {
        let bits = bitmask as u32;
        if bits.count_ones() == 1 {
            (bits.trailing_zeros() + 1) as f32
        } else {
            -1.0
        }
    } else {
        instance
    };
    let unsupported = || {
        Action::Reply(
            MavResult::MAV_RESULT_UNSUPPORTED,
            Some(format!("Failure unit {unit} type {kind} instance {instance} unsupported")),
        )
    };
    let morph_servo = params.read(names::MORPH_SERVO_CH) as f32;
    let write = |name: &str, value: f64| match params.index_of(name) {
        Some(index) => Action::Vehicle(VehicleCommand::SetParam { index, value }),
        None => Action::Reply(MavResult::MAV_RESULT_UNSUPPORTED, Some(format!("no parameter {name}"))),
    };
    match (unit, kind) {
        (FAILURE_UNIT_SYSTEM_MOTOR, FAILURE_TYPE_OK) => write(names::SIM_FLT_THR_MAX, 1.0),
        (FAILURE_UNIT_SYSTEM_MOTOR, FAILURE_TYPE_OFF) => write(names::SIM_FLT_THR_MAX, 0.0),
        (FAILURE_UNIT_SYSTEM_SERVO, FAILURE_TYPE_OK | FAILURE_TYPE_STUCK) => {
            let stuck = if kind == FAILURE_TYPE_STUCK { 1.0 } else { 0.0 };
            if instance == ELEVATOR_SERVO {
                write(names::SIM_FLT_ELEV, stuck)
            } else if instance == morph_servo {
                write(names::SIM_FLT_MORPH, stuck)
            } else {
                unsupported()
            }
        }
        (
            FAILURE_UNIT_SENSOR_AIRSPEED | FAILURE_UNIT_SENSOR_BARO | FAILURE_UNIT_SENSOR_GYRO,
            FAILURE_TYPE_OK | FAILURE_TYPE_GARBAGE,
        ) => {
            let (name, garbage) = match unit {
                FAILURE_UNIT_SENSOR_AIRSPEED => (names::SIM_ARSPD_RND, GARBAGE_AIRSPEED_MPS),
                FAILURE_UNIT_SENSOR_BARO => (names::SIM_BARO_RND, GARBAGE_BARO_M),
                _ => (names::SIM_GYR_RND_DPS, GARBAGE_GYRO_DPS),
            };
            write(name, if kind == FAILURE_TYPE_GARBAGE { garbage } else { 0.0 })
        }
        _ => unsupported(),
    }
}

fn message_id(p: f32) -> Option<u32> {
    (p.is_finite() && p.fract() == 0.0 && (0.0..16_777_216.0).contains(&p)).then_some(p as u32)
}

/// DO_SET_MODE / SET_MODE: base mode with CUSTOM_MODE_ENABLED and an ArduPlane number.
/// MAV_CMD_NAV_TAKEOFF: a command on PX4-like autopilots (param7 the altitude,
/// AMSL, or above home in a relative COMMAND_INT frame; NaN: `TKOFF_ALT`).
/// ArduPlane takes off by mode only: FAILED as COMMAND_LONG, DENIED as
/// COMMAND_INT, as it answers; the text says how instead.
fn takeoff(cmd: &RawCommand, telemetry: &VehicleTelemetry, identity: Identity) -> Action {
    if identity == Identity::ArdupilotPlane {
        let result = if cmd.frame.is_some() { MavResult::MAV_RESULT_DENIED } else { MavResult::MAV_RESULT_FAILED };
        return Action::Reply(result, Some("Takeoff: use TAKEOFF mode (13) or a mission".into()));
    }
    let z = f64::from(cmd.params[6]);
    if z.is_nan() {
        return Action::Vehicle(VehicleCommand::Takeoff { altitude_amsl_m: None });
    }
    // COMMAND_LONG has no frame: its altitude is above home, as ArduPilot reads it
    // and as MAVSDK's takeoff() sends it (its takeoff altitude); COMMAND_INT per frame.
    let relative = matches!(cmd.frame, None | Some(3 | 6));
    let altitude_amsl_m = if relative { telemetry.home.altitude_amsl_m + z } else { z };
    if !altitude_amsl_m.is_finite() {
        return deny("takeoff: altitude not finite");
    }
    Action::Vehicle(VehicleCommand::Takeoff { altitude_amsl_m: Some(altitude_amsl_m) })
}

pub fn set_mode(base_mode: f32, custom: f32) -> Action {
    let custom_flag = f32::from(MavModeFlag::MAV_MODE_FLAG_CUSTOM_MODE_ENABLED.bits());
    let base = if base_mode.is_finite() && (0.0..256.0).contains(&base_mode) {
        base_mode as u8
    } else {
        return deny("set mode: bad base mode");
    };
    if base & custom_flag as u8 == 0 {
        return deny("set mode: only custom modes are supported");
    }
    if !custom.is_finite() || custom.fract() != 0.0 || custom < 0.0 {
        return deny("set mode: bad custom mode");
    }
    mode_action(custom as u32)
}

/// The action for a custom mode number (also used by the SET_MODE message).
pub fn mode_action(custom: u32) -> Action {
    match mode_from_custom(custom) {
        ModeRequest::Known(mode) => Action::Vehicle(VehicleCommand::SetMode(mode)),
        ModeRequest::NotAvailable(name) => {
            deny(format!("Mode {name} not available: morphsim flies {}", FlightMode::ALL.map(FlightMode::name).join(", ")))
        }
        ModeRequest::Invalid => deny(format!("no mode {custom}")),
    }
}

/// MAV_DO_REPOSITION_FLAGS_CHANGE_MODE: switch to GUIDED first.
const REPOSITION_CHANGE_MODE: u32 = 1;

/// DO_REPOSITION as COMMAND_INT: p2 flags, p3 loiter radius (0 or NaN: `WP_LOITER_RAD`;
/// negative counter-clockwise), p4 1 counter-clockwise (MAVLink's plane meaning), x/y
/// the point (both 0: altitude only, as before a position is known), z the altitude
/// in `frame` (NaN: keep).
fn reposition(cmd: &RawCommand, frame: u8, telemetry: &VehicleTelemetry) -> Action {
    let p = cmd.params;
    let flags = if p[1].is_finite() && p[1] >= 0.0 { p[1] as u32 } else { 0 };
    if cmd.x == 0 && cmd.y == 0 {
        return if p[6].is_nan() {
            Action::Reply(MavResult::MAV_RESULT_ACCEPTED, None)
        } else {
            altitude(p[6], frame, telemetry)
        };
    }
    let loiter_radius_m = (p[2].is_finite() && p[2] != 0.0).then(|| {
        let r = f64::from(p[2]);
        if p[3] == 1.0 {
            -r.abs()
        } else {
            r
        }
    });
    fly_to(cmd.x, cmd.y, p[6], frame, loiter_radius_m, flags & REPOSITION_CHANGE_MODE != 0, telemetry)
}

/// A GUIDED fly-to: latitude and longitude in degE7, altitude in `frame` (NaN: keep).
pub fn fly_to(
    lat_e7: i32,
    lon_e7: i32,
    alt: f32,
    frame: u8,
    loiter_radius_m: Option<f64>,
    enter_guided: bool,
    telemetry: &VehicleTelemetry,
) -> Action {
    let altitude_amsl_m = if alt.is_nan() {
        None
    } else {
        match altitude_amsl(alt, frame, telemetry) {
            Ok(a) => Some(a),
            Err(reason) => return deny(reason),
        }
    };
    Action::Vehicle(VehicleCommand::FlyTo(GuidedTarget {
        lat_deg: f64::from(lat_e7) * 1e-7,
        lon_deg: f64::from(lon_e7) * 1e-7,
        altitude_amsl_m,
        loiter_radius_m,
        enter_guided,
    }))
}

/// SET_POSITION_TARGET_GLOBAL_INT: the position and altitude its type mask does not
/// ignore (velocities, accelerations and yaw are not flown; a target of those alone
/// changes nothing). Only in GUIDED, as ArduPlane.
pub fn position_target(m: &SET_POSITION_TARGET_GLOBAL_INT_DATA, telemetry: &VehicleTelemetry) -> Action {
    let mask = m.type_mask;
    let frame = m.coordinate_frame as u8;
    let use_position = !mask.intersects(PositionTargetTypemask::POSITION_TARGET_TYPEMASK_X_IGNORE)
        && !mask.intersects(PositionTargetTypemask::POSITION_TARGET_TYPEMASK_Y_IGNORE);
    let use_altitude = !mask.contains(PositionTargetTypemask::POSITION_TARGET_TYPEMASK_Z_IGNORE);
    match (use_position, use_altitude) {
        (true, _) => fly_to(m.lat_int, m.lon_int, if use_altitude { m.alt } else { f32::NAN }, frame, None, false, telemetry),
        (false, true) => altitude(m.alt, frame, telemetry),
        (false, false) => Action::Reply(MavResult::MAV_RESULT_ACCEPTED, None),
    }
}

/// Altitude in MAVLink `frame`, m AMSL; non-finite values pass through (the vehicle's
/// validation names them).
pub fn altitude_amsl(value: f32, frame: u8, telemetry: &VehicleTelemetry) -> Result<f64, String> {
    const GLOBAL: u8 = MavFrame::MAV_FRAME_GLOBAL as u8;
    const GLOBAL_INT: u8 = MavFrame::MAV_FRAME_GLOBAL_INT as u8;
    const RELATIVE: u8 = MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT as u8;
    const RELATIVE_INT: u8 = MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT_INT as u8;
    let value = f64::from(value);
    match frame {
        GLOBAL | GLOBAL_INT => Ok(value),
        RELATIVE | RELATIVE_INT => Ok(value + telemetry.home.altitude_amsl_m),
        other => Err(format!("altitude frame {other} unsupported")),
    }
}

/// Altitude in MAVLink `frame` to an AMSL setpoint.
pub fn altitude(value: f32, frame: u8, telemetry: &VehicleTelemetry) -> Action {
    match altitude_amsl(value, frame, telemetry) {
        Ok(altitude_m) => Action::Vehicle(VehicleCommand::SetAltitudeAmsl { altitude_m }),
        Err(reason) => deny(reason),
    }
}

/// DO_CHANGE_SPEED / GUIDED_CHANGE_SPEED: type 0 (airspeed) or 1 (ground speed, what
/// MAVSDK's set_current_speed sends; flown as airspeed, the model has no wind by
/// default). Speed -1 is "no change", -2 "back to cruise speed".
fn speed(speed_type: f32, value: f32, params: &ParamTable) -> Action {
    if speed_type != 0.0 && speed_type != 1.0 {
        return deny(format!("speed type {speed_type} unsupported"));
    }
    if value == -1.0 {
        return Action::Reply(MavResult::MAV_RESULT_ACCEPTED, None);
    }
    let airspeed_mps = if value == -2.0 { params.read(names::AIRSPEED_CRUISE) } else { f64::from(value) };
    Action::Vehicle(VehicleCommand::SetAirspeed { airspeed_mps })
}

#[cfg(test)]
mod tests {
    use super::*;
    use interface::Home;

    fn cmd(command: MavCmd, params: [f32; 7]) -> RawCommand {
        RawCommand::long(command as u16, params)
    }

    fn run(c: RawCommand) -> Action {
        let t = VehicleTelemetry::level_at(5000.0, 40.0, Home::default());
        translate(&c, &t, &ParamTable::with_defaults(), Identity::ArdupilotPlane)
    }

    const NAN: f32 = f32::NAN;

    /// NAV_TAKEOFF and NAV_LAND as ArduPlane answers them, and as commands under the
    /// generic identity (COMMAND_LONG and relative COMMAND_INT frames count from home).
    #[test]
    fn takeoff_and_land_by_identity() {
        let t = VehicleTelemetry::level_at(5000.0, 40.0, Home::default());
        let params = ParamTable::with_defaults();
        let takeoff = cmd(MavCmd::MAV_CMD_NAV_TAKEOFF, [0.0, 0.0, 0.0, NAN, NAN, NAN, 50.0]);
        let as_int = RawCommand { frame: Some(6), ..takeoff };
        let plane = |c: &RawCommand| translate(c, &t, &params, Identity::ArdupilotPlane);
        let generic = |c: &RawCommand| translate(c, &t, &params, Identity::Generic);
        assert!(matches!(plane(&takeoff), Action::Reply(MavResult::MAV_RESULT_FAILED, Some(r)) if r.contains("TAKEOFF mode")));
        assert!(matches!(plane(&as_int), Action::Reply(MavResult::MAV_RESULT_DENIED, Some(_))));
        let above_home = Home::default().altitude_amsl_m + 50.0;
        assert_eq!(generic(&takeoff), Action::Vehicle(VehicleCommand::Takeoff { altitude_amsl_m: Some(above_home) }));
        let amsl = RawCommand { frame: Some(5), ..takeoff };
        assert_eq!(generic(&amsl), Action::Vehicle(VehicleCommand::Takeoff { altitude_amsl_m: Some(50.0) }));
        assert_eq!(generic(&as_int), Action::Vehicle(VehicleCommand::Takeoff { altitude_amsl_m: Some(above_home) }));
        let default_alt = cmd(MavCmd::MAV_CMD_NAV_TAKEOFF, [NAN; 7]);
        assert_eq!(generic(&default_alt), Action::Vehicle(VehicleCommand::Takeoff { altitude_amsl_m: None }));
        let land = cmd(MavCmd::MAV_CMD_NAV_LAND, [NAN; 7]);
        assert_eq!(plane(&land), Action::Reply(MavResult::MAV_RESULT_UNSUPPORTED, None));
        assert_eq!(generic(&land), Action::Vehicle(VehicleCommand::Land));
    }

    #[test]
    fn a_mode_not_flown_names_itself_and_the_modes_there_are() {
        let Action::Reply(MavResult::MAV_RESULT_DENIED, Some(why)) = mode_action(19) else { panic!() };
        assert_eq!(
            why,
            "Mode QLOITER not available: morphsim flies FBWB, CRUISE, GUIDED, LOITER, RTL, AUTO, MANUAL, STABILIZE, FBWA, TAKEOFF, AUTOLAND"
        );
    }

    #[test]
    fn altitude_frames() {
        let home = Home::default().altitude_amsl_m;
        let a = run(cmd(MavCmd::MAV_CMD_DO_CHANGE_ALTITUDE, [5050.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]));
        assert_eq!(a, Action::Vehicle(VehicleCommand::SetAltitudeAmsl { altitude_m: 5050.0 }));
        let r = run(cmd(MavCmd::MAV_CMD_DO_CHANGE_ALTITUDE, [100.0, 3.0, NAN, NAN, NAN, NAN, NAN]));
        assert_eq!(r, Action::Vehicle(VehicleCommand::SetAltitudeAmsl { altitude_m: 100.0 + home }));
        let bad = run(cmd(MavCmd::MAV_CMD_DO_CHANGE_ALTITUDE, [100.0, 10.0, 0.0, 0.0, 0.0, 0.0, 0.0]));
        assert!(matches!(bad, Action::Reply(MavResult::MAV_RESULT_DENIED, Some(_))));
        let mut g = cmd(MavCmd::MAV_CMD_GUIDED_CHANGE_ALTITUDE, [0.0, 0.0, 2.0, 0.0, 0.0, 0.0, 4900.0]);
        g.frame = Some(MavFrame::MAV_FRAME_GLOBAL as u8);
        assert_eq!(run(g), Action::Vehicle(VehicleCommand::SetAltitudeAmsl { altitude_m: 4900.0 }));
    }

    #[test]
    fn speed_types_and_no_change() {
        for t in [0.0, 1.0] {
            let a = run(cmd(MavCmd::MAV_CMD_DO_CHANGE_SPEED, [t, 45.0, -1.0, NAN, NAN, NAN, NAN]));
            assert_eq!(a, Action::Vehicle(VehicleCommand::SetAirspeed { airspeed_mps: 45.0 }));
        }
        let keep = run(cmd(MavCmd::MAV_CMD_DO_CHANGE_SPEED, [0.0, -1.0, -1.0, 0.0, 0.0, 0.0, 0.0]));
        assert_eq!(keep, Action::Reply(MavResult::MAV_RESULT_ACCEPTED, None));
        let climb = run(cmd(MavCmd::MAV_CMD_DO_CHANGE_SPEED, [2.0, 3.0, -1.0, 0.0, 0.0, 0.0, 0.0]));
        assert!(matches!(climb, Action::Reply(MavResult::MAV_RESULT_DENIED, _)));
    }

    #[test]
    fn morph_commands() {
        let a = run(cmd(MavCmd::MAV_CMD_DO_SET_ACTUATOR, [1.0, NAN, NAN, NAN, NAN, NAN, 0.0]));
        assert_eq!(a, Action::Vehicle(VehicleCommand::SetXi { xi: 1.0 }));
        let a = run(cmd(MavCmd::MAV_CMD_DO_SET_ACTUATOR, [-1.0, NAN, NAN, NAN, NAN, NAN, NAN]));
        assert_eq!(a, Action::Vehicle(VehicleCommand::SetXi { xi: 0.0 }));
        let out = run(cmd(MavCmd::MAV_CMD_DO_SET_ACTUATOR, [1.5, NAN, NAN, NAN, NAN, NAN, 0.0]));
        assert!(matches!(out, Action::Reply(MavResult::MAV_RESULT_DENIED, Some(r)) if r.contains("[-1, 1]")));
        let servo = run(cmd(MavCmd::MAV_CMD_DO_SET_SERVO, [9.0, 1500.0, 0.0, 0.0, 0.0, 0.0, 0.0]));
        assert_eq!(servo, Action::Vehicle(VehicleCommand::SetXi { xi: 0.5 }));
        let other = run(cmd(MavCmd::MAV_CMD_DO_SET_SERVO, [3.0, 1500.0, 0.0, 0.0, 0.0, 0.0, 0.0]));
        assert!(matches!(other, Action::Reply(MavResult::MAV_RESULT_DENIED, _)));
    }

    #[test]
    fn inject_failure_is_gated_and_maps_onto_fault_parameters() {
        let t = VehicleTelemetry::level_at(5000.0, 40.0, Home::default());
        // The vehicle appends its SIM_ parameters to the autopilot's; the bridge
        // needs only their names.
        let mut descriptors = interface::default_params();
        for (name, max) in [
            (names::SIM_FAIL_EN, 1.0),
            (names::SIM_FLT_THR_MAX, 1.0),
            (names::SIM_FLT_ELEV, 2.0),
            (names::SIM_FLT_MORPH, 1.0),
            (names::SIM_ARSPD_RND, 20.0),
            (names::SIM_BARO_RND, 100.0),
        ] {
            descriptors.push(interface::ParamDescriptor {
                name,
                kind: interface::ParamKind::Float,
                default: 0.0,
                min: 0.0,
                max,
                unit: "",
                description: "",
                counterpart: interface::Counterpart::MorphsimOnly,
            });
        }
        let mut params = ParamTable::new(descriptors).unwrap();
        let inject = |params: &ParamTable, p: [f32; 7]| {
            translate(&cmd(MavCmd::MAV_CMD_INJECT_FAILURE, p), &t, params, Identity::ArdupilotPlane)
        };
        let motor_off = [101.0, 1.0, 0.0, NAN, NAN, NAN, NAN];
        assert!(
            matches!(inject(&params, motor_off), Action::Reply(MavResult::MAV_RESULT_DENIED, Some(r)) if r.contains("SIM_FAIL_EN"))
        );
        params.set_by_name(names::SIM_FAIL_EN, 1.0).unwrap();
        let set =
            |name: &str, value: f64| Action::Vehicle(VehicleCommand::SetParam { index: params.index_of(name).unwrap(), value });
        assert_eq!(inject(&params, motor_off), set(names::SIM_FLT_THR_MAX, 0.0));
        assert_eq!(inject(&params, [101.0, 0.0, 0.0, NAN, NAN, NAN, NAN]), set(names::SIM_FLT_THR_MAX, 1.0));
        assert_eq!(inject(&params, [102.0, 2.0, 2.0, NAN, NAN, NAN, NAN]), set(names::SIM_FLT_ELEV, 1.0));
        assert_eq!(inject(&params, [102.0, 2.0, 9.0, NAN, NAN, NAN, NAN]), set(names::SIM_FLT_MORPH, 1.0));
        // Instance NaN: the bitmask's single bit (bit 8 = instance 9).
        assert_eq!(inject(&params, [102.0, 0.0, NAN, 256.0, NAN, NAN, NAN]), set(names::SIM_FLT_MORPH, 0.0));
        assert_eq!(inject(&params, [8.0, 3.0, 0.0, NAN, NAN, NAN, NAN]), set(names::SIM_ARSPD_RND, 2.0));
        assert_eq!(inject(&params, [3.0, 0.0, 0.0, NAN, NAN, NAN, NAN]), set(names::SIM_BARO_RND, 0.0));
        for p in [
            [105.0, 1.0, 0.0, NAN, NAN, NAN, NAN], // MAVLink signal: no mapping
            [102.0, 2.0, 0.0, NAN, NAN, NAN, NAN], // all servos at once
            [102.0, 2.0, 5.0, NAN, NAN, NAN, NAN], // no such servo
            [101.0, 5.0, 0.0, NAN, NAN, NAN, NAN], // motor SLOW
            [NAN, NAN, NAN, NAN, NAN, NAN, NAN],
            [4.0, 1.0, 0.0, NAN, NAN, NAN, NAN], // GPS
        ] {
            assert!(matches!(inject(&params, p), Action::Reply(MavResult::MAV_RESULT_UNSUPPORTED, Some(_))), "{p:?}");
        }
    }

    #[test]
    fn modes_and_unknown() {
        let guided = run(cmd(MavCmd::MAV_CMD_DO_SET_MODE, [1.0, 15.0, 0.0, 0.0, 0.0, 0.0, 0.0]));
        assert_eq!(guided, Action::Vehicle(VehicleCommand::SetMode(FlightMode::Guided)));
        // The manual modes are the vehicle's to refuse in flight (without RC input);
        // ACRO is not flown at all.
        let manual = run(cmd(MavCmd::MAV_CMD_DO_SET_MODE, [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]));
        assert_eq!(manual, Action::Vehicle(VehicleCommand::SetMode(FlightMode::Manual)));
        let fbwa = run(cmd(MavCmd::MAV_CMD_DO_SET_MODE, [1.0, 5.0, 0.0, 0.0, 0.0, 0.0, 0.0]));
        assert_eq!(fbwa, Action::Vehicle(VehicleCommand::SetMode(FlightMode::Fbwa)));
        let acro = run(cmd(MavCmd::MAV_CMD_DO_SET_MODE, [1.0, 4.0, 0.0, 0.0, 0.0, 0.0, 0.0]));
        assert!(matches!(acro, Action::Reply(MavResult::MAV_RESULT_DENIED, _)));
        let mut unknown = cmd(MavCmd::MAV_CMD_DO_SET_MODE, [0.0; 7]);
        unknown.command = 65000;
        assert_eq!(run(unknown), Action::Reply(MavResult::MAV_RESULT_UNSUPPORTED, None));
        let nan = run(cmd(MavCmd::MAV_CMD_DO_SET_MODE, [NAN, NAN, 0.0, 0.0, 0.0, 0.0, 0.0]));
        assert!(matches!(nan, Action::Reply(MavResult::MAV_RESULT_DENIED, _)));
    }
}
