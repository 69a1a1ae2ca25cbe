//! ArduPlane's start-up as the server plays it ([`crate::startup`]): boot texts when
//! due, HOME_POSITION at once when home is set and again at arming (ArduPlane sets
//! home again when it arms), the arming refusals.

use super::*;
use crate::startup::{PrearmReport, Startup, StartupState};

/// The start-up and what of it the server has sent.
#[derive(Debug)]
pub(super) struct StartupProgress {
    startup: Startup,
    /// Boot texts sent so far.
    texts_sent: usize,
    /// The aircraft has armed or flown: started, whatever the clock says.
    started: bool,
    last: StartupState,
    was_armed: bool,
    prearm: PrearmReport,
}

impl StartupProgress {
    pub(super) fn new(wait_s: f64) -> Self {
        let startup = Startup::new(wait_s);
        Self {
            startup,
            texts_sent: 0,
            started: false,
            last: startup.state(0.0, false),
            was_armed: false,
            prearm: PrearmReport::default(),
        }
    }
}

impl Server<'_> {
    /// The start-up's state now.
    pub(super) fn startup_state(&self) -> StartupState {
        let t = self.vehicle.telemetry.borrow();
        self.startup.startup.state(t.time_s, self.startup.started || t.armed || t.in_air)
    }

    /// Sends what the start-up owes at the snapshot `t`.
    pub(super) fn service_startup(&mut self, t: &VehicleTelemetry) {
        self.startup.started |= t.armed || t.in_air;
        let due: Vec<String> = self
            .startup
            .startup
            .texts()
            .skip(self.startup.texts_sent)
            .take_while(|&(at_s, _)| at_s <= t.time_s)
            .map(|(_, text)| text.render(t.home.altitude_amsl_m))
            .collect();
        self.startup.texts_sent += due.len();
        for text in &due {
            self.statustext(MavSeverity::MAV_SEVERITY_INFO, text);
        }
        let state = self.startup_state();
        let last = std::mem::replace(&mut self.startup.last, state);
        if state.initialising != last.initialising {
            self.due_now(HEARTBEAT_ID);
        }
        let armed_now = t.armed && !self.startup.was_armed;
        self.startup.was_armed = t.armed;
        if (state.home_set && !last.home_set) || armed_now {
            self.due_now(telemetry::HOME_POSITION_ID);
        }
        self.report_prearm(t);
    }

    /// AP_Arming's periodic `PreArm: ` texts (CRITICAL, to every peer) under the
    /// ArduPlane identity: the start-up's failing checks, then the vehicle's.
    fn report_prearm(&mut self, t: &VehicleTelemetry) {
        let started = self.startup.started;
        let startup_failing = self.startup.startup.failing_checks(t.time_s, started);
        let vehicle_failing = if t.armed { None } else { t.arming_check };
        let passing = t.armed || (startup_failing.is_empty() && vehicle_failing.is_none());
        if !self.startup.prearm.update(t.time_s, passing) || self.config.identity != Identity::ArdupilotPlane {
            return;
        }
        for why in startup_failing {
            self.statustext(MavSeverity::MAV_SEVERITY_CRITICAL, &format!("PreArm: {why}"));
        }
        if let Some(why) = vehicle_failing {
            self.statustext(MavSeverity::MAV_SEVERITY_CRITICAL, &format!("PreArm: {why}"));
        }
    }

    /// Refuses an arm during the start-up with AP_Arming's texts, CRITICAL as it sends
    /// them, to the requester.
    pub(super) fn refuse_arm_in_startup(&mut self, responder: Responder) {
        let time_s = self.vehicle.telemetry.borrow().time_s;
        let to = responder.requester();
        for why in self.startup.startup.failing_checks(time_s, false) {
            self.statustext_to(Some(to), MavSeverity::MAV_SEVERITY_CRITICAL, &format!("Arm: {why}"));
        }
        self.finish(responder, MavResult::MAV_RESULT_FAILED, None);
    }
}
