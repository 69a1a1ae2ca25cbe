//! Uploads: MISSION_COUNT, the items the vehicle requests, the outcome, guided items.

use super::codes::*;
use super::*;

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

impl MissionService {
    /// A guided fly-to item: NAV_WAYPOINT to the point, in GUIDED only (as ArduPlane,
    /// which answers MISSION_ERROR in other modes); not stored in the mission.
    pub(super) fn guided(key: PeerKey, it: &RawMissionItem, view: &VehicleView, out: &mut Vec<Effect>) {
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
}
