//! The failures the autopilot watches for (see the module docs): controller
//! emergency, engine failure and the glide, underspeed, a jammed morph actuator.

use super::*;

impl Autopilot {
    /// Counts samples without a QP solution and declares the controller emergency
    /// after `CTRL_FB_MAX` of them in a row: the LQR takes over (it solves no QP).
    pub(super) fn watch_controller(&mut self, status: SolveStatus) {
        let unsolved = matches!(status, SolveStatus::Fallback(FallbackLevel::ShiftedPlan | FallbackLevel::Trim));
        self.unsolved_run = if unsolved { self.unsolved_run + 1 } else { 0 };
        let limit = self.params.get(names::CTRL_FB_MAX).unwrap_or(0.0) as u64;
        if limit == 0 || self.unsolved_run < limit || self.emergency {
            return;
        }
        self.emergency = true;
        let run = self.unsolved_run;
        let from = self.controller.kind().as_str().to_uppercase();
        if self.controller.kind() == ControllerKind::Lqr {
            self.notify(Severity::Critical, format!("Controller emergency: {run} samples unsolved"));
            return;
        }
        // The LQR builds in milliseconds: inline, now.
        match Controller::new(ControllerKind::Lqr, &self.settings, &self.lpv, &self.aircraft) {
            Ok(c) => {
                self.drop_pending("controller emergency, LQR flies");
                self.replace_controller(c);
                if let (Some(i), Some(v)) = (self.params.index_of(names::CTRL_TYPE), param_for_controller(ControllerKind::Lqr)) {
                    let _ = self.params.set(i, v);
                }
                self.notify(Severity::Critical, format!("Controller emergency: {from} unsolved {run}x, LQR flies"));
            }
            Err(e) => self.notify(Severity::Critical, format!("Controller emergency: no LQR ({e})")),
        }
    }

    /// Compares the applied throttle with the commands held (see the module docs).
    pub(super) fn watch_engine(&mut self, obs: &Observation, dt: f64) {
        if obs.on_ground {
            // On the runway the throttle follows the pilot and the brakes, and no altitude
            // is to be held: watched in flight only, from the throttle at liftoff.
            if !self.engine.failed() {
                self.engine = EngineMonitor::new(&self.aircraft, obs.throttle_applied);
            }
            return;
        }
        match self.engine.step(self.held.throttle, obs.throttle_applied, dt) {
            Some(EngineEvent::Failed { expected, applied }) => {
                // Each notice fits MAVLink's 50 characters.
                let plan = if self.stall_prevention() { "gliding" } else { "STALL_PREVENTION 0" };
                self.notify(
                    Severity::Critical,
                    format!("Engine failure: thr {:.0}% of {:.0}%, {plan}", 100.0 * applied, 100.0 * expected),
                );
                if self.stall_prevention() {
                    let v = crate::energy::glide_airspeed(
                        &self.aircraft,
                        obs.state.altitude,
                        obs.xi,
                        self.setpoints.settings().stall_margin,
                    );
                    self.notify(Severity::Warning, format!("Altitude not held: gliding at {v:.0} m/s"));
                }
            }
            Some(EngineEvent::Restored { applied }) => {
                self.notify(Severity::Notice, format!("Engine restored: thr {:.0}%, resuming targets", 100.0 * applied));
            }
            None => {}
        }
    }

    /// Compares the measured elevator with the commands held (see [`crate::servo`]);
    /// on a failure, morphs to the shape whose trim needs the elevator where it is.
    pub(super) fn watch_elevator(&mut self, obs: &Observation, dt: f64) {
        match self.elevator_watch.step(self.held.elevator, obs.elevator_applied, dt) {
            Some(ElevatorEvent::Failed { applied_rad, .. }) => {
                self.notify(
                    Severity::Critical,
                    format!("Elevator failure: stuck at {:.1} deg, no pitch control", applied_rad.to_degrees()),
                );
                let airspeed = self.setpoints.reference().airspeed;
                match crate::servo::morph_that_trims(&self.aircraft, airspeed, obs.state.altitude, applied_rad, obs.xi) {
                    Some(xi) if self.lpv.covers(xi) => {
                        self.xi_command = xi;
                        self.sync_xi_param();
                        self.notify(Severity::Warning, format!("Morphing to xi {xi:.2}: trims the stuck elevator"));
                    }
                    Some(xi) => self.notify(Severity::Warning, format!("xi {xi:.2} trims the elevator, outside the model")),
                    None => self.notify(Severity::Warning, "No shape trims the stuck elevator: throttle only".into()),
                }
            }
            Some(ElevatorEvent::Restored { applied_rad }) => {
                self.notify(Severity::Notice, format!("Elevator following again at {:.1} deg", applied_rad.to_degrees()))
            }
            None => {}
        }
    }

    /// The glide on the thrust available (see [`crate::energy`]): the reference
    /// trim and the path the setpoints follow.
    pub(super) fn plan_glide(&mut self, obs: &Observation) {
        let h = obs.state.altitude;
        let margin = self.setpoints.settings().stall_margin;
        let airspeed = crate::energy::glide_airspeed(&self.aircraft, h, obs.xi, margin);
        let altitude = self.setpoints.reference().altitude;
        let available = self.engine.available();
        match crate::energy::reference_on_thrust(&self.aircraft, airspeed, altitude, obs.xi, obs.state.bank, available) {
            Ok(t) => {
                self.setpoints.fly_path(airspeed, airspeed * t.flight_path_angle.sin(), h, crate::energy::GLIDE_ALTITUDE_BAND_M);
                self.reference = t;
            }
            Err(e) => self.notify(Severity::Warning, format!("No glide at {airspeed:.1} m/s: {e}")),
        }
    }

    /// Where the reference's path needs more (or less) thrust than there is:
    /// the steady flight at the reference airspeed on the throttle there is
    /// (the nearer end of 0..available), its path followed by the setpoints.
    pub(super) fn fly_available_path(&mut self, obs: &Observation, e: &sim::TrimError) {
        let throttle = match e {
            sim::TrimError::NegativeThrust { .. } => 0.0,
            sim::TrimError::ThrustInsufficient { .. } => self.engine.available(),
            _ => return,
        };
        let r = self.setpoints.reference();
        if let Ok(t) =
            crate::energy::reference_on_thrust(&self.aircraft, r.airspeed, r.altitude, obs.xi, obs.state.bank, throttle)
        {
            self.setpoints.fly_path(
                r.airspeed,
                r.airspeed * t.flight_path_angle.sin(),
                obs.state.altitude,
                crate::energy::GLIDE_ALTITUDE_BAND_M,
            );
            self.reference = t;
        }
    }

    /// The stall protection (see the module docs).
    pub(super) fn watch_airspeed(&mut self, obs: &Observation) {
        let s = &obs.state;
        let stall = sim::stall::stall_speed_1g(&self.aircraft, s.altitude, obs.xi);
        let protect = self.setpoints.settings().stall_margin * stall;
        let out_of_thrust = self.held.throttle >= UNDERSPEED_THROTTLE;
        if !self.underspeed {
            if !(s.airspeed < protect && out_of_thrust && self.stall_prevention()) {
                return;
            }
            self.underspeed = true;
            let mut settings = self.setpoints.settings().clone();
            settings.descent_rate_max_mps = settings.descent_rate_max_mps.max(UNDERSPEED_SINK_MPS);
            let _ = self.setpoints.set_settings(settings);
            self.notify(Severity::Critical, format!("Underspeed {:.1} < {protect:.1} m/s: descending", s.airspeed));
        } else if s.airspeed > self.setpoints.target_airspeed() - UNDERSPEED_HYSTERESIS_MPS && !out_of_thrust {
            self.underspeed = false;
            if let Ok(settings) = setpoint_settings(&self.params, self.altitude_range_m()) {
                let _ = self.setpoints.set_settings(settings);
            }
            let _ = self.setpoints.set_altitude(&self.aircraft, s.altitude, obs.xi, self.xi_command);
            self.notify(Severity::Notice, format!("Airspeed recovered: holding {:.0} m", s.altitude));
            return;
        }
        let floor = self.setpoints.settings().altitude_min_m;
        let target = (s.altitude - UNDERSPEED_STEP_M).max(floor);
        // Refused only at the ground or outside the envelope: the target stays.
        let _ = self.setpoints.set_altitude(&self.aircraft, target, obs.xi, self.xi_command);
    }

    /// Declares the morph actuator jammed when xi stays put against its command,
    /// and clears the flag when it moves again.
    pub(super) fn watch_morph(&mut self, obs: &Observation, dt: f64) {
        let moved = (obs.xi - self.last_xi).abs();
        self.last_xi = obs.xi;
        let expected = self.morph_rate() * dt;
        let gap = (self.xi_command - obs.xi).abs();
        if self.morph_jammed {
            if moved >= 0.5 * expected {
                self.morph_jammed = false;
                self.morph_stalled_s = 0.0;
                self.notify(Severity::Notice, format!("Morph actuator following again at xi {:.2}", obs.xi));
            }
            return;
        }
        if gap > MORPH_TOLERANCE && moved < 0.1 * expected {
            self.morph_stalled_s += dt;
        } else {
            self.morph_stalled_s = 0.0;
        }
        if self.morph_stalled_s >= MORPH_STALL_S {
            self.morph_jammed = true;
            self.notify(Severity::Critical, format!("Morph actuator stuck: xi {:.2}, commanded {:.2}", obs.xi, self.xi_command));
        }
    }
}
