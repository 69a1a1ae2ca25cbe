//! Receiving: datagrams to frames, signing checks, and each message's handler.

use super::*;

/// Setpoint messages the vehicle does not act on, each told once per peer with what
/// to send instead (the bit is the peer's record of having been told).
#[derive(Clone, Copy, Debug)]
pub(super) enum Ignored {
    LocalNed,
    AttitudeTarget,
    ActuatorControlTarget,
}

impl Ignored {
    fn bit(self) -> u8 {
        1 << self as u8
    }

    fn text(self) -> &'static str {
        match self {
            Ignored::LocalNed => {
                "SET_POSITION_TARGET_LOCAL_NED ignored: fly GUIDED with DO_REPOSITION or SET_POSITION_TARGET_GLOBAL_INT"
            }
            Ignored::AttitudeTarget => "SET_ATTITUDE_TARGET ignored: fly FBWA with RC_CHANNELS_OVERRIDE",
            Ignored::ActuatorControlTarget => "SET_ACTUATOR_CONTROL_TARGET ignored: morph with DO_SET_ACTUATOR",
        }
    }
}

impl Server<'_> {
    /// Tells peer `from`, once, that the vehicle ignores messages of kind `what`.
    fn tell_ignored(&mut self, from: SocketAddr, what: Ignored) {
        let Some(i) = self.peer_index(from) else { return };
        if self.peers[i].told_ignored & what.bit() != 0 {
            return;
        }
        self.peers[i].told_ignored |= what.bit();
        self.statustext_to(Some(from), MavSeverity::MAV_SEVERITY_WARNING, what.text());
    }

    pub(super) fn on_datagram(&mut self, data: &[u8], from: SocketAddr) {
        self.stats.rx_datagrams += 1;
        if data.len() > MAX_DATAGRAM {
            // The kernel cut it to our buffer: whatever it held is incomplete.
            self.stats.rx_bad_datagrams += 1;
            debug!(%from, "datagram longer than {MAX_DATAGRAM} bytes dropped");
            return;
        }
        let mut frames = std::mem::take(&mut self.frames);
        wire::frames(data, &mut frames);
        if frames.is_empty() {
            self.stats.rx_bad_datagrams += 1;
            debug!(%from, len = data.len(), "datagram without a valid MAVLink frame");
        } else {
            let mut touched = false;
            for frame in &frames {
                self.stats.rx_frames += 1;
                self.record(frame.bytes());
                if !self.authentic(frame) || !self.accepted_sender(frame) {
                    continue;
                }
                // Only an authentic frame makes its sender a peer (and gets it streams).
                if !touched {
                    self.touch_peer(from);
                    touched = true;
                }
                self.on_frame(frame, from);
            }
        }
        self.frames = frames;
    }

    /// Without a key every frame; with one, frames signed with it and new on their
    /// stream. Nothing unsigned is acted on, not even a heartbeat or a read request:
    /// ArduPilot accepts only RADIO_STATUS unsigned (radios do not sign), which the
    /// bridge does not handle, and a read (a parameter list, a mission download) would
    /// hand the vehicle's configuration to whoever asks and amplify one datagram into
    /// hundreds. Rejects are counted by reason.
    pub(super) fn authentic(&mut self, frame: &Frame) -> bool {
        let Some(signing) = &mut self.signing else {
            return true;
        };
        let verdict = signing.check(&frame.raw, signing::timestamp_now());
        match verdict {
            Verdict::Accepted => return true,
            Verdict::Unsigned => self.stats.rx_unsigned += 1,
            Verdict::BadSignature => self.stats.rx_bad_signature += 1,
            Verdict::Replay => self.stats.rx_replayed += 1,
        }
        debug!(id = frame.message_id, sysid = frame.header.system_id, ?verdict, "frame refused by signing");
        false
    }

    /// Whether a frame's sender is served at all. Our own system and component id is an
    /// echo (a router or a bouncer sending our frames back, signed or not): never a
    /// peer. With `SYSID_ENFORCE` 1 only the ground station `SYSID_MYGCS` names is
    /// heard, as ArduPilot's `accept_packet`.
    fn accepted_sender(&self, frame: &Frame) -> bool {
        let sysid = u8::try_from(frame.header.system_id).unwrap_or(u8::MAX);
        if sysid == self.config.system_id && frame.header.component_id == self.config.component_id {
            return false;
        }
        let enforce = self.vehicle.params.borrow().read(interface::names::SYSID_ENFORCE);
        enforce == 0.0 || self.is_my_gcs(sysid)
    }

    pub(super) fn for_us(&self, target_system: u8, target_component: u8) -> bool {
        (target_system == self.config.system_id || target_system == 0)
            && (target_component == self.config.component_id || target_component == 0)
    }

    pub(super) fn on_frame(&mut self, frame: &Frame, from: SocketAddr) {
        let sysid = u8::try_from(frame.header.system_id).unwrap_or(u8::MAX);
        let compid = frame.header.component_id;
        match frame.message_id {
            wire::COMMAND_LONG_ID => self.on_command(wire::decode_command_long(frame.payload()), from, sysid, compid),
            wire::COMMAND_INT_ID => self.on_command(wire::decode_command_int(frame.payload()), from, sysid, compid),
            wire::MISSION_ITEM_ID | wire::MISSION_ITEM_INT_ID => {
                let item = wire::decode_mission_item(frame.payload(), frame.message_id == wire::MISSION_ITEM_INT_ID);
                if self.for_us(item.target_system, item.target_component) {
                    let now = Instant::now();
                    self.with_missions(|m, view, out| m.on_item((from, sysid, compid), &item, view, now, out));
                }
            }
            _ => match frame.parse() {
                Ok(msg) => self.on_message(msg, from, sysid, compid),
                Err(e) => {
                    self.stats.rx_parse_errors += 1;
                    debug!(%from, id = frame.message_id, "undecodable payload: {e}");
                }
            },
        }
    }

    pub(super) fn on_message(&mut self, msg: MavMessage, from: SocketAddr, sysid: u8, compid: u8) {
        match msg {
            MavMessage::SET_MODE(m) => {
                // Target 0 is a broadcast, which ArduPilot's routing hands to itself too.
                if !self.for_us(m.target_system, 0) {
                    return;
                }
                let action = if m.base_mode.contains(MavModeFlag::MAV_MODE_FLAG_CUSTOM_MODE_ENABLED) {
                    translate::mode_action(m.custom_mode)
                } else {
                    Action::Reply(MavResult::MAV_RESULT_DENIED, Some("set mode: only custom modes are supported".into()))
                };
                self.stats.commands += 1;
                let key = (from, sysid, compid);
                let cmd_key = [u32::from(SET_MODE_MSG_ID), m.custom_mode, 0, 0, 0, 0, 0, 0, 0, 0];
                self.dispatch(action, Responder::Ack { to: from, sysid, compid, command: SET_MODE_MSG_ID, key, cmd_key }, from);
            }
            MavMessage::SET_POSITION_TARGET_GLOBAL_INT(m) => {
                if !self.for_us(m.target_system, m.target_component) {
                    return;
                }
                let t = *self.vehicle.telemetry.borrow();
                let action = translate::position_target(&m, &t);
                self.dispatch(action, Responder::Silent { to: from }, from);
            }
            MavMessage::SET_POSITION_TARGET_LOCAL_NED(m) if self.for_us(m.target_system, m.target_component) => {
                self.tell_ignored(from, Ignored::LocalNed);
            }
            MavMessage::SET_ATTITUDE_TARGET(m) if self.for_us(m.target_system, m.target_component) => {
                self.tell_ignored(from, Ignored::AttitudeTarget);
            }
            MavMessage::SET_ACTUATOR_CONTROL_TARGET(m) if self.for_us(m.target_system, m.target_component) => {
                self.tell_ignored(from, Ignored::ActuatorControlTarget);
            }
            MavMessage::SET_HOME_POSITION(m) if self.for_us(m.target_system, 0) => {
                let point = (f64::from(m.latitude) * 1e-7, f64::from(m.longitude) * 1e-7);
                self.dispatch(translate::set_home("SET_HOME_POSITION", Some(point)), Responder::Silent { to: from }, from);
            }
            // Sticks only from the ground station, as ArduPilot's `if (msg.sysid !=
            // sysid_my_gcs()) return;`: anyone else's would fly the aircraft.
            MavMessage::RC_CHANNELS_OVERRIDE(m) if self.for_us(m.target_system, m.target_component) && self.is_my_gcs(sysid) => {
                let raw =
                    [m.chan1_raw, m.chan2_raw, m.chan3_raw, m.chan4_raw, m.chan5_raw, m.chan6_raw, m.chan7_raw, m.chan8_raw];
                self.take_rc_override(RcOverride::from_raw(raw), from);
            }
            MavMessage::MANUAL_CONTROL(m) if m.target == self.config.system_id && self.is_my_gcs(sysid) => {
                self.take_rc_override(RcOverride::from_manual_control(m.x, m.y, m.z, m.r), from);
            }
            MavMessage::PARAM_REQUEST_LIST(m) if self.for_us(m.target_system, m.target_component) => {
                self.request_param_list(from);
            }
            MavMessage::PARAM_REQUEST_READ(m) => {
                if !self.for_us(m.target_system, m.target_component) {
                    return;
                }
                let index = if m.param_index >= 0 {
                    Some(m.param_index as usize)
                } else {
                    m.param_id.to_str().ok().and_then(|name| self.vehicle.params.borrow().index_of(name))
                };
                match index.and_then(|i| self.param_value(i)) {
                    Some(v) => self.send_to(from, &v),
                    None => debug!(%from, "PARAM_REQUEST_READ for an unknown parameter"),
                }
            }
            MavMessage::LOG_REQUEST_LIST(m) if self.for_us(m.target_system, m.target_component) => {
                self.log_list(from, m.start, m.end);
            }
            MavMessage::LOG_REQUEST_DATA(m) if self.for_us(m.target_system, m.target_component) => {
                self.log_data(from, m.id, m.ofs, m.count);
            }
            MavMessage::LOG_REQUEST_END(m) if self.for_us(m.target_system, m.target_component) => {
                if let Some(i) = self.peer_index(from) {
                    self.peers[i].log_send = None;
                }
            }
            MavMessage::LOG_ERASE(m) if self.for_us(m.target_system, m.target_component) => self.log_erase(),
            MavMessage::PARAM_SET(m) => {
                if !self.for_us(m.target_system, m.target_component) {
                    return;
                }
                let name = m.param_id.to_str().unwrap_or("");
                let index = self.vehicle.params.borrow().lookup(name);
                match index {
                    Ok(index) => {
                        let command = VehicleCommand::SetParam { index, value: f64::from(m.param_value) };
                        let old = self.vehicle.params.borrow().value(index);
                        let responder = Responder::ParamValue { index, old, to: from, sysid, compid };
                        self.dispatch(Action::Vehicle(command), responder, from);
                    }
                    // An old name says the new one; PARAM_ERROR for the clients that read it
                    // (ArduPlane answers an unknown name with nothing, which clients time out on).
                    Err(e) => {
                        let text = format!("PARAM_SET: {e}");
                        self.statustext_to(Some(from), MavSeverity::MAV_SEVERITY_WARNING, &text);
                        let msg = MavMessage::PARAM_ERROR(PARAM_ERROR_DATA {
                            param_index: -1,
                            target_system: sysid,
                            target_component: compid,
                            param_id: m.param_id,
                            error: MavParamError::MAV_PARAM_ERROR_DOES_NOT_EXIST,
                        });
                        self.send_to(from, &msg);
                    }
                }
            }
            MavMessage::REQUEST_DATA_STREAM(m) if self.for_us(m.target_system, m.target_component) => {
                self.request_data_stream(from, m.req_stream_id as u8, m.req_message_rate, m.start_stop);
            }
            MavMessage::FILE_TRANSFER_PROTOCOL(m) if (m.target_system == self.config.system_id || m.target_system == 0) => {
                self.ftp_reply(&m, from, sysid, compid);
            }
            MavMessage::MISSION_COUNT(m) if self.for_us(m.target_system, m.target_component) => {
                let now = Instant::now();
                self.with_missions(|s, _, out| s.on_count((from, sysid, compid), &m, now, out));
            }
            MavMessage::MISSION_REQUEST_LIST(m) if self.for_us(m.target_system, m.target_component) => {
                self.with_missions(|s, view, out| s.on_request_list((from, sysid, compid), m.mission_type, view, out));
            }
            MavMessage::MISSION_REQUEST_INT(m) if self.for_us(m.target_system, m.target_component) => {
                self.with_missions(|s, view, out| s.on_request((from, sysid, compid), m.seq, m.mission_type, true, view, out));
            }
            MavMessage::MISSION_REQUEST(m) if self.for_us(m.target_system, m.target_component) => {
                self.with_missions(|s, view, out| s.on_request((from, sysid, compid), m.seq, m.mission_type, false, view, out));
            }
            MavMessage::MISSION_CLEAR_ALL(m) if self.for_us(m.target_system, m.target_component) => {
                self.with_missions(|s, _, out| s.on_clear_all((from, sysid, compid), m.mission_type, out));
            }
            MavMessage::MISSION_SET_CURRENT(m) if self.for_us(m.target_system, m.target_component) => {
                self.with_missions(|s, view, out| s.on_set_current((from, sysid, compid), m.seq, view, out));
            }
            MavMessage::MISSION_ACK(m) if self.for_us(m.target_system, m.target_component) => {
                self.missions.on_ack((from, sysid, compid), &m);
            }
            MavMessage::TIMESYNC(m) if m.tc1 == 0 => {
                let now_ns = (self.vehicle.telemetry.borrow().time_s.max(0.0) * 1e9) as i64;
                let reply = MavMessage::TIMESYNC(TIMESYNC_DATA {
                    tc1: now_ns.max(1),
                    ts1: m.ts1,
                    target_system: sysid,
                    target_component: compid,
                });
                self.send_to(from, &reply);
            }
            MavMessage::HEARTBEAT(m) if m.mavtype == MavType::MAV_TYPE_GCS && self.is_my_gcs(sysid) => {
                self.gcs_last_heard = Some(Instant::now());
                if self.gcs_lost {
                    self.gcs_lost = false;
                    self.tell_ground_link(false);
                }
            }
            MavMessage::PING(m) if m.target_system == 0 && m.target_component == 0 => {
                let reply = MavMessage::PING(PING_DATA {
                    time_usec: m.time_usec,
                    seq: m.seq,
                    target_system: sysid,
                    target_component: compid,
                });
                self.send_to(from, &reply);
            }
            _ => {}
        }
    }

    /// Answers every FTP request so clients fall back to the parameter protocol at once:
    /// session resets/terminations are ACKed, everything else is NAKed FileNotFound.
    pub(super) fn ftp_reply(&mut self, req: &FILE_TRANSFER_PROTOCOL_DATA, to: SocketAddr, sysid: u8, compid: u8) {
        const OP_TERMINATE_SESSION: u8 = 1;
        const OP_RESET_SESSIONS: u8 = 2;
        const OP_ACK: u8 = 128;
        const OP_NAK: u8 = 129;
        const ERR_FILE_NOT_FOUND: u8 = 10;
        let p = &req.payload;
        let seq = u16::from_le_bytes([p[0], p[1]]).wrapping_add(1);
        let req_opcode = p[3];
        let mut payload = [0u8; 251];
        payload[0..2].copy_from_slice(&seq.to_le_bytes());
        payload[2] = p[2]; // session
        payload[5] = req_opcode;
        if matches!(req_opcode, OP_TERMINATE_SESSION | OP_RESET_SESSIONS) {
            payload[3] = OP_ACK;
            payload[4] = 0;
        } else {
            payload[3] = OP_NAK;
            payload[4] = 1; // size of the data: one error code
            payload[12] = ERR_FILE_NOT_FOUND;
        }
        let msg = MavMessage::FILE_TRANSFER_PROTOCOL(FILE_TRANSFER_PROTOCOL_DATA {
            target_network: 0,
            target_system: sysid,
            target_component: compid,
            payload,
        });
        self.send_to(to, &msg);
    }
}
