//! Command dispatch: one ACK per command, retransmissions recognised, vehicle
//! outcomes (in progress, then final) routed back to whoever asked.

use super::*;

impl Server<'_> {
    pub(super) fn on_command(&mut self, cmd: RawCommand, from: SocketAddr, sysid: u8, compid: u8) {
        if !self.for_us(cmd.target_system, cmd.target_component) {
            return;
        }
        self.stats.commands += 1;
        let key = (from, sysid, compid);
        let cmd_key = cmd.key();
        if let Some(r) = self.recent.get_mut(&key) {
            let fresh_long = cmd.frame.is_none() && cmd.confirmation == 0;
            if !fresh_long && r.cmd_key == cmd_key && r.at.elapsed() < RETRANSMIT_WINDOW {
                debug!(command = cmd.command, "retransmission");
                match r.result {
                    Some(result) => self.send_ack(from, sysid, compid, cmd.command, result),
                    None => r.owed += 1,
                }
                return;
            }
        }
        let action = {
            let t = *self.vehicle.telemetry.borrow();
            let params = self.vehicle.params.borrow();
            translate::translate(&cmd, &t, &params, self.config.identity)
        };
        self.dispatch(action, Responder::Ack { to: from, sysid, compid, command: cmd.command, key, cmd_key }, from);
    }

    /// Carries out `action`; `responder` hears the outcome exactly once.
    pub(super) fn dispatch(&mut self, action: Action, responder: Responder, from: SocketAddr) {
        if let Responder::Ack { key, cmd_key, .. } = responder {
            self.recent.insert(key, Recent { cmd_key, at: Instant::now(), result: None, owed: 0 });
            self.note_commander(from);
        }
        match action {
            Action::Reply(result, reason) => self.finish(responder, result, reason.as_deref()),
            Action::Vehicle(VehicleCommand::Arm { arm: true, force: false }) if !self.startup_state().armable => {
                self.refuse_arm_in_startup(responder);
            }
            Action::Vehicle(command) => match self.vehicle.commands.submit(command) {
                Ok(rx) => self.await_vehicle(rx, responder),
                Err(SubmitError::Busy) => {
                    self.finish(responder, MavResult::MAV_RESULT_TEMPORARILY_REJECTED, Some("vehicle busy, retry"))
                }
                Err(SubmitError::Gone) => self.finish(responder, MavResult::MAV_RESULT_FAILED, Some("vehicle stopped")),
            },
            Action::SetMessageInterval { message_id, interval_us } => {
                let (result, reason) = self.set_message_interval(from, message_id, interval_us);
                self.finish(responder, result, reason.as_deref());
            }
            Action::GetMessageInterval { message_id } => {
                let interval_us = match telemetry::stream_slot(message_id) {
                    Some(slot) => match self.peer_streams(from)[slot].interval {
                        Some(d) => d.as_micros().min(i32::MAX as u128) as i32,
                        None => -1,
                    },
                    None => 0,
                };
                self.finish(responder, MavResult::MAV_RESULT_ACCEPTED, None);
                let msg = MavMessage::MESSAGE_INTERVAL(MESSAGE_INTERVAL_DATA {
                    interval_us,
                    message_id: message_id.min(u32::from(u16::MAX)) as u16,
                });
                self.send_to(from, &msg);
            }
            Action::SetMissionCurrent { seq } => {
                let checked = {
                    let telemetry = *self.vehicle.telemetry.borrow();
                    let params = self.vehicle.params.borrow();
                    let mission = self.vehicle.mission.borrow();
                    let view = VehicleView { telemetry: &telemetry, params: &params, mission: &mission };
                    self.missions.set_current_command(seq, &view)
                };
                let action = match checked {
                    Ok(command) => Action::Vehicle(command),
                    Err(reason) => Action::Reply(MavResult::MAV_RESULT_DENIED, Some(reason)),
                };
                self.dispatch(action, responder, from);
            }
            // ArduPilot's handle_command_get_home_position: FAILED while home is not set.
            Action::RequestMessage { message_id: telemetry::HOME_POSITION_ID }
                if responder.command() == Some(mavlink::dialects::ardupilotmega::MavCmd::MAV_CMD_GET_HOME_POSITION as u16)
                    && !self.startup_state().home_set =>
            {
                self.finish(responder, MavResult::MAV_RESULT_FAILED, None);
            }
            Action::RequestMessage { message_id } => {
                if telemetry::stream_slot(message_id).is_some() {
                    self.finish(responder, MavResult::MAV_RESULT_ACCEPTED, None);
                    let t = *self.vehicle.telemetry.borrow();
                    let ctx = self.context();
                    let sysid = self.config.system_id;
                    let mut outbox = std::mem::take(&mut self.outbox);
                    telemetry::for_each(message_id, &t, &ctx, sysid, |m| outbox.push(m.clone()));
                    for m in outbox.drain(..) {
                        self.send_to(from, &m);
                    }
                    self.outbox = outbox;
                } else {
                    self.finish(responder, MavResult::MAV_RESULT_UNSUPPORTED, None);
                }
            }
        }
    }

    pub(super) fn await_vehicle(&mut self, rx: oneshot::Receiver<CommandOutcome>, responder: Responder) {
        let id = self.next_id;
        self.next_id = self.next_id.wrapping_add(1);
        self.pending.insert(id, responder);
        let done = self.done_tx.clone();
        tokio::spawn(async move {
            let outcome = match tokio::time::timeout(VEHICLE_TIMEOUT, rx).await {
                Ok(Ok(outcome)) => outcome,
                Ok(Err(_)) => CommandOutcome::failed("vehicle stopped"),
                Err(_) => CommandOutcome::failed("vehicle did not answer"),
            };
            // The server may be shutting down; then nobody needs the answer.
            let _ = done.send(Completion { id, outcome }).await;
        });
    }

    pub(super) fn on_completion(&mut self, done: Completion) {
        let Some(responder) = self.pending.remove(&done.id) else {
            return;
        };
        self.complete(responder, done.outcome);
    }

    /// A final outcome of a command answered in progress.
    pub(super) fn on_follow_up(&mut self, ticket: Ticket, outcome: CommandOutcome) {
        match self.in_progress.remove(&ticket) {
            Some((responder, _)) => self.complete(responder, outcome),
            None => {
                self.early.insert(ticket, outcome);
            }
        }
    }

    /// Answers `responder` with the vehicle's `outcome`. In progress: an ACK saying so
    /// (nothing for a PARAM_SET, whose PARAM_VALUE waits for the final value), and the
    /// responder waits for the ticket's final outcome.
    pub(super) fn complete(&mut self, responder: Responder, outcome: CommandOutcome) {
        if let CommandOutcome::InProgress { ticket } = outcome {
            if let Some(outcome) = self.early.remove(&ticket) {
                return self.complete(responder, outcome);
            }
            if let Responder::Ack { to, sysid, compid, command, key, cmd_key } = responder {
                let result = MavResult::MAV_RESULT_IN_PROGRESS;
                self.send_ack(to, sysid, compid, command, result);
                if let Some(r) = self.recent.get_mut(&key).filter(|r| r.cmd_key == cmd_key) {
                    r.result = Some(result);
                }
            }
            self.in_progress.insert(ticket, (responder, Instant::now()));
            return;
        }
        let (result, reason) = match &outcome {
            CommandOutcome::Accepted => (MavResult::MAV_RESULT_ACCEPTED, None),
            CommandOutcome::Denied { reason } => (MavResult::MAV_RESULT_DENIED, Some(reason.as_str())),
            CommandOutcome::Failed { reason } => (MavResult::MAV_RESULT_FAILED, Some(reason.as_str())),
            CommandOutcome::TemporarilyRejected { reason } => (MavResult::MAV_RESULT_TEMPORARILY_REJECTED, Some(reason.as_str())),
            CommandOutcome::Unsupported => (MavResult::MAV_RESULT_UNSUPPORTED, None),
            CommandOutcome::InProgress { .. } => (MavResult::MAV_RESULT_IN_PROGRESS, None),
        };
        self.finish(responder, result, reason);
    }

    /// Tells the operator (STATUSTEXT, before the ACK so a client that waits for the
    /// ACK finds the reason already queued) and the responder.
    pub(super) fn finish(&mut self, responder: Responder, result: MavResult, reason: Option<&str>) {
        if let Some(reason) = reason {
            let arming = responder.command()
                == Some(mavlink::dialects::ardupilotmega::MavCmd::MAV_CMD_COMPONENT_ARM_DISARM as u16)
                && reason.starts_with("Arm: ");
            let severity = match result {
                MavResult::MAV_RESULT_ACCEPTED => MavSeverity::MAV_SEVERITY_INFO,
                // AP_Arming's refusals ("Arm: ...") are CRITICAL.
                _ if arming => MavSeverity::MAV_SEVERITY_CRITICAL,
                _ => MavSeverity::MAV_SEVERITY_WARNING,
            };
            self.statustext_to(Some(responder.requester()), severity, reason);
        }
        match responder {
            Responder::Ack { to, sysid, compid, command, key, cmd_key } => {
                self.send_ack(to, sysid, compid, command, result);
                let owed = match self.recent.get_mut(&key) {
                    Some(r) if r.cmd_key == cmd_key => {
                        r.result = Some(result);
                        std::mem::take(&mut r.owed)
                    }
                    _ => 0,
                };
                for _ in 0..owed {
                    self.send_ack(to, sysid, compid, command, result);
                }
            }
            Responder::ParamValue { index, old, to, sysid, compid } => {
                // Always answer with the value now held (the new one, or the old one
                // after a refusal): the vehicle republished parameters before replying.
                // The writer is answered one for one, as an ACK; the others hear of a
                // change within their reply budgets, so a flood of writes costs a
                // bystander at most its budget, and of refused ones nothing.
                if let Some(v) = self.param_value(index) {
                    self.answer(to, &v);
                    let now = self.vehicle.params.borrow().value(index);
                    if now != old {
                        for i in 0..self.peers.len() {
                            let addr = self.peers[i].addr;
                            if addr != to {
                                self.reply(Some(i), addr, &v);
                            }
                        }
                    }
                }
                if result != MavResult::MAV_RESULT_ACCEPTED {
                    // The parameter protocol's own refusal, for the clients that read it.
                    let name = self.vehicle.params.borrow().descriptor(index).map_or("", |d| d.name);
                    let msg = MavMessage::PARAM_ERROR(PARAM_ERROR_DATA {
                        param_index: i16::try_from(index).unwrap_or(-1),
                        target_system: sysid,
                        target_component: compid,
                        param_id: name.into(),
                        error: MavParamError::MAV_PARAM_ERROR_VALUE_OUT_OF_RANGE,
                    });
                    self.send_to(to, &msg);
                }
            }
            Responder::Silent { .. } => {}
            Responder::Mission { key, op } => {
                // Rare (one per upload, clear or set-current): a fresh buffer is fine.
                let mut effects = Vec::new();
                self.missions.on_outcome(key, op, result, Instant::now(), &mut effects);
                self.run_effects(&mut effects);
            }
        }
    }
}
