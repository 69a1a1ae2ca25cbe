//! MAVLink mission items by number, as they appear on the wire (MISSION_ITEM,
//! MISSION_ITEM_INT), in QGroundControl `.plan` files and in `QGC WPL 110`
//! files: a command number, a frame number and seven parameters. This is the
//! one translation between those items and [`MissionCommand`], so that a
//! mission means the same whichever way it arrives; it knows MAV_CMD and
//! MAV_FRAME numbers but not the MAVLink wire format (the bridge decodes the
//! messages, scales degE7 to degrees and maps [`ItemError`] to MISSION_ACK codes).
//!
//! Parameter meanings follow the MAVLink common dialect (mavlink.io, "MAV_CMD"):
//!
//! | command | p1 | p2 | p3 | p4 | p5, p6 | p7 |
//! | --- | --- | --- | --- | --- | --- | --- |
//! | NAV_WAYPOINT 16 | hold (ignored) | acceptance radius m | pass radius (ignored) | yaw (ignored; NaN allowed) | lat, lon | alt |
//! | NAV_LOITER_UNLIM 17 | - | - | radius m (sign = direction) | yaw (ignored) | lat, lon | alt |
//! | NAV_LOITER_TURNS 18 | turns | heading required (ignored) | radius m | xtrack (ignored) | lat, lon | alt |
//! | NAV_LOITER_TIME 19 | time s | heading required (ignored) | radius m | xtrack (ignored) | lat, lon | alt |
//! | NAV_RETURN_TO_LAUNCH 20 | - | - | - | - | - | - |
//! | NAV_LAND 21 | abort altitude (ignored) | precision land (ignored) | - | yaw (ignored) | lat, lon | touchdown elevation |
//! | NAV_TAKEOFF 22 | climb-out pitch deg (0: `TKOFF_LVL_PITCH`) | - | - | yaw (ignored) | lat, lon (ignored) | alt (in the item's frame) |
//! | CONDITION_DELAY 112 | delay s | - | - | - | - | - |
//! | DO_JUMP 177 | target seq | repeat (-1 = for ever, kept as 65535) | - | - | - | - |
//! | DO_CHANGE_SPEED 178 | speed type 0 air / 1 ground (flown as air) | speed m/s (-2 = cruise) | - | - | - | - |
//! | DO_SET_SERVO 183 | channel (must be `MORPH_SERVO_CH`) | PWM 1000-2000 us -> xi 0-1 | - | - | - | - |
//! | DO_CHANGE_ALTITUDE 186 | altitude m | frame (used when the item's frame is MISSION) | - | - | - | - |
//! | DO_LAND_START 189 | - | - | - | - | lat, lon (ignored) | - |
//! | DO_SET_ACTUATOR 187 | actuator 1 in [-1, 1] -> xi in [0, 1] | actuators 2-6 (ignored; NaN = no change; sent as NaN, NaN, NaN, 0, 0) | | | | set (0 or NaN) |
//!
//! Positional items (NAV_WAYPOINT, NAV_LOITER_*, NAV_LAND) need a global frame: GLOBAL or
//! GLOBAL_INT (altitude AMSL), GLOBAL_RELATIVE_ALT or GLOBAL_RELATIVE_ALT_INT
//! (altitude above home). Other items ignore the frame, as ArduPilot does.
//! A zero acceptance or loiter radius means "the vehicle's default", as in
//! ArduPilot. Ranges and finiteness are checked by [`crate::Mission::validate`],
//! and [`param_of`] says which parameter a validation error came from.

use thiserror::Error;

use crate::mission::MissionCommand;

/// Camera, gimbal and region-of-interest commands ArduPlane accepts in a mission:
/// stored and returned as sent, skipped when reached (the vehicle carries no payload).
/// MAV_CMD number and name.
pub const PAYLOAD_COMMANDS: [(u16, &str); 17] = [
    (cmd::DO_SET_ROI_LOCATION, "DO_SET_ROI_LOCATION"),
    (196, "DO_SET_ROI_WPNEXT_OFFSET"),
    (197, "DO_SET_ROI_NONE"),
    (cmd::DO_SET_ROI, "DO_SET_ROI"),
    (202, "DO_DIGICAM_CONFIGURE"),
    (203, "DO_DIGICAM_CONTROL"),
    (204, "DO_MOUNT_CONFIGURE"),
    (205, "DO_MOUNT_CONTROL"),
    (206, "DO_SET_CAM_TRIGG_DIST"),
    (214, "DO_SET_CAM_TRIGG_INTERVAL"),
    (530, "SET_CAMERA_MODE"),
    (531, "SET_CAMERA_ZOOM"),
    (1000, "DO_GIMBAL_MANAGER_PITCHYAW"),
    (2000, "IMAGE_START_CAPTURE"),
    (2001, "IMAGE_STOP_CAPTURE"),
    (2500, "VIDEO_START_CAPTURE"),
    (2501, "VIDEO_STOP_CAPTURE"),
];

/// The name of a payload command ([`PAYLOAD_COMMANDS`]).
pub fn payload_name(command: u16) -> Option<&'static str> {
    PAYLOAD_COMMANDS.iter().find(|(c, _)| *c == command).map(|(_, name)| *name)
}

/// MAV_CMD numbers of the items a mission may hold.
pub mod cmd {
    pub const NAV_WAYPOINT: u16 = 16;
    pub const NAV_LOITER_UNLIM: u16 = 17;
    pub const NAV_LOITER_TURNS: u16 = 18;
    pub const NAV_LOITER_TIME: u16 = 19;
    pub const NAV_RETURN_TO_LAUNCH: u16 = 20;
    pub const NAV_LAND: u16 = 21;
    pub const NAV_TAKEOFF: u16 = 22;
    pub const CONDITION_DELAY: u16 = 112;
    pub const DO_JUMP: u16 = 177;
    pub const DO_CHANGE_SPEED: u16 = 178;
    pub const DO_SET_SERVO: u16 = 183;
    pub const DO_CHANGE_ALTITUDE: u16 = 186;
    pub const DO_SET_ACTUATOR: u16 = 187;
    pub const DO_LAND_START: u16 = 189;
    pub const DO_SET_ROI_LOCATION: u16 = 195;
    pub const DO_SET_ROI: u16 = 201;
    /// Geofence items (mission type FENCE), see [`crate::fence`].
    pub const NAV_FENCE_RETURN_POINT: u16 = 5000;
    pub const NAV_FENCE_POLYGON_VERTEX_INCLUSION: u16 = 5001;
    pub const NAV_FENCE_POLYGON_VERTEX_EXCLUSION: u16 = 5002;
    pub const NAV_FENCE_CIRCLE_INCLUSION: u16 = 5003;
    pub const NAV_FENCE_CIRCLE_EXCLUSION: u16 = 5004;
    /// A rally point (mission type RALLY).
    pub const NAV_RALLY_POINT: u16 = 5100;
}

/// MAV_FRAME numbers a mission item may use.
pub mod frame {
    /// Altitude above mean sea level.
    pub const GLOBAL: u8 = 0;
    /// "Not a frame": items whose p5..p7 are not a position.
    pub const MISSION: u8 = 2;
    /// Altitude above home.
    pub const GLOBAL_RELATIVE_ALT: u8 = 3;
    /// As GLOBAL (the `_INT` variants only told that lat/lon were degE7).
    pub const GLOBAL_INT: u8 = 5;
    /// As GLOBAL_RELATIVE_ALT.
    pub const GLOBAL_RELATIVE_ALT_INT: u8 = 6;
    /// Altitude above terrain (fence items only, whose altitude is ignored).
    pub const GLOBAL_TERRAIN_ALT: u8 = 10;
    pub const GLOBAL_TERRAIN_ALT_INT: u8 = 11;
}

/// One item as numbers. For positional items p5/p6 are latitude/longitude in
/// degrees (already unscaled from degE7) and p7 the altitude in `frame`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RawItem {
    pub command: u16,
    pub frame: u8,
    pub params: [f64; 7],
}

/// What translating an item needs to know about the vehicle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ItemContext {
    /// Home altitude AMSL, m: the zero of relative frames (`None`: relative frames refused).
    pub home_altitude_m: Option<f64>,
    /// DO_SET_SERVO channel of the morph actuator (parameter `MORPH_SERVO_CH`).
    pub morph_servo_channel: f64,
    /// Airspeed DO_CHANGE_SPEED -2 ("default speed") means (parameter `AIRSPEED_CRUISE`), m/s.
    pub cruise_airspeed_mps: f64,
    /// Sequence number of the first mission item in the source's numbering: 1 where
    /// item 0 is home (ArduPilot, WPL files), else 0. DO_JUMP targets are shifted by it.
    pub first_seq: u16,
}

/// Why an item cannot be part of a mission. `Display` names the item's command.
#[derive(Clone, Debug, PartialEq, Error)]
pub enum ItemError {
    #[error("command {0} is not supported")]
    UnsupportedCommand(u16),
    #[error("command {command}: frame {frame} is not supported (GLOBAL or GLOBAL_RELATIVE_ALT)")]
    UnsupportedFrame { command: u16, frame: u8 },
    #[error("command {command}: param{param} {reason}")]
    InvalidParam { command: u16, param: u8, reason: String },
}

fn invalid(command: u16, param: u8, reason: impl Into<String>) -> ItemError {
    ItemError::InvalidParam { command, param, reason: reason.into() }
}

/// Altitude AMSL of `z` in `frame`.
fn altitude_amsl(command: u16, frame: u8, z: f64, ctx: &ItemContext) -> Result<f64, ItemError> {
    match frame {
        frame::GLOBAL | frame::GLOBAL_INT => Ok(z),
        frame::GLOBAL_RELATIVE_ALT | frame::GLOBAL_RELATIVE_ALT_INT => match ctx.home_altitude_m {
            Some(home) => Ok(z + home),
            None => Err(invalid(command, 7, "is relative to a home that is not known")),
        },
        other => Err(ItemError::UnsupportedFrame { command, frame: other }),
    }
}

/// A whole number in [min, max], or None.
fn whole(v: f64, min: f64, max: f64) -> Option<f64> {
    (v.is_finite() && v.fract() == 0.0 && (min..=max).contains(&v)).then_some(v)
}

/// Translates one item. Values are copied as given (NaN included) except where the
/// MAVLink specification gives a value a meaning; [`crate::Mission::validate`] then
/// checks them.
pub fn from_raw(raw: &RawItem, ctx: &ItemContext) -> Result<MissionCommand, ItemError> {
    let c = raw.command;
    let p = raw.params;
    let position = || -> Result<(f64, f64, f64), ItemError> { Ok((p[4], p[5], altitude_amsl(c, raw.frame, p[6], ctx)?)) };
    Ok(match c {
        cmd::NAV_WAYPOINT => {
            let (lat_deg, lon_deg, altitude_m) = position()?;
            MissionCommand::Waypoint { lat_deg, lon_deg, altitude_m, acceptance_radius_m: p[1] }
        }
        cmd::NAV_LOITER_UNLIM => {
            let (lat_deg, lon_deg, altitude_m) = position()?;
            MissionCommand::LoiterUnlimited { lat_deg, lon_deg, altitude_m, radius_m: p[2] }
        }
        cmd::NAV_LOITER_TURNS => {
            let (lat_deg, lon_deg, altitude_m) = position()?;
            MissionCommand::LoiterTurns { lat_deg, lon_deg, altitude_m, radius_m: p[2], turns: p[0] }
        }
        cmd::NAV_LOITER_TIME => {
            let (lat_deg, lon_deg, altitude_m) = position()?;
            MissionCommand::LoiterTime { lat_deg, lon_deg, altitude_m, radius_m: p[2], time_s: p[0] }
        }
        cmd::NAV_RETURN_TO_LAUNCH => MissionCommand::ReturnToLaunch,
        cmd::NAV_LAND => {
            let (lat_deg, lon_deg, altitude_m) = position()?;
            MissionCommand::Land { lat_deg, lon_deg, altitude_m }
        }
        cmd::DO_LAND_START => MissionCommand::LandStart,
        cmd::NAV_TAKEOFF => MissionCommand::Takeoff { pitch_deg: p[0], altitude_m: altitude_amsl(c, raw.frame, p[6], ctx)? },
        cmd::CONDITION_DELAY => MissionCommand::Delay { delay_s: p[0] },
        cmd::DO_JUMP => {
            let first = f64::from(ctx.first_seq);
            let Some(target) = whole(p[0], first, f64::from(u16::MAX)) else {
                return Err(invalid(c, 1, format!("jump target {} is not a mission item number (first is {first})", p[0])));
            };
            // ArduPilot's -1 ("for ever") is kept as the largest count: 65535 laps.
            let repeat = if p[1] == -1.0 {
                u16::MAX
            } else {
                match whole(p[1], 0.0, f64::from(u16::MAX)) {
                    Some(r) => r as u16,
                    None => return Err(invalid(c, 2, format!("repeat {} is not a whole number in [-1, 65535]", p[1]))),
                }
            };
            MissionCommand::Jump { target: (target - first) as u16, repeat }
        }
        cmd::DO_CHANGE_SPEED => {
            if p[0] != 0.0 && p[0] != 1.0 {
                return Err(invalid(c, 1, format!("speed type {} unsupported (0 airspeed, 1 ground speed)", p[0])));
            }
            let airspeed_mps = if p[1] == -2.0 {
                ctx.cruise_airspeed_mps
            } else if p[1] == -1.0 {
                // "No change" has nothing to fly: refused rather than silently dropped,
                // which would renumber the items after it.
                return Err(invalid(c, 2, "-1 (no change) is not a speed"));
            } else {
                p[1]
            };
            MissionCommand::ChangeSpeed { airspeed_mps }
        }
        cmd::DO_CHANGE_ALTITUDE => {
            // The altitude's frame is p2 when the item itself says "no frame".
            let f = if raw.frame == frame::MISSION && !p[1].is_nan() {
                match whole(p[1], 0.0, 255.0) {
                    Some(f) => f as u8,
                    None => return Err(invalid(c, 2, format!("frame {} is not a frame number", p[1]))),
                }
            } else if raw.frame == frame::MISSION {
                frame::GLOBAL
            } else {
                raw.frame
            };
            MissionCommand::ChangeAltitude { altitude_m: altitude_amsl(c, f, p[0], ctx)? }
        }
        cmd::DO_SET_ACTUATOR => {
            if !p[6].is_nan() && p[6] != 0.0 {
                return Err(invalid(c, 7, "only actuator set 0 exists"));
            }
            if p[0].is_nan() {
                // NaN is "no change" for actuator 1: an item that does nothing would
                // still need a number, so it is refused with the reason.
                return Err(invalid(c, 1, "is NaN (no change): the item would do nothing"));
            }
            MissionCommand::SetMorph { xi: (p[0] + 1.0) / 2.0 }
        }
        cmd::DO_SET_SERVO => {
            if p[0] != ctx.morph_servo_channel {
                return Err(invalid(c, 1, format!("servo {} is not the morph servo {}", p[0], ctx.morph_servo_channel)));
            }
            MissionCommand::SetMorph { xi: (p[1] - 1000.0) / 1000.0 }
        }
        other if payload_name(other).is_some() => MissionCommand::Payload { command: other, frame: raw.frame, params: p },
        other => return Err(ItemError::UnsupportedCommand(other)),
    })
}

/// The item that stands for `command`: positions in frame GLOBAL (AMSL), other items
/// in frame MISSION; the morph as DO_SET_ACTUATOR. `first_seq` as in [`ItemContext`].
pub fn to_raw(command: &MissionCommand, first_seq: u16) -> RawItem {
    let nan = f64::NAN;
    let positional =
        |command, p1, p2, p3, lat, lon, alt| RawItem { command, frame: frame::GLOBAL, params: [p1, p2, p3, nan, lat, lon, alt] };
    let other = |command, params| RawItem { command, frame: frame::MISSION, params };
    match *command {
        MissionCommand::Waypoint { lat_deg, lon_deg, altitude_m, acceptance_radius_m } => {
            positional(cmd::NAV_WAYPOINT, 0.0, acceptance_radius_m, 0.0, lat_deg, lon_deg, altitude_m)
        }
        MissionCommand::LoiterUnlimited { lat_deg, lon_deg, altitude_m, radius_m } => {
            positional(cmd::NAV_LOITER_UNLIM, 0.0, 0.0, radius_m, lat_deg, lon_deg, altitude_m)
        }
        MissionCommand::LoiterTime { lat_deg, lon_deg, altitude_m, radius_m, time_s } => {
            positional(cmd::NAV_LOITER_TIME, time_s, 0.0, radius_m, lat_deg, lon_deg, altitude_m)
        }
        MissionCommand::LoiterTurns { lat_deg, lon_deg, altitude_m, radius_m, turns } => {
            positional(cmd::NAV_LOITER_TURNS, turns, 0.0, radius_m, lat_deg, lon_deg, altitude_m)
        }
        MissionCommand::ReturnToLaunch => other(cmd::NAV_RETURN_TO_LAUNCH, [0.0; 7]),
        MissionCommand::Takeoff { pitch_deg, altitude_m } => {
            RawItem { command: cmd::NAV_TAKEOFF, frame: frame::GLOBAL, params: [pitch_deg, 0.0, 0.0, nan, 0.0, 0.0, altitude_m] }
        }
        MissionCommand::Land { lat_deg, lon_deg, altitude_m } => {
            positional(cmd::NAV_LAND, 0.0, 0.0, 0.0, lat_deg, lon_deg, altitude_m)
        }
        MissionCommand::LandStart => other(cmd::DO_LAND_START, [0.0; 7]),
        MissionCommand::ChangeSpeed { airspeed_mps } => {
            other(cmd::DO_CHANGE_SPEED, [0.0, airspeed_mps, -1.0, 0.0, 0.0, 0.0, 0.0])
        }
        MissionCommand::ChangeAltitude { altitude_m } => {
            other(cmd::DO_CHANGE_ALTITUDE, [altitude_m, f64::from(frame::GLOBAL), 0.0, 0.0, 0.0, 0.0, 0.0])
        }
        // Actuators 2-4 NaN ("no change"); 5 and 6 are 0 because MISSION_ITEM_INT carries
        // them in integer fields that have no NaN (and clients such as MAVProxy fail to
        // convert a NaN there). The vehicle ignores all five.
        MissionCommand::SetMorph { xi } => other(cmd::DO_SET_ACTUATOR, [2.0 * xi - 1.0, nan, nan, nan, 0.0, 0.0, 0.0]),
        MissionCommand::Delay { delay_s } => other(cmd::CONDITION_DELAY, [delay_s, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]),
        MissionCommand::Jump { target, repeat } => {
            other(cmd::DO_JUMP, [f64::from(target) + f64::from(first_seq), f64::from(repeat), 0.0, 0.0, 0.0, 0.0, 0.0])
        }
        MissionCommand::Payload { command, frame, params } => RawItem { command, frame, params },
    }
}

/// Whether the item's p5..p7 are a position (and its frame matters).
pub fn is_positional(command: u16) -> bool {
    matches!(
        command,
        cmd::NAV_WAYPOINT
            | cmd::NAV_LOITER_UNLIM
            | cmd::NAV_LOITER_TURNS
            | cmd::NAV_LOITER_TIME
            | cmd::NAV_LAND
            | cmd::NAV_FENCE_RETURN_POINT
            | cmd::NAV_FENCE_POLYGON_VERTEX_INCLUSION
            | cmd::NAV_FENCE_POLYGON_VERTEX_EXCLUSION
            | cmd::NAV_FENCE_CIRCLE_INCLUSION
            | cmd::NAV_FENCE_CIRCLE_EXCLUSION
            | cmd::NAV_RALLY_POINT
    )
}

/// Commands whose p5, p6 are a latitude and longitude, so that MISSION_ITEM_INT carries
/// them in degE7: the positional ones and those ArduPilot also stores with a location
/// (`AP_Mission::stored_in_location`: NAV_TAKEOFF, DO_LAND_START, DO_SET_ROI), with
/// DO_SET_ROI_LOCATION, whose p5, p6 are a location in the common dialect.
pub fn carries_location(command: u16) -> bool {
    is_positional(command)
        || matches!(command, cmd::NAV_TAKEOFF | cmd::DO_LAND_START | cmd::DO_SET_ROI_LOCATION | cmd::DO_SET_ROI)
}

/// The parameter (1..=7) of an item of command `command` that a
/// [`crate::MissionError`] field came from, so that the refusal can name it
/// (MISSION_ACK's INVALID_PARAMn). `None` for fields no parameter carries.
pub fn param_of(command: u16, field: &str) -> Option<u8> {
    Some(match (command, field) {
        (_, "latitude") => 5,
        (_, "longitude") => 6,
        (cmd::DO_CHANGE_ALTITUDE, "altitude") => 1,
        (_, "altitude") => 7,
        (_, "acceptance radius") => 2,
        (_, "loiter radius") => 3,
        (_, "loiter time" | "turns" | "delay" | "pitch") => 1,
        (_, "airspeed") => 2,
        (cmd::DO_SET_SERVO, "xi") => 2,
        (_, "xi") => 1,
        _ => return None,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const CTX: ItemContext =
        ItemContext { home_altitude_m: Some(488.0), morph_servo_channel: 9.0, cruise_airspeed_mps: 40.0, first_seq: 1 };

    fn raw(command: u16, frame: u8, params: [f64; 7]) -> RawItem {
        RawItem { command, frame, params }
    }

    #[test]
    fn frames_and_nan_meanings() {
        let nan = f64::NAN;
        let wp = from_raw(&raw(16, frame::GLOBAL_RELATIVE_ALT, [0.0, 30.0, 0.0, nan, 47.4, 8.5, 4512.0]), &CTX);
        assert_eq!(
            wp,
            Ok(MissionCommand::Waypoint { lat_deg: 47.4, lon_deg: 8.5, altitude_m: 5000.0, acceptance_radius_m: 30.0 })
        );
        let local = from_raw(&raw(16, 1, [0.0; 7]), &CTX);
        assert_eq!(local, Err(ItemError::UnsupportedFrame { command: 16, frame: 1 }));
        assert_eq!(from_raw(&raw(31, 0, [0.0; 7]), &CTX), Err(ItemError::UnsupportedCommand(31)));
        let land = from_raw(&raw(21, frame::GLOBAL_RELATIVE_ALT, [0.0, 0.0, 0.0, nan, 47.4, 8.5, 0.0]), &CTX);
        assert_eq!(land, Ok(MissionCommand::Land { lat_deg: 47.4, lon_deg: 8.5, altitude_m: 488.0 }));
        // The RTL item's frame does not matter.
        assert_eq!(from_raw(&raw(20, 1, [0.0; 7]), &CTX), Ok(MissionCommand::ReturnToLaunch));
        let no_home = ItemContext { home_altitude_m: None, ..CTX };
        assert!(matches!(from_raw(&raw(16, 3, [0.0; 7]), &no_home), Err(ItemError::InvalidParam { param: 7, .. })));
    }

    #[test]
    fn morph_speed_jump() {
        let nan = f64::NAN;
        let act = from_raw(&raw(187, 2, [0.0, nan, nan, nan, nan, nan, nan]), &CTX);
        assert_eq!(act, Ok(MissionCommand::SetMorph { xi: 0.5 }));
        let servo = from_raw(&raw(183, 2, [9.0, 2000.0, 0.0, 0.0, 0.0, 0.0, 0.0]), &CTX);
        assert_eq!(servo, Ok(MissionCommand::SetMorph { xi: 1.0 }));
        assert!(matches!(
            from_raw(&raw(183, 2, [3.0, 1500.0, 0.0, 0.0, 0.0, 0.0, 0.0]), &CTX),
            Err(ItemError::InvalidParam { param: 1, .. })
        ));
        let cruise = from_raw(&raw(178, 2, [0.0, -2.0, -1.0, 0.0, 0.0, 0.0, 0.0]), &CTX);
        assert_eq!(cruise, Ok(MissionCommand::ChangeSpeed { airspeed_mps: 40.0 }));
        let jump = from_raw(&raw(177, 2, [1.0, -1.0, 0.0, 0.0, 0.0, 0.0, 0.0]), &CTX);
        assert_eq!(jump, Ok(MissionCommand::Jump { target: 0, repeat: u16::MAX }));
        assert!(matches!(
            from_raw(&raw(177, 2, [0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0]), &CTX),
            Err(ItemError::InvalidParam { param: 1, .. })
        ));
    }

    #[test]
    fn round_trip_through_numbers() {
        let items = [
            MissionCommand::Waypoint { lat_deg: 47.4, lon_deg: 8.5, altitude_m: 5000.0, acceptance_radius_m: 50.0 },
            MissionCommand::LoiterTurns { lat_deg: 47.4, lon_deg: 8.5, altitude_m: 5000.0, radius_m: -300.0, turns: 2.0 },
            MissionCommand::LoiterTime { lat_deg: 47.4, lon_deg: 8.5, altitude_m: 5000.0, radius_m: 300.0, time_s: 60.0 },
            MissionCommand::LoiterUnlimited { lat_deg: 47.4, lon_deg: 8.5, altitude_m: 5000.0, radius_m: 300.0 },
            MissionCommand::ReturnToLaunch,
            MissionCommand::ChangeSpeed { airspeed_mps: 45.0 },
            MissionCommand::ChangeAltitude { altitude_m: 5100.0 },
            MissionCommand::SetMorph { xi: 0.25 },
            MissionCommand::Delay { delay_s: 5.0 },
            MissionCommand::Jump { target: 2, repeat: 3 },
            MissionCommand::Land { lat_deg: 47.4, lon_deg: 8.5, altitude_m: 488.0 },
            MissionCommand::LandStart,
        ];
        for item in items {
            assert_eq!(from_raw(&to_raw(&item, 1), &CTX), Ok(item), "{item:?}");
        }
        assert_eq!(param_of(cmd::DO_SET_SERVO, "xi"), Some(2));
        assert_eq!(param_of(cmd::NAV_WAYPOINT, "altitude"), Some(7));
        assert_eq!(param_of(cmd::DO_CHANGE_ALTITUDE, "altitude"), Some(1));
    }
}
