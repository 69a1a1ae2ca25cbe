//! The stream scheduler: message intervals, legacy data-stream requests, the ground
//! link's heartbeat watch.

use super::*;

impl Server<'_> {
    /// The schedule of the peer at `addr`: its own, or the default one for a sender
    /// outside the table.
    pub(super) fn peer_streams(&self, addr: SocketAddr) -> &[StreamState] {
        self.peers.iter().find(|p| p.addr == addr).map_or(&self.streams, |p| &p.streams)
    }

    /// SET_MESSAGE_INTERVAL from `from`: its own schedule only.
    pub(super) fn set_message_interval(
        &mut self,
        from: SocketAddr,
        message_id: u32,
        interval_us: f32,
    ) -> (MavResult, Option<String>) {
        let Some(slot) = telemetry::stream_slot(message_id) else {
            return (MavResult::MAV_RESULT_DENIED, Some(format!("message {message_id} is not streamed")));
        };
        let Some(i) = self.peer_index(from) else {
            return (MavResult::MAV_RESULT_TEMPORARILY_REJECTED, Some("peer table full: no streams for this sender".into()));
        };
        let s = &mut self.peers[i].streams[slot];
        s.interval = if interval_us == -1.0 {
            None
        } else if interval_us == 0.0 {
            default_interval(&s.spec)
        } else if interval_us > 0.0 {
            Some(telemetry::interval_from_secs(f64::from(interval_us) / 1e6))
        } else {
            return (MavResult::MAV_RESULT_DENIED, Some("interval must be -1, 0 or > 0".into()));
        };
        if s.spec.id == HEARTBEAT_ID {
            // Never slower than 1 Hz, never off.
            s.interval = Some(s.interval.unwrap_or(telemetry::HEARTBEAT_MAX_INTERVAL).min(telemetry::HEARTBEAT_MAX_INTERVAL));
        }
        s.next_due_s = f64::NEG_INFINITY;
        (MavResult::MAV_RESULT_ACCEPTED, None)
    }

    /// REQUEST_DATA_STREAM from `from`: its own schedule only.
    pub(super) fn request_data_stream(&mut self, from: SocketAddr, group: u8, rate_hz: u16, start_stop: u8) {
        const ALL: u8 = 0;
        let Some(i) = self.peer_index(from) else {
            return;
        };
        for s in &mut self.peers[i].streams {
            if s.spec.id == HEARTBEAT_ID || s.spec.default_hz == 0.0 {
                continue;
            }
            if group != ALL && s.spec.group as u8 != group {
                continue;
            }
            s.interval = if start_stop == 0 || rate_hz == 0 {
                None
            } else {
                Some(telemetry::interval_from_secs(1.0 / f64::from(rate_hz)))
            };
            s.next_due_s = f64::NEG_INFINITY;
        }
    }

    /// Makes stream `id` due now in every schedule (a change worth sending at once).
    pub(super) fn due_now(&mut self, id: u32) {
        let schedules = std::iter::once(&mut self.streams).chain(self.peers.iter_mut().map(|p| &mut p.streams));
        for streams in schedules {
            if let Some(s) = streams.iter_mut().find(|s| s.spec.id == id) {
                s.next_due_s = f64::NEG_INFINITY;
            }
        }
    }

    pub(super) fn service_streams(&mut self) {
        let t = *self.vehicle.telemetry.borrow();
        let now = Instant::now();
        self.service_param_lists(now);
        self.service_log_data();
        let mut effects = std::mem::take(&mut self.effects);
        self.missions.poll(now, &mut effects);
        self.run_effects(&mut effects);
        self.effects = effects;
        if (t.mission_seq, t.mission_count) != self.last_mission {
            // The specification asks for MISSION_CURRENT whenever the current item changes.
            self.last_mission = (t.mission_seq, t.mission_count);
            self.due_now(telemetry::MISSION_CURRENT_ID);
        }
        if t.fence.breach_count != self.last_breach_count {
            // ArduPilot sends FENCE_STATUS at once on a breach.
            self.last_breach_count = t.fence.breach_count;
            self.due_now(telemetry::FENCE_STATUS_ID);
        }
        if t.mode != self.last_mode {
            self.last_mode = t.mode;
            if self.config.identity == Identity::Generic {
                // ArduPlane announces a mode change in HEARTBEAT alone.
                let text = format!("Mode {}", t.mode.name());
                self.statustext(MavSeverity::MAV_SEVERITY_NOTICE, &text);
            }
            // Send the new mode at once rather than at the next heartbeat.
            self.due_now(HEARTBEAT_ID);
        }
        self.service_startup(&t);
        let ctx = self.context();
        let clock_s = self.clock.observe(t.time_s, now);
        if self.peers.is_empty() {
            // Nobody listens: the default schedule, for the tlog alone.
            if self.tlog.is_some() {
                for slot in 0..self.streams.len() {
                    for _ in 0..take_due(&mut self.streams[slot], clock_s, now) {
                        self.emit(None, slot, &t, &ctx);
                    }
                }
            }
            return;
        }
        for i in 0..self.peers.len() {
            for slot in 0..self.peers[i].streams.len() {
                for _ in 0..take_due(&mut self.peers[i].streams[slot], clock_s, now) {
                    self.emit(Some(i), slot, &t, &ctx);
                }
            }
        }
    }

    /// Sends stream `slot`'s messages to peer `index` (the tlog records what the first
    /// peer is sent), or records them alone.
    fn emit(&mut self, index: Option<usize>, slot: usize, t: &VehicleTelemetry, ctx: &Context) {
        let id = STREAMS[slot].id;
        // Sending needs `&mut self`, which the builder's closure cannot hold: collect
        // into the reused outbox, then send.
        let mut outbox = std::mem::take(&mut self.outbox);
        telemetry::for_each(id, t, ctx, self.config.system_id, |m| outbox.push(m.clone()));
        for m in outbox.drain(..) {
            match index {
                Some(i) => self.send_to_peer(i, &m, i == 0),
                None => self.broadcast(&m),
            }
        }
        self.outbox = outbox;
    }

    /// The ground link's state is measured here, in wall time (a GCS heartbeats at
    /// 1 Hz of wall time whatever the speed-up); what to do about it is the vehicle's.
    pub(super) fn tell_ground_link(&mut self, lost: bool) {
        if let Err(e) = self.vehicle.commands.submit(VehicleCommand::GroundLink { lost }) {
            warn!("ground-link state not delivered: {e:?}");
        }
    }

    /// Whether `sysid` is the ground station `SYSID_MYGCS` names: ArduPilot counts only
    /// its heartbeats for the failsafe and flies only its RC input.
    pub(super) fn is_my_gcs(&self, sysid: u8) -> bool {
        self.vehicle.params.borrow().get(interface::names::SYSID_MYGCS) == Some(f64::from(sysid))
    }

    pub(super) fn check_ground_link(&mut self, now: Instant) {
        let timeout_s = self.vehicle.params.borrow().read(interface::names::FS_LONG_TIMEOUT);
        if let Some(heard) = self.gcs_last_heard {
            if !self.gcs_lost && (now - heard).as_secs_f64() > timeout_s {
                self.gcs_lost = true;
                self.tell_ground_link(true);
            }
        }
    }
}

/// How late a wake-up may be, in simulated seconds, and still send every message it
/// owes: the count per simulated second stays exact though a busy machine wakes the
/// bridge late (at a speed-up a 50 Hz stream is due about every wake-up); a longer
/// delay (a stall) is skipped, not burst.
const CATCH_UP_S: f64 = 0.5;

/// How many of stream `s`'s messages are due at `clock_s` (simulated) or, for the
/// heartbeat, at `wall` (at least 1 Hz of wall time, whatever the pace): one per
/// interval passed since it was due, within [`CATCH_UP_S`]; schedules the next,
/// keeping the phase (the average rate is exact whatever the tick) unless it re-phases
/// after a stall or a wall-time heartbeat.
fn take_due(s: &mut StreamState, clock_s: f64, wall: Instant) -> u64 {
    let Some(interval) = s.interval else {
        return 0;
    };
    let interval_s = interval.as_secs_f64();
    let wall_due = s.spec.id == HEARTBEAT_ID
        && s.last_sent.is_none_or(|sent| wall.saturating_duration_since(sent) >= telemetry::HEARTBEAT_MAX_INTERVAL);
    if clock_s < s.next_due_s && !wall_due {
        return 0;
    }
    let late = clock_s - s.next_due_s;
    let owed = if late.is_finite() && interval_s > 0.0 { (late / interval_s).floor().max(0.0) as u64 + 1 } else { 1 };
    let stalled = !(late.is_finite() && late <= CATCH_UP_S);
    s.next_due_s = if wall_due || stalled { clock_s + interval_s } else { s.next_due_s + owed as f64 * interval_s };
    s.last_sent = Some(wall);
    if wall_due || stalled {
        1
    } else {
        owed
    }
}
