//! Commands and parameter writes: each answered, the state changed only when Accepted.

use super::*;

impl Autopilot {
    /// Answers one command. The state changes only when the answer is Accepted.
    pub fn command(&mut self, command: VehicleCommand, obs: &Observation) -> CommandOutcome {
        match command {
            VehicleCommand::SetMode(mode) => self.set_mode(mode, obs),
            VehicleCommand::Arm { arm, force } => self.arm(arm, force, obs),
            VehicleCommand::Takeoff { altitude_amsl_m } => self.command_takeoff(altitude_amsl_m, obs),
            VehicleCommand::Land => self.set_mode(FlightMode::Land, obs),
            VehicleCommand::LandStart => self.go_to_landing_sequence(obs),
            VehicleCommand::SetAltitudeAmsl { altitude_m } => {
                if !self.mode.accepts_setpoints() {
                    return CommandOutcome::denied(format!("{} ignores altitude commands", self.mode));
                }
                match self.setpoints.set_altitude(&self.aircraft, altitude_m, obs.xi, self.xi_command) {
                    Ok(()) => CommandOutcome::Accepted,
                    Err(e) => CommandOutcome::denied(format!("Altitude refused: {}", altitude_refusal(altitude_m, &e))),
                }
            }
            VehicleCommand::SetAirspeed { airspeed_mps } => {
                if !self.mode.accepts_setpoints() {
                    return CommandOutcome::denied(format!("{} ignores airspeed commands", self.mode));
                }
                match self.setpoints.set_airspeed(&self.aircraft, airspeed_mps, obs.xi, self.xi_command) {
                    Ok(()) => CommandOutcome::Accepted,
                    Err(e) => CommandOutcome::denied(format!("Airspeed refused: {e}")),
                }
            }
            VehicleCommand::SetXi { xi } => self.set_xi(xi, obs),
            VehicleCommand::SetParam { index, value } => self.set_param(index, value, obs),
            VehicleCommand::GroundLink { lost } => self.ground_link(lost, obs),
            VehicleCommand::SetMission(mission) => self.set_mission(mission),
            VehicleCommand::ClearMission => self.set_mission(Mission::default()),
            VehicleCommand::SetCurrentItem(seq) => self.set_current_item(seq),
            VehicleCommand::FlyTo(target) => self.fly_to(&target, obs),
            VehicleCommand::SetFence(fence) => self.set_fence(fence),
            VehicleCommand::SetRally(points) => self.set_rally(points),
            VehicleCommand::FenceEnable(what) => self.fence_enable(what),
            VehicleCommand::Sticks(input) => self.stick_input(&input, obs),
        }
    }

    /// The GCS failsafe, as ArduPlane's long failsafe: with `FS_GCS_ENABL` on, a lost
    /// link continues (`FS_LONG_ACTN` 0: every morphsim mode is an automatic one, which
    /// ArduPlane continues) or returns (1), and says so; on recovery, say so and stay in
    /// the failsafe mode (as ArduPilot does: the operator takes the aircraft back). With
    /// it off, nothing is done or said.
    pub(super) fn ground_link(&mut self, lost: bool, obs: &Observation) -> CommandOutcome {
        if self.params.read(names::FS_GCS_ENABL) == 0.0 {
            // With the failsafe off ArduPlane says nothing, so a script's exit is no alarm.
            return CommandOutcome::Accepted;
        }
        if !lost {
            self.notify(Severity::Notice, "GCS link regained".into());
            return CommandOutcome::Accepted;
        }
        let action = match self.params.read(names::FS_LONG_ACTN) as u8 {
            1 => Some(FlightMode::Rtl),
            _ => None,
        };
        match action {
            Some(mode) if mode != self.mode => {
                self.notify(Severity::Critical, format!("GCS link lost: failsafe {}", mode.name()));
                // set_mode only refuses AUTO and an RTL that is outside the envelope;
                // a refused failsafe leaves the vehicle flying what it flies.
                if let CommandOutcome::Denied { reason } = self.set_mode(mode, obs) {
                    self.notify(Severity::Critical, format!("Failsafe refused: {reason}"));
                }
            }
            Some(_) => self.notify(Severity::Critical, "GCS link lost".into()),
            None => self.notify(
                Severity::Critical,
                format!("GCS link lost: failsafe, continuing in {} (FS_LONG_ACTN 0)", self.mode.name()),
            ),
        }
        CommandOutcome::Accepted
    }

    pub(super) fn set_xi(&mut self, xi: f64, obs: &Observation) -> CommandOutcome {
        if !(xi.is_finite() && (0.0..=1.0).contains(&xi)) {
            return CommandOutcome::denied(format!("Morph refused: xi {xi} outside [0, 1]"));
        }
        if self.morph_automatic() {
            // One STATUSTEXT (50 characters); MORPH_MODE 0 gives the span back.
            return CommandOutcome::denied("Morph refused: MORPH_MODE 1 chooses the span");
        }
        if self.protection.elevator_watch.failed() && xi != self.xi_command {
            return CommandOutcome::denied("Morph refused: the morph trims the stuck elevator");
        }
        if let Err(e) = self.setpoints.check_morph(&self.aircraft, obs.xi, xi) {
            return CommandOutcome::denied(format!("Morph refused: {e}"));
        }
        // The controller's model covers the shapes that trim at the operating point.
        if !self.lpv.covers(xi) {
            let [lo, hi] = self.lpv.xi_range;
            let at = format!("{:.0} m, {:.1} m/s", self.lpv.altitude, self.lpv.airspeed);
            return CommandOutcome::denied(format!(
                "Morph refused: xi {xi} outside {lo:.1}..{hi:.1}, the shapes that trim at {at}"
            ));
        }
        self.xi_command = xi;
        self.sync_xi_param();
        CommandOutcome::Accepted
    }

    pub(super) fn set_mode(&mut self, mode: FlightMode, obs: &Observation) -> CommandOutcome {
        if obs.on_ground && mode == FlightMode::Auto {
            if self.nav.mission.mission().items.is_empty() {
                return CommandOutcome::failed("AUTO refused: no mission loaded");
            }
            self.nav.mission.start(&nav_state(obs));
            let outcome = self.auto_on_ground(obs);
            if outcome == CommandOutcome::Accepted {
                self.mode = FlightMode::Auto;
            }
            return outcome;
        }
        if obs.on_ground && mode == FlightMode::Land && self.takeoff.is_some() {
            return self.abort_takeoff_roll(obs);
        }
        if obs.on_ground && !mode.allowed_on_ground() {
            return CommandOutcome::denied(format!("{mode} refused: on the ground; take off in TAKEOFF mode"));
        }
        if let Err(refused) = self.manual_entry(mode, obs) {
            return refused;
        }
        if mode == FlightMode::Takeoff {
            return self.enter_takeoff(None, obs);
        }
        if !mode.is_manual() {
            self.leave_manual(obs);
        }
        self.takeoff = None;
        self.nav.takeoff_item_altitude_m = None;
        self.abandon_landing(obs);
        if mode == FlightMode::Land {
            return self.enter_land(obs);
        }
        self.nav.mode_anchor = Ne::new(obs.state.north, obs.state.east);
        match mode {
            FlightMode::Auto => {
                if self.nav.mission.mission().items.is_empty() {
                    return CommandOutcome::failed("AUTO refused: no mission loaded");
                }
                self.nav.mission.start(&nav_state(obs));
            }
            FlightMode::Rtl => {
                if let Some(outcome) = self.rtl_autoland_now(false, obs) {
                    return outcome;
                }
                self.nav.rtl_home_reached = false;
                let cruise = self.params.read(names::AIRSPEED_CRUISE);
                let flown = self.setpoints.target_altitude();
                if let Err(e) = self.setpoints.set_airspeed(&self.aircraft, cruise, obs.xi, self.xi_command) {
                    return CommandOutcome::denied(format!("RTL refused: {e}"));
                }
                // Home at RTL_ALTITUDE above it (-1: the height flown); a rally point at its altitude.
                let above_home = self.params.read(names::RTL_ALTITUDE);
                let altitude = if above_home >= 0.0 { self.home.altitude_amsl_m + above_home } else { flown };
                if let Err(e) = self.setpoints.set_altitude(&self.aircraft, altitude, obs.xi, self.xi_command) {
                    let _ = self.setpoints.set_altitude(&self.aircraft, flown, obs.xi, self.xi_command);
                    self.notify(
                        Severity::Warning,
                        format!("RTL_ALTITUDE refused: {}; at {flown:.0} m", altitude_refusal(altitude, &e)),
                    );
                }
                self.fence.rtl = self.rtl_target(self.nav.mode_anchor);
                if let Some(i) = self.fence.rtl.rally {
                    let rally_alt = self.rally_altitude(i).unwrap_or(self.setpoints.target_altitude());
                    let text = match self.setpoints.set_altitude(&self.aircraft, rally_alt, obs.xi, self.xi_command) {
                        Ok(()) => format!("RTL to rally point {i} at {rally_alt:.0} m"),
                        Err(e) => format!("RTL to rally point {i}, its altitude refused: {}", altitude_refusal(rally_alt, &e)),
                    };
                    self.notify(Severity::Info, text);
                }
                // A descent is flown on a slope to the point, arriving at its altitude (a
                // climb at once), as ArduPlane's glide slope; from over the point, at once.
                let to_m = self.setpoints.target_altitude();
                let distance_m = self.nav.mode_anchor.distance(self.fence.rtl.point);
                let radius = self.params.read(names::WP_RADIUS);
                if obs.state.altitude > to_m && distance_m > radius {
                    let from_m = obs.state.altitude;
                    self.fence.rtl.glide = Some(fence::RtlGlide { from_m, to_m, distance_m });
                    let _ = self.setpoints.set_altitude(&self.aircraft, from_m, obs.xi, self.xi_command);
                }
            }
            FlightMode::Guided if self.mode != FlightMode::Guided => {
                self.nav.guided = GuidedCircle::at_entry(self.nav.mode_anchor, &self.home);
                let _ = self.setpoints.set_altitude(&self.aircraft, obs.state.altitude, obs.xi, self.xi_command);
            }
            m if m.is_hold() => {
                // Hold the altitude flown now, if it is a legal target (else keep the target).
                let _ = self.setpoints.set_altitude(&self.aircraft, obs.state.altitude, obs.xi, self.xi_command);
            }
            _ => {}
        }
        // The bridge announces mode changes (whatever caused them); no notice here.
        // A mode change ends a fence recovery (the fence's action sets it again after).
        self.fence.geofence.recovery = false;
        self.mode = mode;
        CommandOutcome::Accepted
    }

    pub(super) fn set_param(&mut self, index: usize, value: f64, obs: &Observation) -> CommandOutcome {
        let Some(name) = self.params.descriptor(index).map(|d| d.name) else {
            return CommandOutcome::denied(format!("no parameter at index {index}"));
        };
        // Checked on top of the writes still waiting for a build, which it joins.
        let mut trial = self.wanted_params();
        if let Err(e) = trial.set(index, value) {
            return CommandOutcome::denied(e.to_string());
        }
        if name == names::MORPH_XI {
            return self.set_xi(value, obs);
        }
        if name == names::FENCE_ACTION && !crate::pilot::fence::check::fence_action::VALUES.contains(&(value as u8)) {
            return CommandOutcome::denied(format!(
                "FENCE_ACTION {value} refused: 0 report only, 1 RTL, 6 GUIDED (7 needs RC throttle)"
            ));
        }
        let (wanted_kind, wanted_settings) = match self.build_queue.queued.as_ref().or(self.build_queue.pending.as_ref()) {
            Some(p) => (p.kind, &p.settings),
            None => (self.controller.kind(), &self.settings),
        };
        let mut change = Change::default();
        if name == names::CTRL_TYPE {
            let Some(kind) = controller_for_param(value) else {
                return CommandOutcome::denied("CTRL_TYPE: no such controller");
            };
            if kind != wanted_kind {
                change.kind = Some(kind);
                change.clears_emergency = true;
            } else if self.protection.emergency {
                // The operator has chosen the controller: the emergency is theirs to judge now.
                self.protection.emergency = false;
                self.notify(Severity::Notice, "Controller emergency cleared by CTRL_TYPE".into());
            }
        } else if name.starts_with("CTRL_")
            || name == names::RMPC_DELTA
            || name == names::AIRSPEED_MAX
            || name == names::THR_MIN
            || name == names::THR_MAX
        {
            let settings = match controller_settings(&trial, &self.envelope) {
                Ok(s) => s,
                Err(e) => return CommandOutcome::denied(format!("{name} refused: {e}")),
            };
            if settings != *wanted_settings {
                change.settings = Some(settings);
            }
        }
        if let Err(e) = setpoint_settings(&trial, self.altitude_range_m()) {
            return CommandOutcome::denied(format!("{name} refused: {e}"));
        }
        if change.kind.is_some() || change.settings.is_some() {
            change.param = Some((index, value, name));
            return self.request_build(change);
        }
        // No build: the write takes effect now, beside any still waiting for one.
        let mut committed = self.params.clone();
        if let Err(e) = committed.set(index, value) {
            return CommandOutcome::denied(e.to_string());
        }
        match setpoint_settings(&committed, self.altitude_range_m()).map(|s| self.setpoints.set_settings(s)) {
            Ok(Ok(())) => {}
            Ok(Err(e)) => return CommandOutcome::denied(format!("{name} refused: {e}")),
            Err(e) => return CommandOutcome::denied(format!("{name} refused: {e}")),
        }
        self.params = committed;
        self.attitude.read_params(&self.params);
        self.pitch.read_params(&self.params);
        CommandOutcome::Accepted
    }

    /// The parameters as they will be once the builds under way and queued are swapped in.
    pub(super) fn wanted_params(&self) -> ParamTable {
        let mut params = self.params.clone();
        for &(i, v) in self.build_queue.pending.iter().chain(&self.build_queue.queued).flat_map(|p| &p.changes) {
            let _ = params.set(i, v);
        }
        params
    }
}

/// Why an altitude target is refused, said of the altitude: where the stall speed
/// grows with height, the altitude needs more airspeed than the target (the setpoint
/// error itself speaks of the airspeed it checked).
pub(super) fn altitude_refusal(altitude_m: f64, e: &SetpointError) -> String {
    match e {
        SetpointError::BelowStallMargin { airspeed_mps, min_mps, margin, xi, .. } => format!(
            "{altitude_m:.0} m needs {min_mps:.1} m/s ({margin} x stall at xi = {xi:.2}), the airspeed target is {airspeed_mps:.1} m/s"
        ),
        other => other.to_string(),
    }
}
