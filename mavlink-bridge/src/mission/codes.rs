//! MISSION_ACK codes, MAV_CMD and frame numbers, and the field conversions of the wire.

use super::*;

pub(super) fn mission_type_of(n: u8) -> MavMissionType {
    match n {
        1 => MavMissionType::MAV_MISSION_TYPE_FENCE,
        2 => MavMissionType::MAV_MISSION_TYPE_RALLY,
        255 => MavMissionType::MAV_MISSION_TYPE_ALL,
        _ => MavMissionType::MAV_MISSION_TYPE_MISSION,
    }
}

pub(super) fn invalid_param(param: u8) -> MavMissionResult {
    use MavMissionResult as R;
    match param {
        1 => R::MAV_MISSION_INVALID_PARAM1,
        2 => R::MAV_MISSION_INVALID_PARAM2,
        3 => R::MAV_MISSION_INVALID_PARAM3,
        4 => R::MAV_MISSION_INVALID_PARAM4,
        5 => R::MAV_MISSION_INVALID_PARAM5_X,
        6 => R::MAV_MISSION_INVALID_PARAM6_Y,
        7 => R::MAV_MISSION_INVALID_PARAM7,
        _ => R::MAV_MISSION_INVALID,
    }
}

/// The MISSION_ACK code of an item that could not be translated.
pub(super) fn item_error_code(e: &ItemError) -> MavMissionResult {
    match e {
        ItemError::UnsupportedCommand(_) => MavMissionResult::MAV_MISSION_UNSUPPORTED,
        ItemError::UnsupportedFrame { .. } => MavMissionResult::MAV_MISSION_UNSUPPORTED_FRAME,
        ItemError::InvalidParam { param, .. } => invalid_param(*param),
    }
}

/// The MISSION_ACK code of a mission that failed validation; `sources` are the
/// items' MAV_CMD numbers.
pub(super) fn mission_error_code(e: &MissionError, sources: &[u16]) -> MavMissionResult {
    match e {
        MissionError::TooLong(_) => MavMissionResult::MAV_MISSION_NO_SPACE,
        MissionError::BadJump { .. } => MavMissionResult::MAV_MISSION_INVALID_PARAM1,
        MissionError::NotFinite { item, field } | MissionError::OutOfRange { item, field, .. } => {
            match sources.get(*item).and_then(|&c| item::param_of(c, field)) {
                Some(p) => invalid_param(p),
                None => MavMissionResult::MAV_MISSION_INVALID,
            }
        }
    }
}

/// The item as numbers: degE7 positions of MISSION_ITEM_INT unscaled to degrees.
pub fn raw_item(it: &RawMissionItem) -> RawItem {
    let scale = if it.int && item::carries_location(it.command) { 1e-7 } else { 1.0 };
    let p = it.params.map(f64::from);
    RawItem {
        command: it.command,
        frame: it.frame,
        params: [p[0], p[1], p[2], p[3], it.x * scale, it.y * scale, f64::from(it.z)],
    }
}

/// The dialect's enum for a stored command. Every command an upload accepts, and every
/// one [`item::to_raw`] produces, is in the dialect (the round-trip test checks them all).
pub(super) fn mav_cmd(command: u16) -> MavCmd {
    MavCmd::from_u16(command).unwrap_or(MavCmd::MAV_CMD_NAV_WAYPOINT)
}

/// The frame a download names for an uploaded one: GLOBAL_INT as GLOBAL and
/// GLOBAL_RELATIVE_ALT_INT as GLOBAL_RELATIVE_ALT, as ArduPlane returns them (the
/// `_INT` only said how x and y were sent).
pub(super) fn non_int_twin(f: u8) -> u8 {
    match f {
        frame::GLOBAL_INT => frame::GLOBAL,
        frame::GLOBAL_RELATIVE_ALT_INT => frame::GLOBAL_RELATIVE_ALT,
        frame::GLOBAL_TERRAIN_ALT_INT => frame::GLOBAL_TERRAIN_ALT,
        other => other,
    }
}

/// An f64 as f32, finite or NaN (never infinite on the wire).
pub(super) fn f32_of(x: f64) -> f32 {
    let y = x as f32;
    if y.is_infinite() {
        f32::NAN
    } else {
        y
    }
}

/// A parameter in an integer field: degE7 for positions, else the rounded value (NaN
/// and out-of-range values as 0, the integer fields have no NaN).
pub(super) fn int_field(v: f64, positional: bool) -> i32 {
    let v = if positional { v * 1e7 } else { v };
    if v.is_finite() && v.abs() <= f64::from(i32::MAX) {
        v.round() as i32
    } else {
        0
    }
}
