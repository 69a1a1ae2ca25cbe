//! The stream scheduler: message intervals, legacy data-stream requests, the ground
//! link's heartbeat watch.

use super::*;

impl Server<'_> {
    pub(super) fn set_message_interval(&mut self, message_id: u32, interval_us: f32) -> (MavResult, Option<String>) {
        let Some(slot) = telemetry::stream_slot(message_id) else {
            return (MavResult::MAV_RESULT_DENIED, Some(format!("message {message_id} is not streamed")));
        };
        let s = &mut self.streams[slot];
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
        s.next_due = Instant::now();
        (MavResult::MAV_RESULT_ACCEPTED, None)
    }

    pub(super) fn request_data_stream(&mut self, group: u8, rate_hz: u16, start_stop: u8) {
        const ALL: u8 = 0;
        let now = Instant::now();
        for s in &mut self.streams {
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
            s.next_due = now;
        }
    }

    pub(super) fn service_streams(&mut self) {
        let t = *self.vehicle.telemetry.borrow();
        let now = Instant::now();
        self.service_param_lists(now);
        let mut effects = std::mem::take(&mut self.effects);
        self.missions.poll(now, &mut effects);
        self.run_effects(&mut effects);
        self.effects = effects;
        if (t.mission_seq, t.mission_count) != self.last_mission {
            // The specification asks for MISSION_CURRENT whenever the current item changes.
            self.last_mission = (t.mission_seq, t.mission_count);
            if let Some(s) = self.streams.iter_mut().find(|s| s.spec.id == telemetry::MISSION_CURRENT_ID) {
                s.next_due = now;
            }
        }
        if t.mode != self.last_mode {
            self.last_mode = t.mode;
            let text = format!("Mode {}", t.mode.name());
            self.statustext(MavSeverity::MAV_SEVERITY_NOTICE, &text);
            // Send the new mode at once rather than at the next heartbeat.
            if let Some(s) = self.streams.iter_mut().find(|s| s.spec.id == HEARTBEAT_ID) {
                s.next_due = now;
            }
        }
        let ctx = self.context();
        let sysid = self.config.system_id;
        for slot in 0..self.streams.len() {
            let s = self.streams[slot];
            let Some(interval) = s.interval else {
                continue;
            };
            if now < s.next_due {
                continue;
            }
            // Catch up by whole intervals but never burst after a stall.
            let mut next = s.next_due + interval;
            if next <= now {
                next = now + interval;
            }
            self.streams[slot].next_due = next;
            // `broadcast` needs `&mut self`, which the builder's closure cannot hold:
            // collect into the reused outbox, then send.
            let mut outbox = std::mem::take(&mut self.outbox);
            telemetry::for_each(s.spec.id, &t, &ctx, sysid, |m| outbox.push(m.clone()));
            for m in outbox.drain(..) {
                self.broadcast(&m);
            }
            self.outbox = outbox;
        }
    }

    /// The ground link's state is measured here, in wall time (a GCS heartbeats at
    /// 1 Hz of wall time whatever the speed-up); what to do about it is the vehicle's.
    pub(super) fn tell_ground_link(&mut self, lost: bool) {
        if let Err(e) = self.vehicle.commands.submit(VehicleCommand::GroundLink { lost }) {
            warn!("ground-link state not delivered: {e:?}");
        }
    }

    pub(super) fn check_ground_link(&mut self, now: Instant) {
        let timeout_s = self.vehicle.params.borrow().get(autopilot::vehicle::names::FS_GCS_TIMEOUT).unwrap_or(5.0);
        if let Some(heard) = self.gcs_last_heard {
            if !self.gcs_lost && (now - heard).as_secs_f64() > timeout_s {
                self.gcs_lost = true;
                self.tell_ground_link(true);
            }
        }
    }
}
