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

mod geofence;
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

/// The warning for an item 0 that ArduPilot's rule replaces with home, when it is a
/// positional item away from home (what MAVSDK's `mission` plugin uploads).
fn lost_home_item(it: &RawMissionItem, telemetry: &VehicleTelemetry) -> Option<String> {
    if !item::is_positional(it.command) {
        return None;
    }
    let (lat, lon) = if it.int { (it.x * 1e-7, it.y * 1e-7) } else { (it.x, it.y) };
    let (north, east) = telemetry.home.tangent_plane().to_local(lat, lon);
    let away_m = north.hypot(east);
    // Each text fits one STATUSTEXT (clients that do not join chunks see it whole).
    (away_m.is_finite() && away_m > HOME_ITEM_TOLERANCE_M)
        .then(|| format!("Item 0 replaced by home: cmd {} {:.0} m away", it.command, away_m))
}

/// What to do instead, told after [`lost_home_item`]'s warning.
const HOME_ITEM_ADVICE: &str = "Upload home as item 0 (MAVSDK: use mission_raw)";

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

fn mission_type_of(n: u8) -> MavMissionType {
    match n {
        1 => MavMissionType::MAV_MISSION_TYPE_FENCE,
        2 => MavMissionType::MAV_MISSION_TYPE_RALLY,
        255 => MavMissionType::MAV_MISSION_TYPE_ALL,
        _ => MavMissionType::MAV_MISSION_TYPE_MISSION,
    }
}

fn invalid_param(param: u8) -> MavMissionResult {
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
fn item_error_code(e: &ItemError) -> MavMissionResult {
    match e {
        ItemError::UnsupportedCommand(_) => MavMissionResult::MAV_MISSION_UNSUPPORTED,
        ItemError::UnsupportedFrame { .. } => MavMissionResult::MAV_MISSION_UNSUPPORTED_FRAME,
        ItemError::InvalidParam { param, .. } => invalid_param(*param),
    }
}

/// The MISSION_ACK code of a mission that failed validation; `sources` are the
/// items' MAV_CMD numbers.
fn mission_error_code(e: &MissionError, sources: &[u16]) -> MavMissionResult {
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
fn mav_cmd(command: u16) -> MavCmd {
    MavCmd::from_u16(command).unwrap_or(MavCmd::MAV_CMD_NAV_WAYPOINT)
}

/// The frame a download names for an uploaded one: GLOBAL_INT as GLOBAL and
/// GLOBAL_RELATIVE_ALT_INT as GLOBAL_RELATIVE_ALT, as ArduPlane returns them (the
/// `_INT` only said how x and y were sent).
fn non_int_twin(f: u8) -> u8 {
    match f {
        frame::GLOBAL_INT => frame::GLOBAL,
        frame::GLOBAL_RELATIVE_ALT_INT => frame::GLOBAL_RELATIVE_ALT,
        frame::GLOBAL_TERRAIN_ALT_INT => frame::GLOBAL_TERRAIN_ALT,
        other => other,
    }
}

/// An f64 as f32, finite or NaN (never infinite on the wire).
fn f32_of(x: f64) -> f32 {
    let y = x as f32;
    if y.is_infinite() {
        f32::NAN
    } else {
        y
    }
}

/// A parameter in an integer field: degE7 for positions, else the rounded value (NaN
/// and out-of-range values as 0, the integer fields have no NaN).
fn int_field(v: f64, positional: bool) -> i32 {
    let v = if positional { v * 1e7 } else { v };
    if v.is_finite() && v.abs() <= f64::from(i32::MAX) {
        v.round() as i32
    } else {
        0
    }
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

    /// A guided fly-to item: NAV_WAYPOINT to the point, in GUIDED only (as ArduPlane,
    /// which answers MISSION_ERROR in other modes); not stored in the mission.
    fn guided(key: PeerKey, it: &RawMissionItem, view: &VehicleView, out: &mut Vec<Effect>) {
        let refuse = |code, text: String, out: &mut Vec<Effect>| {
            Self::warn(key, text, out);
            Self::ack(key, code, MavMissionType::MAV_MISSION_TYPE_MISSION, out);
        };
        if it.command != cmd::NAV_WAYPOINT {
            let text = format!("Guided item refused: command {} is not NAV_WAYPOINT", it.command);
            return refuse(MavMissionResult::MAV_MISSION_UNSUPPORTED, text, out);
        }
        let e7 = |v: f64| {
            let raw = if it.int { v } else { (v * 1e7).round() };
            (raw.is_finite() && raw.abs() <= f64::from(i32::MAX)).then_some(raw as i32)
        };
        let (Some(lat), Some(lon)) = (e7(it.x), e7(it.y)) else {
            return refuse(MavMissionResult::MAV_MISSION_INVALID_PARAM5_X, "Guided item refused: no such point".into(), out);
        };
        match crate::translate::fly_to(lat, lon, it.z, it.frame, None, false, view.telemetry) {
            crate::translate::Action::Vehicle(command) => out.push(Effect::Submit { key, op: MissionOp::Guided, command }),
            crate::translate::Action::Reply(_, reason) => {
                let text = format!("Guided item refused: {}", reason.unwrap_or_default());
                refuse(MavMissionResult::MAV_MISSION_UNSUPPORTED_FRAME, text, out)
            }
            _ => refuse(MavMissionResult::MAV_MISSION_ERROR, "Guided item refused".into(), out),
        }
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

    /// MISSION_COUNT: starts (or restarts) an upload.
    pub(crate) fn on_count(&mut self, key: PeerKey, m: &MISSION_COUNT_DATA, now: Instant, out: &mut Vec<Effect>) {
        let mission = m.mission_type == MavMissionType::MAV_MISSION_TYPE_MISSION;
        if !mission && !geofence::is_geofence_type(m.mission_type) {
            return Self::unsupported_type(key, m.mission_type, out);
        }
        self.done.remove(&key);
        // Fence and rally items have no home item.
        let first_seq = if mission { self.first_seq } else { 0 };
        let items = usize::from(m.count.saturating_sub(first_seq));
        if items > MAX_ITEMS {
            self.uploads.remove(&key);
            Self::warn(key, format!("Mission refused: {items} items, at most {MAX_ITEMS}"), out);
            return Self::ack(key, MavMissionResult::MAV_MISSION_NO_SPACE, m.mission_type, out);
        }
        // One upload per source address: a new one from the same socket (any system
        // or component id) replaces its stalled one, so one socket cannot hold every
        // slot. One the vehicle is deciding is left to finish.
        self.uploads.retain(|k, up| k.0 != key.0 || up.waiting_vehicle);
        if self.uploads.keys().any(|k| k.0 == key.0) {
            Self::warn(key, "Mission refused: an upload from this address is being decided".into(), out);
            return Self::ack(key, MavMissionResult::MAV_MISSION_DENIED, m.mission_type, out);
        }
        if self.uploads.len() >= MAX_UPLOADS {
            Self::warn(key, "Mission refused: too many uploads at once".into(), out);
            return Self::ack(key, MavMissionResult::MAV_MISSION_DENIED, m.mission_type, out);
        }
        let id = self.next_id;
        self.next_id = self.next_id.wrapping_add(1);
        let mut up = Upload {
            id,
            mission_type: m.mission_type,
            count: m.count,
            next: 0,
            items: Vec::with_capacity(items),
            sources: Vec::with_capacity(items),
            int_requests: !self.ardupilot,
            last_request: now,
            retries: 0,
            waiting_vehicle: false,
            lost_item: None,
            raws: Vec::with_capacity(items),
            sent: None,
        };
        if items == 0 {
            // An empty list (or home alone) is a clear, answered by the vehicle.
            up.waiting_vehicle = true;
            let command = geofence::clear_command(m.mission_type).unwrap_or(VehicleCommand::ClearMission);
            self.uploads.insert(key, up);
            out.push(Effect::Submit { key, op: MissionOp::Upload { id }, command });
            return;
        }
        Self::request(key, &up, out);
        self.uploads.insert(key, up);
    }

    /// MISSION_ITEM / MISSION_ITEM_INT during an upload.
    pub(crate) fn on_item(&mut self, key: PeerKey, it: &RawMissionItem, view: &VehicleView, now: Instant, out: &mut Vec<Effect>) {
        if it.current == GUIDED_CURRENT {
            return Self::guided(key, it, view, out);
        }
        let item_type = mission_type_of(it.mission_type);
        if item_type != MavMissionType::MAV_MISSION_TYPE_MISSION && !geofence::is_geofence_type(item_type) {
            return Self::unsupported_type(key, item_type, out);
        }
        let Some(up) = self.uploads.get_mut(&key).filter(|u| u.mission_type == item_type) else {
            match self.done.get(&key) {
                Some(d) if d.last_seq == it.seq && d.mission_type == item_type && now.duration_since(d.at) < DONE_MEMORY => {
                    let result = d.result;
                    Self::ack(key, result, item_type, out);
                }
                _ => Self::ack(key, MavMissionResult::MAV_MISSION_ERROR, item_type, out),
            }
            return;
        };
        if up.waiting_vehicle || it.seq < up.next {
            // A retransmission (the vehicle is deciding, or the answer to a resent
            // request already arrived): the protocol drops it.
            return;
        }
        if it.seq > up.next {
            let text = format!("Mission rejected: item {} sent, item {} expected", it.seq, up.next);
            return self.finish_upload(key, MavMissionResult::MAV_MISSION_INVALID_SEQUENCE, Some(text), now, out);
        }
        if !it.int && !self.ardupilot {
            up.int_requests = false;
        }
        up.next += 1;
        up.last_request = now;
        up.retries = 0;
        if item_type != MavMissionType::MAV_MISSION_TYPE_MISSION {
            // Fence and rally items are checked whole once all are in.
            up.raws.push(raw_item(it));
            if up.next < up.count {
                return Self::request(key, up, out);
            }
            return match geofence::command_of(item_type, &up.raws) {
                Ok(command) => {
                    up.waiting_vehicle = true;
                    out.push(Effect::Submit { key, op: MissionOp::Upload { id: up.id }, command });
                }
                Err((code, text)) => self.finish_upload(key, code, Some(text), now, out),
            };
        }
        if it.seq == 0 && self.first_seq == 1 {
            up.lost_item = lost_home_item(it, view.telemetry);
        }
        if it.seq >= self.first_seq {
            let raw = raw_item(it);
            let ctx = ItemContext {
                home_altitude_m: Some(view.telemetry.home.altitude_amsl_m),
                morph_servo_channel: view.params.read(names::MORPH_SERVO_CH),
                cruise_airspeed_mps: view.params.read(names::AIRSPEED_CRUISE),
                first_seq: self.first_seq,
            };
            match item::from_raw(&raw, &ctx) {
                Ok(c) => {
                    up.items.push(c);
                    up.sources.push(it.command);
                    up.raws.push(raw);
                }
                Err(e) => {
                    let text = format!("Mission rejected: item {}: {e}", it.seq);
                    return self.finish_upload(key, item_error_code(&e), Some(text), now, out);
                }
            }
        }
        if up.next < up.count {
            return Self::request(key, up, out);
        }
        let mission = Mission { items: std::mem::take(&mut up.items) };
        let limits = view.params.setpoint_limits(view.telemetry.altitude_range_m).mission_limits();
        if let Err(e) = mission.validate(&limits) {
            let code = mission_error_code(&e, &up.sources);
            let text = format!("Mission rejected: {}", e.numbered_from(usize::from(self.first_seq)));
            return self.finish_upload(key, code, Some(text), now, out);
        }
        up.waiting_vehicle = true;
        up.sent = Some(mission.clone());
        let op = MissionOp::Upload { id: up.id };
        out.push(Effect::Submit { key, op, command: VehicleCommand::SetMission(mission) });
    }

    /// The vehicle's answer to a request made by this service.
    pub(crate) fn on_outcome(&mut self, key: PeerKey, op: MissionOp, result: MavResult, now: Instant, out: &mut Vec<Effect>) {
        let code = match result {
            MavResult::MAV_RESULT_ACCEPTED => MavMissionResult::MAV_MISSION_ACCEPTED,
            MavResult::MAV_RESULT_DENIED | MavResult::MAV_RESULT_TEMPORARILY_REJECTED => MavMissionResult::MAV_MISSION_DENIED,
            MavResult::MAV_RESULT_UNSUPPORTED => MavMissionResult::MAV_MISSION_UNSUPPORTED,
            _ => MavMissionResult::MAV_MISSION_ERROR,
        };
        match op {
            MissionOp::Upload { id } => {
                let Some(up) = self.uploads.get_mut(&key).filter(|u| u.id == id) else {
                    // The peer restarted its upload meanwhile: this answer is for nobody.
                    return;
                };
                if geofence::is_geofence_type(up.mission_type) {
                    let accepted = code == MavMissionResult::MAV_MISSION_ACCEPTED;
                    let text = if accepted { self.stored.keep(up.mission_type, std::mem::take(&mut up.raws)) } else { None };
                    return self.finish_upload(key, code, text, now, out);
                }
                let accepted = code == MavMissionResult::MAV_MISSION_ACCEPTED;
                if let Some(mission) = up.sent.take().filter(|_| accepted) {
                    self.as_uploaded = Some((mission, std::mem::take(&mut up.raws)));
                }
                if let Some(lost) = up.lost_item.take().filter(|_| accepted) {
                    // News of the mission as stored, like its arrival: for every operator.
                    out.push(Effect::Text { to: None, severity: MavSeverity::MAV_SEVERITY_WARNING, text: lost });
                    let advice = HOME_ITEM_ADVICE.into();
                    out.push(Effect::Text { to: None, severity: MavSeverity::MAV_SEVERITY_INFO, text: advice });
                }
                let text = accepted.then(|| "Flight plan received".to_owned());
                self.finish_upload(key, code, text, now, out);
            }
            MissionOp::Clear { mission_type } => {
                if code == MavMissionResult::MAV_MISSION_ACCEPTED {
                    self.stored.clear(mission_type);
                }
                Self::ack(key, code, mission_type, out)
            }
            MissionOp::ClearPart { mission_type } => {
                if code == MavMissionResult::MAV_MISSION_ACCEPTED {
                    self.stored.clear(mission_type);
                }
            }
            // Success shows in MISSION_CURRENT; a refusal's reason is already told.
            MissionOp::SetCurrent => {}
            MissionOp::Guided => Self::ack(key, code, MavMissionType::MAV_MISSION_TYPE_MISSION, out),
        }
    }

    /// MISSION_ACK from a peer: a refusal cancels its upload (no answer is owed); an
    /// acceptance ends a download, which keeps no state.
    pub(crate) fn on_ack(&mut self, key: PeerKey, m: &MISSION_ACK_DATA) {
        if m.mavtype != MavMissionResult::MAV_MISSION_ACCEPTED && self.uploads.get(&key).is_some_and(|u| !u.waiting_vehicle) {
            self.uploads.remove(&key);
        }
    }

    /// MISSION_REQUEST_LIST: the count, home included under ArduPilot.
    pub(crate) fn on_request_list(
        &mut self,
        key: PeerKey,
        mission_type: MavMissionType,
        view: &VehicleView,
        out: &mut Vec<Effect>,
    ) {
        let count = if geofence::is_geofence_type(mission_type) {
            u16::try_from(self.stored.items(mission_type).len()).unwrap_or(u16::MAX)
        } else if mission_type == MavMissionType::MAV_MISSION_TYPE_MISSION {
            u16::try_from(view.mission.items.len()).unwrap_or(u16::MAX).saturating_add(self.first_seq)
        } else {
            return Self::unsupported_type(key, mission_type, out);
        };
        let msg = MavMessage::MISSION_COUNT(MISSION_COUNT_DATA {
            count,
            target_system: key.1,
            target_component: key.2,
            mission_type,
            opaque_id: 0,
        });
        out.push(Effect::Reply { to: key.0, msg });
    }

    /// MISSION_REQUEST_INT (`int`) or MISSION_REQUEST: one item of the loaded mission.
    pub(crate) fn on_request(
        &mut self,
        key: PeerKey,
        seq: u16,
        mission_type: MavMissionType,
        int: bool,
        view: &VehicleView,
        out: &mut Vec<Effect>,
    ) {
        let geofence = geofence::is_geofence_type(mission_type);
        if !geofence && mission_type != MavMissionType::MAV_MISSION_TYPE_MISSION {
            return Self::unsupported_type(key, mission_type, out);
        }
        let t = view.telemetry;
        let raw = if geofence {
            match self.stored.items(mission_type).get(usize::from(seq)) {
                Some(raw) => RawItem { frame: non_int_twin(raw.frame), ..*raw },
                None => return Self::ack(key, MavMissionResult::MAV_MISSION_INVALID_SEQUENCE, mission_type, out),
            }
        } else if seq < self.first_seq {
            let h = t.home;
            RawItem {
                command: cmd::NAV_WAYPOINT,
                frame: frame::GLOBAL,
                params: [0.0, 0.0, 0.0, 0.0, h.lat_deg, h.lon_deg, h.altitude_amsl_m],
            }
        } else {
            let i = usize::from(seq - self.first_seq);
            let uploaded = self.as_uploaded.as_ref().filter(|(m, _)| m == view.mission).and_then(|(_, raws)| raws.get(i));
            match (uploaded, view.mission.items.get(i)) {
                // As uploaded, the _INT frames as their twins (as ArduPlane returns them).
                (Some(raw), Some(_)) => RawItem { frame: non_int_twin(raw.frame), ..*raw },
                (None, Some(c)) => item::to_raw(c, self.first_seq),
                (_, None) => {
                    return Self::ack(key, MavMissionResult::MAV_MISSION_INVALID_SEQUENCE, mission_type, out);
                }
            }
        };
        let current =
            u8::from(!geofence && !view.mission.items.is_empty() && seq == t.mission_seq.saturating_add(self.first_seq));
        let positional = item::carries_location(raw.command) || (!geofence && seq < self.first_seq);
        let p = raw.params;
        // A frame number outside the dialect (accepted on an item that ignores its frame) as MISSION.
        let frame = MavFrame::from_u8(raw.frame).unwrap_or(MavFrame::MAV_FRAME_MISSION);
        let (target_system, target_component, command) = (key.1, key.2, mav_cmd(raw.command));
        let msg = if int {
            MavMessage::MISSION_ITEM_INT(MISSION_ITEM_INT_DATA {
                param1: f32_of(p[0]),
                param2: f32_of(p[1]),
                param3: f32_of(p[2]),
                param4: f32_of(p[3]),
                x: int_field(p[4], positional),
                y: int_field(p[5], positional),
                z: f32_of(p[6]),
                seq,
                command,
                target_system,
                target_component,
                frame,
                current,
                autocontinue: 1,
                mission_type,
            })
        } else {
            MavMessage::MISSION_ITEM(MISSION_ITEM_DATA {
                param1: f32_of(p[0]),
                param2: f32_of(p[1]),
                param3: f32_of(p[2]),
                param4: f32_of(p[3]),
                x: f32_of(p[4]),
                y: f32_of(p[5]),
                z: f32_of(p[6]),
                seq,
                command,
                target_system,
                target_component,
                frame,
                current,
                autocontinue: 1,
                mission_type,
            })
        };
        out.push(Effect::Reply { to: key.0, msg });
    }

    /// MISSION_CLEAR_ALL.
    pub(crate) fn on_clear_all(&mut self, key: PeerKey, mission_type: MavMissionType, out: &mut Vec<Effect>) {
        match mission_type {
            MavMissionType::MAV_MISSION_TYPE_MISSION => {
                let op = MissionOp::Clear { mission_type };
                out.push(Effect::Submit { key, op, command: VehicleCommand::ClearMission });
            }
            MavMissionType::MAV_MISSION_TYPE_ALL => {
                for part in geofence::TYPES {
                    if let Some(command) = geofence::clear_command(part) {
                        out.push(Effect::Submit { key, op: MissionOp::ClearPart { mission_type: part }, command });
                    }
                }
                let op = MissionOp::Clear { mission_type };
                out.push(Effect::Submit { key, op, command: VehicleCommand::ClearMission });
            }
            other => match geofence::clear_command(other) {
                Some(command) => out.push(Effect::Submit { key, op: MissionOp::Clear { mission_type }, command }),
                None => Self::unsupported_type(key, other, out),
            },
        }
    }

    /// The command that makes link item `seq` current, or why there is none (named in
    /// link numbering, which the vehicle does not know).
    pub(crate) fn set_current_command(&self, seq: u16, view: &VehicleView) -> Result<VehicleCommand, String> {
        let len = view.mission.items.len();
        let n = self.mission_seq(seq);
        if usize::from(n) >= len {
            return Err(format!("Mission item {seq} does not exist ({len} items)"));
        }
        Ok(VehicleCommand::SetCurrentItem(n))
    }

    /// MISSION_SET_CURRENT (link numbering): success shows in MISSION_CURRENT, failure
    /// in a STATUSTEXT, as the specification asks.
    pub(crate) fn on_set_current(&mut self, key: PeerKey, seq: u16, view: &VehicleView, out: &mut Vec<Effect>) {
        match self.set_current_command(seq, view) {
            Ok(command) => out.push(Effect::Submit { key, op: MissionOp::SetCurrent, command }),
            Err(reason) => Self::warn(key, reason, out),
        }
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
mod tests {
    use super::*;
    use interface::Home;

    const KEY: PeerKey = (SocketAddr::V4(std::net::SocketAddrV4::new(std::net::Ipv4Addr::LOCALHOST, 14550)), 255, 190);

    fn item(seq: u16, command: u16, frame: u8, params: [f32; 4], x: f64, y: f64, z: f32) -> RawMissionItem {
        RawMissionItem {
            seq,
            command,
            frame,
            params,
            x,
            y,
            z,
            int: false,
            target_system: 1,
            target_component: 1,
            current: 0,
            autocontinue: 1,
            mission_type: 0,
        }
    }

    fn wp(seq: u16, alt: f32) -> RawMissionItem {
        item(seq, cmd::NAV_WAYPOINT, frame::GLOBAL, [0.0, 50.0, 0.0, f32::NAN], 47.4, 8.55, alt)
    }

    fn count(n: u16) -> MISSION_COUNT_DATA {
        MISSION_COUNT_DATA { count: n, target_system: 1, target_component: 1, ..MISSION_COUNT_DATA::DEFAULT }
    }

    /// Uploads home, a waypoint and `it` (as MISSION_ITEM_INT when `it.int`), then
    /// downloads `it` with MISSION_REQUEST_INT and MISSION_REQUEST.
    fn round_trip(it: RawMissionItem) -> (MISSION_ITEM_INT_DATA, MISSION_ITEM_DATA) {
        let mut f = Fixture::new();
        let mut s = MissionService::new(Identity::ArdupilotPlane);
        let (mut out, now) = (Vec::new(), Instant::now());
        s.on_count(KEY, &count(3), now, &mut out);
        for i in [wp(0, 5000.0), wp(1, 5000.0), it] {
            out.clear();
            s.on_item(KEY, &i, &f.view(), now, &mut out);
        }
        let Some(Effect::Submit { op, command: VehicleCommand::SetMission(m), .. }) = out.pop() else {
            panic!("{it:?} refused: {out:?}");
        };
        s.on_outcome(KEY, op, MavResult::MAV_RESULT_ACCEPTED, now, &mut out);
        f.mission = m;
        out.clear();
        s.on_request(KEY, 2, MavMissionType::MAV_MISSION_TYPE_MISSION, true, &f.view(), &mut out);
        s.on_request(KEY, 2, MavMissionType::MAV_MISSION_TYPE_MISSION, false, &f.view(), &mut out);
        match &out[..] {
            [Effect::Reply { msg: MavMessage::MISSION_ITEM_INT(a), .. }, Effect::Reply { msg: MavMessage::MISSION_ITEM(b), .. }] => {
                (a.clone(), b.clone())
            }
            other => panic!("{it:?}: {other:?}"),
        }
    }

    #[test]
    fn every_stored_command_and_frame_comes_back_on_both_requests() {
        let (lat, lon) = (47.401_234_5, 8.551_234_5);
        let nan = f32::NAN;
        let home_m = Home::default().altitude_amsl_m as f32;
        // (command, params 1-4, altitude in a GLOBAL frame): a valid item of each command.
        let mut cases: Vec<(u16, [f32; 4], f32)> = vec![
            (cmd::NAV_WAYPOINT, [0.0, 50.0, 0.0, nan], 5000.0),
            (cmd::NAV_LOITER_UNLIM, [0.0, 0.0, 300.0, 0.0], 5000.0),
            (cmd::NAV_LOITER_TURNS, [2.0, 0.0, 300.0, 0.0], 5000.0),
            (cmd::NAV_LOITER_TIME, [30.0, 0.0, -300.0, 0.0], 5000.0),
            (cmd::NAV_RETURN_TO_LAUNCH, [nan; 4], 0.0),
            (cmd::NAV_LAND, [0.0, 0.0, 0.0, nan], 500.0),
            (cmd::NAV_TAKEOFF, [12.0, 0.0, 0.0, nan], 5000.0),
            (cmd::CONDITION_DELAY, [5.0, 0.0, 0.0, 0.0], 0.0),
            (cmd::DO_JUMP, [1.0, 3.0, 0.0, 0.0], 0.0),
            (cmd::DO_CHANGE_SPEED, [0.0, 45.0, -1.0, 0.0], 0.0),
            (cmd::DO_SET_SERVO, [9.0, 1500.0, 0.0, 0.0], 0.0),
            (cmd::DO_CHANGE_ALTITUDE, [5100.0, 0.0, 0.0, 0.0], 0.0),
            (cmd::DO_SET_ACTUATOR, [0.5, nan, nan, nan], 0.0),
            (cmd::DO_LAND_START, [0.0; 4], 0.0),
        ];
        cases.extend(item::PAYLOAD_COMMANDS.map(|(c, _)| (c, [1.0, 2.0, 3.0, 4.0], 100.0)));
        for (command, params, z_global) in cases {
            let has_altitude = item::is_positional(command) || command == cmd::NAV_TAKEOFF;
            let frames = if has_altitude {
                [frame::GLOBAL, frame::GLOBAL_INT, frame::GLOBAL_RELATIVE_ALT, frame::GLOBAL_RELATIVE_ALT_INT]
            } else {
                [frame::MISSION, frame::GLOBAL, frame::GLOBAL_RELATIVE_ALT, frame::GLOBAL_RELATIVE_ALT_INT]
            };
            let located = item::carries_location(command);
            let (x, y): (f64, f64) = if located { (lat, lon) } else { (0.0, 0.0) };
            for fr in frames {
                let relative = matches!(fr, frame::GLOBAL_RELATIVE_ALT | frame::GLOBAL_RELATIVE_ALT_INT);
                let z = if relative && has_altitude { z_global - home_m } else { z_global };
                for int in [false, true] {
                    let scale = if int && located { 1e7 } else { 1.0 };
                    let mut it = item(2, command, fr, params, (x * scale).round(), (y * scale).round(), z);
                    if !int {
                        (it.x, it.y) = (x, y);
                    }
                    it.int = int;
                    let (a, b) = round_trip(it);
                    let name = format!("cmd {command} frame {fr} int {int}");
                    assert_eq!((a.command as u16, b.command as u16), (command, command), "{name}");
                    let twin = non_int_twin(fr);
                    assert_eq!((a.frame as u8, b.frame as u8), (twin, twin), "{name}");
                    let sent = params.into_iter().chain([z]);
                    for (got, want) in [a.param1, a.param2, a.param3, a.param4, a.z].into_iter().zip(sent) {
                        assert!(got == want || got.is_nan() && want.is_nan(), "{name}: {got} != {want}");
                    }
                    let float_params = [b.param1, b.param2, b.param3, b.param4, b.z].map(f32::to_bits);
                    assert_eq!(float_params, [a.param1, a.param2, a.param3, a.param4, a.z].map(f32::to_bits), "{name}");
                    let int_xy = ((x * 1e7).round() as i32, (y * 1e7).round() as i32);
                    assert_eq!((a.x, a.y), if located { int_xy } else { (0, 0) }, "{name}");
                    let close = (f64::from(b.x) - x).abs() < 1e-5 && (f64::from(b.y) - y).abs() < 1e-5;
                    assert!(close, "{name}: {} {}", b.x, b.y);
                }
            }
        }
    }

    fn acks(out: &[Effect]) -> Vec<MavMissionResult> {
        out.iter()
            .filter_map(|e| match e {
                Effect::Reply { msg: MavMessage::MISSION_ACK(a), .. } => Some(a.mavtype),
                _ => None,
            })
            .collect()
    }

    struct Fixture {
        t: VehicleTelemetry,
        params: ParamTable,
        mission: Mission,
    }

    impl Fixture {
        fn new() -> Self {
            Fixture {
                t: VehicleTelemetry::level_at(5000.0, 40.0, Home::default()),
                params: ParamTable::with_defaults(),
                mission: Mission::default(),
            }
        }
        fn view(&self) -> VehicleView<'_> {
            VehicleView { telemetry: &self.t, params: &self.params, mission: &self.mission }
        }
    }

    #[test]
    fn ardupilot_upload_skips_home_and_submits_once() {
        let f = Fixture::new();
        let mut s = MissionService::new(Identity::ArdupilotPlane);
        let mut out = Vec::new();
        let now = Instant::now();
        s.on_count(KEY, &count(3), now, &mut out);
        assert!(matches!(&out[0], Effect::Reply { msg: MavMessage::MISSION_REQUEST(r), .. } if r.seq == 0));
        for seq in 0..3 {
            out.clear();
            s.on_item(KEY, &wp(seq, 5000.0), &f.view(), now, &mut out);
        }
        let Some(Effect::Submit { op, command: VehicleCommand::SetMission(m), .. }) = out.pop() else {
            panic!("no submit: {out:?}");
        };
        assert_eq!(m.items.len(), 2);
        // A retransmitted last item while the vehicle decides is dropped.
        s.on_item(KEY, &wp(2, 5000.0), &f.view(), now, &mut out);
        assert!(out.is_empty());
        s.on_outcome(KEY, op, MavResult::MAV_RESULT_ACCEPTED, now, &mut out);
        assert_eq!(acks(&out), [MavMissionResult::MAV_MISSION_ACCEPTED]);
        // After the end, the same last item gets the same answer.
        out.clear();
        s.on_item(KEY, &wp(2, 5000.0), &f.view(), now, &mut out);
        assert_eq!(acks(&out), [MavMissionResult::MAV_MISSION_ACCEPTED]);
    }

    #[test]
    fn refusals_carry_the_matching_code() {
        let f = Fixture::new();
        let now = Instant::now();
        let cases: [(RawMissionItem, MavMissionResult); 5] = [
            (wp(1, 35_000.0), MavMissionResult::MAV_MISSION_INVALID_PARAM7),
            (item(1, 31, 0, [0.0; 4], 47.4, 8.5, 0.0), MavMissionResult::MAV_MISSION_UNSUPPORTED),
            (item(1, 16, 1, [0.0; 4], 47.4, 8.5, 0.0), MavMissionResult::MAV_MISSION_UNSUPPORTED_FRAME),
            (item(1, 16, 0, [0.0; 4], f64::NAN, 8.5, 5000.0), MavMissionResult::MAV_MISSION_INVALID_PARAM5_X),
            (wp(2, 5000.0), MavMissionResult::MAV_MISSION_INVALID_SEQUENCE),
        ];
        for (bad, code) in cases {
            let mut s = MissionService::new(Identity::Generic);
            let mut out = Vec::new();
            s.on_count(KEY, &count(3), now, &mut out);
            assert!(matches!(&out[0], Effect::Reply { msg: MavMessage::MISSION_REQUEST_INT(_), .. }));
            s.on_item(KEY, &wp(0, 5000.0), &f.view(), now, &mut out);
            out.clear();
            s.on_item(KEY, &bad, &f.view(), now, &mut out);
            if !acks(&out).is_empty() {
                assert_eq!(acks(&out), [code], "{bad:?}");
            } else {
                // Errors found by validation come at the end of the upload.
                out.clear();
                s.on_item(KEY, &wp(2, 5000.0), &f.view(), now, &mut out);
                assert_eq!(acks(&out), [code], "{bad:?}");
            }
            assert!(
                matches!(out[0], Effect::Text { to: Some(to), .. } if to == KEY.0),
                "a STATUSTEXT to the requester names the item first"
            );
            assert!(s.uploads.is_empty());
        }
        let mut s = MissionService::new(Identity::Generic);
        let mut out = Vec::new();
        s.on_count(KEY, &count(1001), now, &mut out);
        assert_eq!(acks(&out), [MavMissionResult::MAV_MISSION_NO_SPACE]);
        let other = MISSION_COUNT_DATA { mission_type: MavMissionType::MAV_MISSION_TYPE_ALL, ..count(2) };
        out.clear();
        s.on_count(KEY, &other, now, &mut out);
        assert_eq!(acks(&out), [MavMissionResult::MAV_MISSION_UNSUPPORTED]);
    }

    #[test]
    fn fence_upload_has_no_home_item_and_comes_back_as_sent() {
        let f = Fixture::new();
        let mut s = MissionService::new(Identity::ArdupilotPlane);
        let mut out = Vec::new();
        let now = Instant::now();
        let fence = MavMissionType::MAV_MISSION_TYPE_FENCE;
        s.on_count(KEY, &MISSION_COUNT_DATA { mission_type: fence, ..count(3) }, now, &mut out);
        assert!(
            matches!(&out[0], Effect::Reply { msg: MavMessage::MISSION_REQUEST(r), .. } if r.seq == 0 && r.mission_type == fence)
        );
        let corners = [(47.40, 8.54), (47.40, 8.56), (47.39, 8.55)];
        for (seq, (lat, lon)) in corners.into_iter().enumerate() {
            out.clear();
            let mut it = item(
                seq as u16,
                cmd::NAV_FENCE_POLYGON_VERTEX_INCLUSION,
                frame::GLOBAL_INT,
                [3.0, 0.0, 0.0, 0.0],
                lat * 1e7,
                lon * 1e7,
                0.0,
            );
            it.int = true;
            it.mission_type = 1;
            s.on_item(KEY, &it, &f.view(), now, &mut out);
        }
        let Some(Effect::Submit { op, command: VehicleCommand::SetFence(zones), .. }) = out.pop() else { panic!("{out:?}") };
        assert_eq!(zones.zones.len(), 1);
        s.on_outcome(KEY, op, MavResult::MAV_RESULT_ACCEPTED, now, &mut out);
        assert!(matches!(out.last(), Some(Effect::Reply { msg: MavMessage::MISSION_ACK(a), .. })
            if a.mavtype == MavMissionResult::MAV_MISSION_ACCEPTED && a.mission_type == fence));
        out.clear();
        s.on_request(KEY, 2, fence, true, &f.view(), &mut out);
        let Effect::Reply { msg: MavMessage::MISSION_ITEM_INT(back), .. } = &out[0] else { panic!("{out:?}") };
        assert_eq!((back.x, back.y, back.frame, back.param1), (473_900_000, 85_500_000, MavFrame::MAV_FRAME_GLOBAL, 3.0));
        assert_eq!((back.command, back.mission_type), (MavCmd::MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION, fence));
        out.clear();
        s.on_request(KEY, 0, MavMissionType::MAV_MISSION_TYPE_RALLY, true, &f.view(), &mut out);
        assert_eq!(acks(&out), [MavMissionResult::MAV_MISSION_INVALID_SEQUENCE], "no rally points");
    }

    #[test]
    fn silent_peer_is_re_requested_then_cancelled() {
        let mut s = MissionService::new(Identity::Generic);
        let mut out = Vec::new();
        let t0 = Instant::now();
        s.on_count(KEY, &count(2), t0, &mut out);
        out.clear();
        for k in 1..=u32::from(MAX_RETRIES) {
            s.poll(t0 + ITEM_TIMEOUT * k, &mut out);
        }
        assert_eq!(out.len(), usize::from(MAX_RETRIES));
        out.clear();
        s.poll(t0 + ITEM_TIMEOUT * (u32::from(MAX_RETRIES) + 1), &mut out);
        assert_eq!(acks(&out), [MavMissionResult::MAV_MISSION_OPERATION_CANCELLED]);
        assert!(s.uploads.is_empty());
    }

    #[test]
    fn download_starts_with_home_under_ardupilot() {
        let mut f = Fixture::new();
        f.mission.items.push(MissionCommand::SetMorph { xi: 1.0 });
        let mut s = MissionService::new(Identity::ArdupilotPlane);
        let mut out = Vec::new();
        s.on_request_list(KEY, MavMissionType::MAV_MISSION_TYPE_MISSION, &f.view(), &mut out);
        assert!(matches!(&out[0], Effect::Reply { msg: MavMessage::MISSION_COUNT(c), .. } if c.count == 2));
        out.clear();
        s.on_request(KEY, 0, MavMissionType::MAV_MISSION_TYPE_MISSION, true, &f.view(), &mut out);
        let Effect::Reply { msg: MavMessage::MISSION_ITEM_INT(home), .. } = &out[0] else { panic!("{out:?}") };
        assert_eq!((home.x, home.z), (473_977_420, 488.0));
        out.clear();
        s.on_request(KEY, 1, MavMissionType::MAV_MISSION_TYPE_MISSION, false, &f.view(), &mut out);
        let Effect::Reply { msg: MavMessage::MISSION_ITEM(m), .. } = &out[0] else { panic!("{out:?}") };
        assert_eq!((m.command, m.param1, m.current), (MavCmd::MAV_CMD_DO_SET_ACTUATOR, 1.0, 1));
        out.clear();
        s.on_request(KEY, 2, MavMissionType::MAV_MISSION_TYPE_MISSION, false, &f.view(), &mut out);
        assert_eq!(acks(&out), [MavMissionResult::MAV_MISSION_INVALID_SEQUENCE]);
    }
    #[test]
    fn one_socket_under_many_system_ids_holds_one_upload_and_the_real_gcs_gets_in() {
        let mut s = MissionService::new(Identity::ArdupilotPlane);
        let mut out = Vec::new();
        let now = Instant::now();
        let attacker = SocketAddr::from(([127, 0, 0, 1], 40000));
        for sysid in 1..=2 * MAX_UPLOADS as u8 {
            s.on_count((attacker, sysid, 190), &count(3), now, &mut out);
        }
        assert_eq!(s.uploads.len(), 1, "each new one replaced the stalled one from the same address");
        out.clear();
        s.on_count(KEY, &count(3), now, &mut out);
        assert!(acks(&out).is_empty(), "{out:?}");
        assert!(matches!(&out[0], Effect::Reply { msg: MavMessage::MISSION_REQUEST(r), .. } if r.seq == 0));
    }
}
