//! The vehicle contract the bridge and the drivers use: commands, telemetry, notices.

use super::*;

impl Vehicle for SimVehicle {
    fn command(&mut self, command: VehicleCommand) -> CommandOutcome {
        if let VehicleCommand::SetParam { index, value } = command {
            if index >= self.autopilot_params {
                return self.set_sim_param(index, value);
            }
        }
        let obs = self.last_obs;
        match &mut self.pilot {
            Pilot::Autopilot(autopilot) => {
                let morph_rate = matches!(command, VehicleCommand::SetParam { index, .. }
                    if self.params.descriptor(index).is_some_and(|d| d.name == names::MORPH_RATE));
                let outcome = autopilot.command(command, &obs);
                if morph_rate && outcome == CommandOutcome::Accepted {
                    self.world.set_morph_rate(autopilot.morph_rate());
                }
                self.sync_autopilot_params();
                outcome
            }
            Pilot::Bare(_) => {
                // The bare pilot reads the vehicle's table: write first, undo if refused.
                let mut undo = None;
                if let VehicleCommand::SetParam { index, value } = command {
                    let takes = self.params.descriptor(index).is_some_and(|d| BARE_PARAMS.contains(&d.name));
                    if takes {
                        match self.params.set(index, value) {
                            Ok(old) => undo = Some((index, old)),
                            Err(e) => return CommandOutcome::denied(e.to_string()),
                        }
                    }
                }
                let outcome = self.pilot.command(command, &obs, &self.params);
                if let (Some((index, old)), false) = (undo, outcome == CommandOutcome::Accepted) {
                    let _ = self.params.set(index, old);
                }
                outcome
            }
        }
    }

    fn set_pace(&mut self, speedup: f64) {
        if speedup.is_finite() && speedup > 0.0 {
            self.pace = speedup;
        }
    }

    fn step(&mut self) {
        if self.ended.is_some() {
            return;
        }
        let t = self.world.time_s();
        let dt = self.world.step_s();
        self.write_due_faults(t);
        // Measured at the end of the last step (commands in between saw the same).
        let obs = self.last_obs;
        let now = self.schedule.at(t);
        let started = Instant::now();
        let out = self.pilot.step(&obs, dt, &now);
        if out.ran_controller {
            self.last_step.solve_time_s = started.elapsed().as_secs_f64();
            self.deadline.record(self.last_step.solve_time_s, self.pilot.sample_time_s() / self.pace, t);
        }
        self.last_step.ran_controller = out.ran_controller;
        self.last_step.status = out.status;
        let mut command = out.command;
        command.elevator += now.elevator_offset_rad;
        command.throttle += now.throttle_offset;
        self.last_step.command = command;
        // The parking brake holds a disarmed aircraft; the landing brakes on its rollout.
        self.world.set_brakes(self.pilot.braking());
        match self.world.step(&command) {
            Ok(v) => {
                self.last_step.validity = v;
                for i in 0..sim::world::EVENTS_PER_STEP {
                    let Some(event) = self.world.events().nth(i) else { break };
                    let severity = if event.is_critical() { Severity::Critical } else { Severity::Notice };
                    self.notify(severity, event.to_string());
                    self.report_landing(&event);
                }
            }
            Err(e) => match self.setup.on_leaving_validity {
                OnLeavingValidity::ResetToTrim => self.reset_to_trim(&e),
                OnLeavingValidity::End => {
                    self.ended = Some(e);
                    self.model_limit_at_s = Some(self.world.time_s());
                    self.notify(Severity::Critical, format!("Model limit: {e}; flight ended"));
                }
            },
        }
        self.sync_autopilot_params();
        self.last_obs = self.observe();
        self.pilot.after_step(&self.last_obs, &command, dt);
        while let Some(n) = self.autopilot_mut().and_then(Autopilot::poll_notice) {
            self.notify(n.severity, n.text);
        }
    }

    fn step_s(&self) -> f64 {
        self.world.step_s()
    }

    fn telemetry(&self) -> VehicleTelemetry {
        let s = self.world.truth();
        let c = self.world.plant().controls();
        let surfaces = self.world.plant().surfaces();
        let (lat_deg, lon_deg) = self.setup.home.position_ne(s.north, s.east);
        let (velocity_north_mps, velocity_east_mps) = self.world.ground_velocity_ne_mps();
        let ap = self.autopilot();
        let guidance = ap.and_then(Autopilot::guidance);
        let stats = self.pilot.controller_stats();
        let reference = self.pilot.reference();
        VehicleTelemetry {
            tick: self.world.tick(),
            time_s: self.world.time_s(),
            airspeed_mps: s.airspeed,
            groundspeed_mps: self.world.groundspeed_mps(),
            alpha_rad: s.alpha,
            theta_rad: s.theta,
            pitch_rate_radps: s.pitch_rate,
            altitude_amsl_m: s.altitude,
            climb_rate_mps: s.climb_rate_mps(),
            downrange_m: self.world.ground_distance_m(),
            roll_rad: s.bank,
            heading_rad: s.heading,
            velocity_north_mps,
            velocity_east_mps,
            lat_deg,
            lon_deg,
            nav_roll_rad: guidance.map_or(0.0, |g| g.bank_command),
            target_bearing_rad: guidance.map_or(s.heading, |g| g.target_bearing_rad),
            wp_distance_m: guidance.map_or(0.0, |g| g.distance_m),
            xtrack_error_m: guidance.map_or(0.0, |g| g.cross_track_m),
            xi: self.world.plant().xi(),
            xi_cmd: self.xi_command(),
            morph: ap.map_or_else(
                || autopilot::vehicle::MorphStatus { target_xi: self.xi_command(), ..Default::default() },
                Autopilot::morph_status,
            ),
            elevator_rad: c.elevator,
            throttle: c.throttle,
            aileron: surfaces.aileron / self.world.aircraft().actuators.aileron_max_deg.to_radians(),
            rudder: -surfaces.rudder / self.world.aircraft().actuators.rudder_max_deg.to_radians(),
            sticks: ap.map_or_else(Default::default, |a| a.sticks(self.world.time_s())),
            sticks_live: ap.is_some_and(|a| a.rc_live(self.world.time_s())),
            // A bare controller holds wings level at its operating point, as CRUISE does.
            mode: ap.map_or(FlightMode::Cruise, Autopilot::mode),
            armed: ap.is_none_or(Autopilot::armed),
            in_air: !self.world.on_ground(),
            landed_state: ap.map_or(LandedState::InAir, |a| a.landed_state(self.world.on_ground())),
            setpoints: ap.map_or(
                TrackedSetpoints {
                    altitude_amsl_m: reference.state.altitude,
                    airspeed_mps: reference.state.airspeed,
                    xi: self.xi_command(),
                },
                Autopilot::tracked_setpoints,
            ),
            controller: self.pilot.controller_kind(),
            ctrl_solve_time_s: self.last_step.solve_time_s,
            ctrl_deadline_misses: self.deadline.misses(),
            ctrl_load: self.deadline.load(),
            health: self.health(),
            ctrl_fail_count: ap.map_or(stats.failures + stats.fallbacks, Autopilot::controller_failures),
            ctrl_fast_path_share: stats.fast_path_share(),
            home: self.setup.home,
            // A bare controller flies no mission: the atmosphere's range.
            altitude_range_m: ap.map_or([sim::atmosphere::FLOOR_M, sim::atmosphere::CEILING_M], Autopilot::altitude_range_m),
            mission_seq: ap.map_or(0, Autopilot::current_item),
            mission_count: u16::try_from(self.mission().items.len()).unwrap_or(u16::MAX),
            guided_target: ap.and_then(Autopilot::guided_target),
            mission_complete: ap.is_some_and(Autopilot::mission_complete),
            battery: self.world.battery(),
            battery_failsafe: ap.map_or(BatteryFailsafe::None, Autopilot::battery_failsafe),
            wind_ne_mps: self.world.wind_ne_mps(),
            fence: ap.map_or_else(FenceStatus::default, Autopilot::fence_status),
            arming_check: ap.and_then(Autopilot::prearm_failure),
            imu: self.world.imu(),
            sideslip_rad: self.world.sideslip_rad(),
        }
    }

    fn params(&self) -> &ParamTable {
        &self.params
    }

    fn poll_notice(&mut self) -> Option<Notice> {
        self.notices.pop_front()
    }

    fn mission(&self) -> &Mission {
        self.autopilot().map_or(&NO_MISSION, Autopilot::mission)
    }

    fn poll_reached(&mut self) -> Option<u16> {
        self.autopilot_mut()?.poll_reached()
    }

    fn poll_outcome(&mut self) -> Option<(Ticket, CommandOutcome)> {
        self.autopilot_mut()?.poll_outcome()
    }
}

/// The mission of a bare controller's vehicle.
static NO_MISSION: Mission = Mission { items: Vec::new() };
