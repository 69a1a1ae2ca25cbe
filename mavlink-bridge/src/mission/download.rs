//! Downloads, clearing and the current item.

use super::codes::*;
use super::*;

impl MissionService {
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
}
