//! The MAVLink mission protocol (mavlink.io, "Mission Protocol"), mission type MISSION:
//! upload, download, clear, set current, progress. A state machine with no socket:
//! each handler gets the sender and the vehicle's current state and pushes effects
//! that the server carries out (replies, STATUSTEXT, vehicle commands whose outcome
//! comes back to the service).
//!
//! - **Upload**: MISSION_COUNT, then the vehicle requests each item in turn and the
//!   peer answers with MISSION_ITEM_INT or MISSION_ITEM (both accepted). Requests are
//!   MISSION_REQUEST under the ArduPilot identity (as ArduPilot sends them), else
//!   MISSION_REQUEST_INT, or MISSION_REQUEST once the peer has answered with the
//!   float MISSION_ITEM. An unanswered request is resent after 1.5 s, at most 5 times
//!   (the specification's default timeout and retries), then the upload is cancelled
//!   (MISSION_ACK OPERATION_CANCELLED). Items are translated as they arrive
//!   ([`missions::item`]); the whole mission is checked with [`Mission::validate`]
//!   against the setpoint limits and then handed to the vehicle, whose outcome is the
//!   final MISSION_ACK. Until then the old mission stays loaded (the upload is atomic,
//!   as the specification asks). Every refusal is one MISSION_ACK with the matching
//!   code (UNSUPPORTED for a command, UNSUPPORTED_FRAME, INVALID_PARAMn for a value,
//!   INVALID_SEQUENCE for a skipped item, NO_SPACE for more than 1000 items, DENIED
//!   when the vehicle refuses) and a STATUSTEXT naming the item. An item older than
//!   the one requested (an answer to a resent request) is dropped; a retransmitted
//!   last item within 3 s of the end gets the same MISSION_ACK again.
//! - **Download**: MISSION_REQUEST_LIST is answered with MISSION_COUNT; each
//!   MISSION_REQUEST_INT / MISSION_REQUEST with the item as MISSION_ITEM_INT /
//!   MISSION_ITEM (stateless, as ArduPilot). Items of the mission last uploaded come
//!   back as uploaded: command, frame (an `_INT` frame as its twin, 6 as 3, as
//!   ArduPlane), altitude and every parameter. A mission from elsewhere (a scenario
//!   or plan file) comes back in frame GLOBAL (altitudes AMSL) with the morph as
//!   DO_SET_ACTUATOR.
//! - **Item 0 is home** under the ArduPilot identity, as ArduPilot and QGroundControl
//!   expect: downloads start with home (NAV_WAYPOINT, AMSL), uploads' item 0 is read
//!   and ignored (home is not moved by a mission; a positional item 0 more than
//!   [`HOME_ITEM_TOLERANCE_M`] from home is a lost waypoint, named in a WARNING once
//!   the upload is accepted), and every sequence number on the
//!   link (MISSION_CURRENT, MISSION_ITEM_REACHED, DO_JUMP targets, set current) is the
//!   mission's own plus one. The generic identity numbers from 0 without home.
//! - MISSION_CLEAR_ALL (types MISSION and ALL) clears; MISSION_SET_CURRENT sets the
//!   current item (success shows in MISSION_CURRENT, failure in a STATUSTEXT).
//! - MISSION_ITEM(_INT) with `current` 2 is no upload but a GUIDED fly-to
//!   ([`GUIDED_CURRENT`]), answered with MISSION_ACK.
//! - **Fence and rally** (types FENCE and RALLY, [`geofence`]): uploaded, downloaded
//!   and cleared the same way, numbered from 0 (no home item) under both identities.
//!   The items are checked whole at the end ([`missions::fence`]: a polygon of fewer
//!   than 3 vertices, inconsistent vertex counts, NaN, a position off the Earth, a
//!   non-positive radius, a second return point, a rally point not in a relative
//!   frame), refused with one MISSION_ACK and a STATUSTEXT naming the item, or handed
//!   to the vehicle, which enforces the fence and flies to the rally points. Downloads
//!   return the items as uploaded (an `_INT` frame as its twin). An empty list is
//!   accepted and removes them. MISSION_CLEAR_ALL with type ALL clears all three.
//!
//! State is bounded: at most [`MAX_UPLOADS`] uploads at once (one per source address), each of at
//! most [`MAX_ITEMS`] items and removed on completion or timeout.

// MISSION_REQUEST and MISSION_ITEM are deprecated in the dialect, but ArduPilot, its
// ground stations and pymavlink still use them, and the specification asks that they
// be supported: serve them.
#![allow(deprecated)]

use std::collections::HashMap;
use std::net::SocketAddr;
use std::time::{Duration, Instant};

use interface::{names, ParamTable, VehicleCommand, VehicleTelemetry};
use mavlink::dialects::ardupilotmega::{
    MavCmd, MavFrame, MavMessage, MavMissionResult, MavMissionType, MavResult, MavSeverity, MISSION_ACK_DATA, MISSION_COUNT_DATA,
    MISSION_ITEM_DATA, MISSION_ITEM_INT_DATA, MISSION_ITEM_REACHED_DATA, MISSION_REQUEST_DATA, MISSION_REQUEST_INT_DATA,
};
use missions::item::{self, cmd, frame, ItemContext, ItemError, RawItem};
use missions::mission::MAX_ITEMS;
use missions::{Mission, MissionCommand, MissionError};
use num_traits::FromPrimitive;

use crate::identity::Identity;
use crate::wire::RawMissionItem;

mod codes;
pub use codes::raw_item;
mod download;
mod geofence;
mod upload;
use geofence::Stored;

/// A request not answered within this is resent (the specification's default).
pub const ITEM_TIMEOUT: Duration = Duration::from_millis(1500);
/// Resends before an upload is given up (the specification's maximum).
pub const MAX_RETRIES: u8 = 5;
/// Uploads in progress at once (each from its own source address).
pub const MAX_UPLOADS: usize = 4;
/// How long a finished upload's result is kept to answer a retransmitted last item.
const DONE_MEMORY: Duration = Duration::from_secs(3);

/// A peer: address, system id, component id.
pub(crate) type PeerKey = (SocketAddr, u8, u8);

/// The sequence number of mission item 0 on the link: 1 under the ArduPilot identity
/// (item 0 is home), else 0.
pub fn first_seq(identity: Identity) -> u16 {
    match identity {
        Identity::ArdupilotPlane => 1,
        Identity::Generic => 0,
    }
}

/// A vehicle request made on behalf of the mission protocol, answered through
/// [`MissionService::on_outcome`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum MissionOp {
    /// The end of upload `id` (a restarted upload gets a new id).
    Upload { id: u32 },
    /// MISSION_CLEAR_ALL of this type.
    Clear { mission_type: MavMissionType },
    /// The fence or rally part of a MISSION_CLEAR_ALL of type ALL (answered by the mission part).
    ClearPart { mission_type: MavMissionType },
    /// MISSION_SET_CURRENT.
    SetCurrent,
    /// A guided "fly to" item (MISSION_ITEM with `current` 2).
    Guided,
}

/// MISSION_ITEM's `current` value that makes it a GUIDED fly-to rather than an upload
/// (ArduPilot's convention, MAVProxy's `guided` and dronekit's `simple_goto`).
pub const GUIDED_CURRENT: u8 = 2;

/// What the server is asked to do.
// Most effects are replies: boxing the message would allocate for each of them.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum Effect {
    /// Send to one peer.
    Reply { to: SocketAddr, msg: MavMessage },
    /// A STATUSTEXT (before the MISSION_ACK that follows it): a refusal's reason to
    /// the requester alone (`to`), news of the vehicle's mission to every operator.
    Text { to: Option<SocketAddr>, severity: MavSeverity, text: String },
    /// Hand a command to the vehicle; its outcome comes back with `op`.
    Submit { key: PeerKey, op: MissionOp, command: VehicleCommand },
}

/// What the handlers read of the vehicle.
#[derive(Debug, Clone, Copy)]
pub(crate) struct VehicleView<'a> {
    pub telemetry: &'a VehicleTelemetry,
    pub params: &'a ParamTable,
    pub mission: &'a Mission,
}

#[derive(Debug)]
struct Upload {
    id: u32,
    /// MISSION, FENCE or RALLY.
    mission_type: MavMissionType,
    /// Items announced (link numbering, home included under ArduPilot).
    count: u16,
    /// The sequence number requested next.
    next: u16,
    items: Vec<MissionCommand>,
    /// The MAV_CMD each item came from (to name the parameter of a validation error).
    sources: Vec<u16>,
    int_requests: bool,
    last_request: Instant,
    retries: u8,
    /// All items are in; the vehicle has the mission and has not answered yet.
    waiting_vehicle: bool,
    /// Item 0 was a waypoint away from home, lost to home's place (told once accepted).
    lost_item: Option<String>,
    /// The items as they came (frame, altitude and parameters), for downloads.
    raws: Vec<RawItem>,
    /// The mission handed to the vehicle, while it decides.
    sent: Option<Mission>,
}

#[derive(Debug, Clone, Copy)]
struct Done {
    mission_type: MavMissionType,
    last_seq: u16,
    result: MavMissionResult,
    at: Instant,
}

/// Farther than this from home, an item 0 is a waypoint of the client's, not its idea of
/// home, m (a ground station's planned home may sit a little off the vehicle's).
pub const HOME_ITEM_TOLERANCE_M: f64 = 100.0;

/// The mission protocol of one vehicle.
#[derive(Debug)]
pub(crate) struct MissionService {
    first_seq: u16,
    ardupilot: bool,
    uploads: HashMap<PeerKey, Upload>,
    done: HashMap<PeerKey, Done>,
    next_id: u32,
    /// The last mission accepted by upload and its items as uploaded: downloads
    /// return these while the vehicle flies that mission.
    as_uploaded: Option<(Mission, Vec<RawItem>)>,
    /// The fence and rally items the vehicle accepted, as uploaded.
    stored: Stored,
}
impl MissionService {
    pub(crate) fn new(identity: Identity) -> Self {
        MissionService {
            first_seq: first_seq(identity),
            ardupilot: identity == Identity::ArdupilotPlane,
            uploads: HashMap::new(),
            done: HashMap::new(),
            next_id: 0,
            as_uploaded: None,
            stored: Stored::default(),
        }
    }

    /// Mission numbering of a sequence number on the link (home, item 0 under
    /// ArduPilot, is taken as the first item).
    pub(crate) fn mission_seq(&self, link_seq: u16) -> u16 {
        link_seq.saturating_sub(self.first_seq)
    }

    /// MISSION_ITEM_REACHED for mission item `seq`.
    pub(crate) fn reached(&self, seq: u16) -> MavMessage {
        MavMessage::MISSION_ITEM_REACHED(MISSION_ITEM_REACHED_DATA { seq: seq.saturating_add(self.first_seq) })
    }

    fn ack(key: PeerKey, result: MavMissionResult, mission_type: MavMissionType, out: &mut Vec<Effect>) {
        let msg = MavMessage::MISSION_ACK(MISSION_ACK_DATA {
            target_system: key.1,
            target_component: key.2,
            mavtype: result,
            mission_type,
            opaque_id: 0,
        });
        out.push(Effect::Reply { to: key.0, msg });
    }

    /// A warning about `key`'s request, to it alone.
    fn warn(key: PeerKey, text: String, out: &mut Vec<Effect>) {
        out.push(Effect::Text { to: Some(key.0), severity: MavSeverity::MAV_SEVERITY_WARNING, text });
    }

    fn unsupported_type(key: PeerKey, mission_type: MavMissionType, out: &mut Vec<Effect>) {
        Self::ack(key, MavMissionResult::MAV_MISSION_UNSUPPORTED, mission_type, out);
    }

    fn request(key: PeerKey, up: &Upload, out: &mut Vec<Effect>) {
        let mission_type = up.mission_type;
        let (target_system, target_component, seq) = (key.1, key.2, up.next);
        let msg = if up.int_requests {
            MavMessage::MISSION_REQUEST_INT(MISSION_REQUEST_INT_DATA { seq, target_system, target_component, mission_type })
        } else {
            MavMessage::MISSION_REQUEST(MISSION_REQUEST_DATA { seq, target_system, target_component, mission_type })
        };
        out.push(Effect::Reply { to: key.0, msg });
    }

    /// Ends the upload of `key` with `result`: the reason first, then the one MISSION_ACK.
    fn finish_upload(
        &mut self,
        key: PeerKey,
        result: MavMissionResult,
        text: Option<String>,
        now: Instant,
        out: &mut Vec<Effect>,
    ) {
        let mut mission_type = MavMissionType::MAV_MISSION_TYPE_MISSION;
        if let Some(up) = self.uploads.remove(&key) {
            mission_type = up.mission_type;
            self.remember(key, Done { mission_type, last_seq: up.count.saturating_sub(1), result, at: now });
        }
        if let Some(text) = text {
            // A new mission is news for every operator; a refusal is the requester's.
            let (to, severity) = if result == MavMissionResult::MAV_MISSION_ACCEPTED {
                (None, MavSeverity::MAV_SEVERITY_INFO)
            } else {
                (Some(key.0), MavSeverity::MAV_SEVERITY_WARNING)
            };
            out.push(Effect::Text { to, severity, text });
        }
        Self::ack(key, result, mission_type, out);
    }

    fn remember(&mut self, key: PeerKey, done: Done) {
        // Bounded: expired entries go first; a flood of peers only loses the memory.
        if self.done.len() >= 4 * MAX_UPLOADS {
            self.done.retain(|_, d| done.at.duration_since(d.at) < DONE_MEMORY);
            if self.done.len() >= 4 * MAX_UPLOADS {
                self.done.clear();
            }
        }
        self.done.insert(key, done);
    }

    /// Resends unanswered requests and gives up on silent peers.
    pub(crate) fn poll(&mut self, now: Instant, out: &mut Vec<Effect>) {
        if self.uploads.is_empty() {
            return;
        }
        let mut expired: Option<PeerKey> = None;
        for (key, up) in &mut self.uploads {
            if up.waiting_vehicle || now.duration_since(up.last_request) < ITEM_TIMEOUT {
                continue;
            }
            if up.retries >= MAX_RETRIES {
                // One per poll: the server polls every 10 ms.
                expired = Some(*key);
                continue;
            }
            up.retries += 1;
            up.last_request = now;
            Self::request(*key, up, out);
        }
        if let Some(key) = expired {
            let next = self.uploads.get(&key).map_or(0, |u| u.next);
            let text = format!("Mission upload timed out waiting for item {next}");
            self.finish_upload(key, MavMissionResult::MAV_MISSION_OPERATION_CANCELLED, Some(text), now, out);
        }
    }
}

#[cfg(test)]
mod tests;
