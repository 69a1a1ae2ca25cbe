//! The fence and rally types of the mission protocol: what an upload becomes (a
//! vehicle command, or the refusal's MISSION_ACK code and text) and the items kept
//! for downloads. The check itself is [`missions::fence`]'s; this only converts.

use interface::VehicleCommand;
use mavlink::dialects::ardupilotmega::{MavMissionResult, MavMissionType};
use missions::item::RawItem;
use missions::{Fence, GeofenceError, RallyPoint};

use super::codes::invalid_param;

/// The geofence's mission types.
pub(super) const TYPES: [MavMissionType; 2] = [MavMissionType::MAV_MISSION_TYPE_FENCE, MavMissionType::MAV_MISSION_TYPE_RALLY];

pub(super) fn is_geofence_type(t: MavMissionType) -> bool {
    TYPES.contains(&t)
}

/// The command that removes every item of type `t` (None: not a geofence type).
pub(super) fn clear_command(t: MavMissionType) -> Option<VehicleCommand> {
    match t {
        MavMissionType::MAV_MISSION_TYPE_FENCE => Some(VehicleCommand::SetFence(Fence::default())),
        MavMissionType::MAV_MISSION_TYPE_RALLY => Some(VehicleCommand::SetRally(Vec::new())),
        _ => None,
    }
}

/// The MISSION_ACK code of a refused fence or rally upload.
fn code(e: &GeofenceError) -> MavMissionResult {
    match e {
        GeofenceError::UnsupportedCommand { .. } => MavMissionResult::MAV_MISSION_UNSUPPORTED,
        GeofenceError::UnsupportedFrame { .. } => MavMissionResult::MAV_MISSION_UNSUPPORTED_FRAME,
        GeofenceError::TooLong(_) => MavMissionResult::MAV_MISSION_NO_SPACE,
        other => other.param().map_or(MavMissionResult::MAV_MISSION_INVALID, invalid_param),
    }
}

/// The vehicle command for a complete upload of type `t`, or the refusal.
pub(super) fn command_of(t: MavMissionType, raws: &[RawItem]) -> Result<VehicleCommand, (MavMissionResult, String)> {
    let refuse = |what: &str, e: GeofenceError| (code(&e), format!("{what} rejected: {e}"));
    if t == MavMissionType::MAV_MISSION_TYPE_RALLY {
        RallyPoint::from_items(raws).map(VehicleCommand::SetRally).map_err(|e| refuse("Rally points", e))
    } else {
        Fence::from_items(raws).map(VehicleCommand::SetFence).map_err(|e| refuse("Fence", e))
    }
}

/// The fence and rally items the vehicle accepted, as uploaded.
#[derive(Debug, Default)]
pub(super) struct Stored {
    fence: Vec<RawItem>,
    rally: Vec<RawItem>,
}

impl Stored {
    pub(super) fn items(&self, t: MavMissionType) -> &[RawItem] {
        match t {
            MavMissionType::MAV_MISSION_TYPE_RALLY => &self.rally,
            MavMissionType::MAV_MISSION_TYPE_FENCE => &self.fence,
            _ => &[],
        }
    }

    /// Keeps the items of an accepted upload; the text ArduPilot sends then, if any.
    pub(super) fn keep(&mut self, t: MavMissionType, raws: Vec<RawItem>) -> Option<String> {
        match t {
            MavMissionType::MAV_MISSION_TYPE_RALLY => {
                self.rally = raws;
                Some("Rally points received".into())
            }
            _ => {
                self.fence = raws;
                None
            }
        }
    }

    pub(super) fn clear(&mut self, t: MavMissionType) {
        match t {
            MavMissionType::MAV_MISSION_TYPE_RALLY => self.rally.clear(),
            MavMissionType::MAV_MISSION_TYPE_FENCE => self.fence.clear(),
            MavMissionType::MAV_MISSION_TYPE_ALL => {
                self.rally.clear();
                self.fence.clear();
            }
            _ => {}
        }
    }
}
