//! Missions: the items a vehicle flies in AUTO, in domain units (degrees of
//! latitude and longitude, metres above mean sea level, m/s, s). The MAVLink
//! mission protocol, QGroundControl `.plan` files and the `QGC WPL 110` text
//! format all translate into [`Mission`]; validation happens here, once.
//!
//! Item numbering is the mission's own (0-based, no home item): under the
//! ArduPilot identity the bridge adds and strips ArduPilot's item 0 (home).

use serde::{Deserialize, Serialize};
use sim::atmosphere::FLOOR_M;
use thiserror::Error;

/// What one item asks for. Positions are WGS-84 degrees, altitudes m AMSL.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum MissionCommand {
    /// MAV_CMD_NAV_WAYPOINT: fly to the point; reached within `acceptance_radius_m`.
    Waypoint { lat_deg: f64, lon_deg: f64, altitude_m: f64, acceptance_radius_m: f64 },
    /// MAV_CMD_NAV_LOITER_UNLIM: circle the point for ever.
    LoiterUnlimited { lat_deg: f64, lon_deg: f64, altitude_m: f64, radius_m: f64 },
    /// MAV_CMD_NAV_LOITER_TIME: circle the point for `time_s` once there.
    LoiterTime { lat_deg: f64, lon_deg: f64, altitude_m: f64, radius_m: f64, time_s: f64 },
    /// MAV_CMD_NAV_LOITER_TURNS: circle the point `turns` times once there.
    LoiterTurns { lat_deg: f64, lon_deg: f64, altitude_m: f64, radius_m: f64, turns: f64 },
    /// MAV_CMD_NAV_RETURN_TO_LAUNCH.
    ReturnToLaunch,
    /// MAV_CMD_NAV_TAKEOFF: roll, rotate and climb out at `pitch_deg` (0: the
    /// vehicle's default) to `altitude_m` AMSL; in the air, climb to it.
    Takeoff { pitch_deg: f64, altitude_m: f64 },
    /// MAV_CMD_NAV_LAND: approach on the glide path from where the item starts to
    /// the touchdown point (`altitude_m` AMSL is its elevation), flare, touch down,
    /// roll out and disarm. The item never completes, as in ArduPlane.
    Land { lat_deg: f64, lon_deg: f64, altitude_m: f64 },
    /// MAV_CMD_DO_LAND_START: marks where the landing sequence begins
    /// (MAV_CMD_DO_LAND_START as a command jumps there); flown, it does nothing.
    LandStart,
    /// MAV_CMD_DO_CHANGE_SPEED (airspeed).
    ChangeSpeed { airspeed_mps: f64 },
    /// MAV_CMD_DO_CHANGE_ALTITUDE.
    ChangeAltitude { altitude_m: f64 },
    /// MAV_CMD_DO_SET_ACTUATOR or MAV_CMD_DO_SET_SERVO on the morph channel.
    SetMorph { xi: f64 },
    /// MAV_CMD_CONDITION_DELAY: hold the next item back by `delay_s`.
    Delay { delay_s: f64 },
    /// MAV_CMD_DO_JUMP: go back to item `target` (mission numbering), `repeat` more times.
    Jump { target: u16, repeat: u16 },
    /// A camera, gimbal or region-of-interest item ([`crate::item::PAYLOAD_COMMANDS`])
    /// for hardware the vehicle does not have: kept as sent (returned on download),
    /// skipped when reached.
    Payload { command: u16, frame: u8, params: [f64; 7] },
}

/// Steepest climb-out pitch a NAV_TAKEOFF may ask, deg (the vehicle's TKOFF_LVL_PITCH range).
pub const TAKEOFF_PITCH_MAX_DEG: f64 = 20.0;

/// The envelope a mission is checked against (the vehicle's setpoint limits).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MissionLimits {
    pub altitude_min_m: f64,
    pub altitude_max_m: f64,
    pub airspeed_min_mps: f64,
    pub airspeed_max_mps: f64,
}

/// Why a mission was refused; `item` is the offending item's index.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum MissionError {
    #[error("item {item}: {field} is not a finite number")]
    NotFinite { item: usize, field: &'static str },
    #[error("item {item}: {field} {value} outside [{min}, {max}]")]
    OutOfRange { item: usize, field: &'static str, value: f64, min: f64, max: f64 },
    #[error("item {item}: jump target {target} is not an item of this mission ({len} items)")]
    BadJump { item: usize, target: u16, len: usize },
    #[error("mission has {0} items, at most {MAX_ITEMS} are accepted")]
    TooLong(usize),
}

impl MissionError {
    /// The offending item, if the error concerns one.
    pub fn item(&self) -> Option<usize> {
        match *self {
            Self::NotFinite { item, .. } | Self::OutOfRange { item, .. } | Self::BadJump { item, .. } => Some(item),
            Self::TooLong(_) => None,
        }
    }

    /// The same error with item numbers (and a jump's target) counted from `first`
    /// instead of 0, for sources whose item 0 is home (ArduPilot, WPL files).
    pub fn numbered_from(self, first: usize) -> Self {
        match self {
            Self::NotFinite { item, field } => Self::NotFinite { item: item + first, field },
            Self::OutOfRange { item, field, value, min, max } => Self::OutOfRange { item: item + first, field, value, min, max },
            Self::BadJump { item, target, len } => {
                Self::BadJump { item: item + first, target: target.saturating_add(first as u16), len }
            }
            Self::TooLong(n) => Self::TooLong(n),
        }
    }
}

/// Largest acceptance or loiter radius, m (ten kilometres: far beyond any turn).
pub const RADIUS_MAX_M: f64 = 10_000.0;

/// Most items a mission may hold (a bound on memory, far above any real mission).
pub const MAX_ITEMS: usize = 1000;

/// A validated list of items.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Mission {
    pub items: Vec<MissionCommand>,
}

impl Mission {
    /// Checks every item against `limits`; the first problem found is returned.
    pub fn validate(&self, limits: &MissionLimits) -> Result<(), MissionError> {
        if self.items.len() > MAX_ITEMS {
            return Err(MissionError::TooLong(self.items.len()));
        }
        for (item, cmd) in self.items.iter().enumerate() {
            let finite = |field, v: f64| if v.is_finite() { Ok(()) } else { Err(MissionError::NotFinite { item, field }) };
            let range = |field, v: f64, min: f64, max: f64| {
                finite(field, v)?;
                if v < min || v > max {
                    return Err(MissionError::OutOfRange { item, field, value: v, min, max });
                }
                Ok(())
            };
            let position = |lat: f64, lon: f64, alt: f64| {
                range("latitude", lat, -90.0, 90.0)?;
                range("longitude", lon, -180.0, 180.0)?;
                range("altitude", alt, limits.altitude_min_m, limits.altitude_max_m)
            };
            match *cmd {
                MissionCommand::Waypoint { lat_deg, lon_deg, altitude_m, acceptance_radius_m } => {
                    position(lat_deg, lon_deg, altitude_m)?;
                    range("acceptance radius", acceptance_radius_m, 0.0, RADIUS_MAX_M)?;
                }
                MissionCommand::LoiterUnlimited { lat_deg, lon_deg, altitude_m, radius_m } => {
                    position(lat_deg, lon_deg, altitude_m)?;
                    range("loiter radius", radius_m.abs(), 0.0, RADIUS_MAX_M)?;
                }
                MissionCommand::LoiterTime { lat_deg, lon_deg, altitude_m, radius_m, time_s } => {
                    position(lat_deg, lon_deg, altitude_m)?;
                    range("loiter radius", radius_m.abs(), 0.0, RADIUS_MAX_M)?;
                    range("loiter time", time_s, 0.0, 86_400.0)?;
                }
                MissionCommand::LoiterTurns { lat_deg, lon_deg, altitude_m, radius_m, turns } => {
                    position(lat_deg, lon_deg, altitude_m)?;
                    range("loiter radius", radius_m.abs(), 0.0, RADIUS_MAX_M)?;
                    range("turns", turns, 0.0, 1000.0)?;
                }
                MissionCommand::ReturnToLaunch | MissionCommand::LandStart | MissionCommand::Payload { .. } => {}
                MissionCommand::Land { lat_deg, lon_deg, altitude_m } => {
                    // The runway's elevation, which may lie below the lowest altitude target.
                    range("latitude", lat_deg, -90.0, 90.0)?;
                    range("longitude", lon_deg, -180.0, 180.0)?;
                    range("altitude", altitude_m, FLOOR_M, limits.altitude_max_m)?;
                }
                MissionCommand::Takeoff { pitch_deg, altitude_m } => {
                    range("pitch", pitch_deg, 0.0, TAKEOFF_PITCH_MAX_DEG)?;
                    range("altitude", altitude_m, limits.altitude_min_m, limits.altitude_max_m)?;
                }
                MissionCommand::ChangeSpeed { airspeed_mps } => {
                    range("airspeed", airspeed_mps, limits.airspeed_min_mps, limits.airspeed_max_mps)?;
                }
                MissionCommand::ChangeAltitude { altitude_m } => {
                    range("altitude", altitude_m, limits.altitude_min_m, limits.altitude_max_m)?;
                }
                MissionCommand::SetMorph { xi } => range("xi", xi, 0.0, 1.0)?,
                MissionCommand::Delay { delay_s } => range("delay", delay_s, 0.0, 86_400.0)?,
                MissionCommand::Jump { target, .. } => {
                    if usize::from(target) >= self.items.len() {
                        return Err(MissionError::BadJump { item, target, len: self.items.len() });
                    }
                }
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const LIMITS: MissionLimits =
        MissionLimits { altitude_min_m: 500.0, altitude_max_m: 8000.0, airspeed_min_mps: 25.0, airspeed_max_mps: 60.0 };

    fn wp(alt: f64) -> MissionCommand {
        MissionCommand::Waypoint { lat_deg: 47.4, lon_deg: 8.55, altitude_m: alt, acceptance_radius_m: 50.0 }
    }

    #[test]
    fn validation_names_the_item() {
        let ok = Mission {
            items: vec![wp(5000.0), MissionCommand::SetMorph { xi: 1.0 }, MissionCommand::Jump { target: 0, repeat: 2 }],
        };
        assert_eq!(ok.validate(&LIMITS), Ok(()));
        let high = Mission { items: vec![wp(5000.0), wp(9000.0)] };
        assert_eq!(high.validate(&LIMITS).unwrap_err().item(), Some(1));
        let nan = Mission { items: vec![wp(f64::NAN)] };
        assert!(matches!(nan.validate(&LIMITS), Err(MissionError::NotFinite { item: 0, .. })));
        let jump = Mission { items: vec![MissionCommand::Jump { target: 5, repeat: 1 }] };
        assert!(matches!(jump.validate(&LIMITS), Err(MissionError::BadJump { .. })));
    }
}
