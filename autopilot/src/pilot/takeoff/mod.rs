//! On the ground and leaving it: arming as ArduPlane does it, and the takeoff
//! ([`crate::pilot::takeoff::law`]): the takeoff law on the wheels, then the longitudinal
//! controller climbing out on the steady climb re-trimmed every sample at the
//! reference's altitude, then the level-off at the takeoff altitude, where TAKEOFF
//! mode circles and AUTO goes on.

mod arming;
pub(super) use arming::PrearmState;
pub mod law;

use super::*;
use missions::MissionCommand;

use crate::pilot::takeoff::law::{TakeoffPhase, TakeoffPlan};

/// The climb pitch stays this far inside the controller's pitch limit, deg.
pub const CLIMB_PITCH_MARGIN_DEG: f64 = 1.0;

/// How far the climb-out's reference altitude may be from the aircraft, m: the
/// climb is flown for its airspeed and pitch, as TECS flies a takeoff for its
/// airspeed; the height follows.
pub const CLIMB_ALTITUDE_BAND_M: f64 = 0.0;

/// How close to a NAV_TAKEOFF's altitude the item completes, m: the level-off
/// approaches its altitude from below, where ArduPlane's overshoots it.
pub const TAKEOFF_COMPLETE_BAND_M: f64 = 0.5;

/// A takeoff under way.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct TakeoffRun {
    pub plan: TakeoffPlan,
    pub phase: TakeoffPhase,
    /// Where the mode circles after the level-off (None: where the level-off began).
    pub loiter_center: Option<Ne>,
    /// The last climb-out trim's airspeed, m/s (the next search's guess; NaN before the first).
    pub climb_airspeed_mps: f64,
    /// The climb-out trim could not be found at the last sample (said once).
    pub trim_failed: bool,
}

impl Autopilot {
    /// The vehicle starts on the runway: disarmed, in MANUAL, as ArduPlane boots.
    pub fn start_on_ground(&mut self) {
        self.armed = false;
        self.mode = FlightMode::Manual;
        self.takeoff = None;
    }

    /// The motor is armed.
    pub fn armed(&self) -> bool {
        self.armed
    }

    /// The plan of the takeoff under way (None when there is none).
    pub fn takeoff_plan(&self) -> Option<TakeoffPlan> {
        self.takeoff.map(|t| t.plan)
    }

    /// The takeoff's phase, while TAKEOFF mode is climbing out (None otherwise).
    pub fn takeoff_phase(&self) -> Option<TakeoffPhase> {
        self.takeoff.map(|t| t.phase)
    }

    /// Arms, or disarms on the ground (in the air only when forced, MAVLink's 21196).
    pub(super) fn arm(&mut self, arm: bool, force: bool, obs: &Observation) -> CommandOutcome {
        if arm == self.armed {
            return CommandOutcome::Accepted;
        }
        if arm {
            if let Some(why) = self.arming_refusal(force, obs) {
                self.prearm.failing = Some(why);
                return CommandOutcome::failed(format!("Arm: {why}"));
            }
            self.armed = true;
            self.notify(Severity::Info, "Throttle armed".into());
            return CommandOutcome::Accepted;
        }
        if !obs.on_ground && !force {
            return CommandOutcome::failed("Disarm refused: flying (force with 21196)");
        }
        self.armed = false;
        self.notify(Severity::Info, "Throttle disarmed".into());
        CommandOutcome::Accepted
    }

    /// `THR_MIN` (as flown) and `THR_MAX`, fractions: the throttle box of every mode
    /// but MANUAL.
    pub(super) fn throttle_limits(&self) -> (f64, f64) {
        let thr_min_pct = super::settings::flown_thr_min_pct(self.params.read(names::THR_MIN));
        (thr_min_pct / 100.0, self.params.read(names::THR_MAX) / 100.0)
    }

    /// The takeoff's throttle, a fraction: `TKOFF_THR_MAX` (0: `THR_MAX`), at most
    /// `THR_MAX`, as ArduPlane's.
    fn takeoff_throttle(&self) -> f64 {
        let (_, max) = self.throttle_limits();
        let takeoff = self.params.read(names::TKOFF_THR_MAX) / 100.0;
        if takeoff > 0.0 {
            takeoff.min(max)
        } else {
            max
        }
    }

    /// MAV_CMD_NAV_TAKEOFF as a command (the generic identity's, as PX4 flies it): a
    /// target below `TKOFF_ALT` above home is raised to it, with PX4's warning
    /// "Using minimum takeoff altitude", and flown.
    pub(super) fn command_takeoff(&mut self, altitude_amsl_m: Option<f64>, obs: &Observation) -> CommandOutcome {
        let minimum_m = self.home.altitude_amsl_m + self.takeoff_height_m();
        // PX4 does not complain within 10 cm.
        let raised = altitude_amsl_m.is_some_and(|a| a < minimum_m - 0.1);
        let outcome = self.enter_takeoff(if raised { Some(minimum_m) } else { altitude_amsl_m }, obs);
        if raised && outcome == CommandOutcome::Accepted {
            let text = format!("Using minimum takeoff altitude: {:.2} m", self.takeoff_height_m());
            self.notify(Severity::Warning, text);
        }
        outcome
    }

    /// `TKOFF_ALT`: the height above home a takeoff climbs to, m.
    fn takeoff_height_m(&self) -> f64 {
        self.params.read(names::TKOFF_ALT)
    }

    /// Enters TAKEOFF to `altitude_amsl_m` (None: `TKOFF_ALT` above home).
    pub(super) fn enter_takeoff(&mut self, altitude_amsl_m: Option<f64>, obs: &Observation) -> CommandOutcome {
        // As ArduPlane: TAKEOFF mode circles TKOFF_DIST ahead of where it started.
        let loiter_distance_m = self.params.read(names::TKOFF_DIST);
        let outcome = self.start_takeoff(altitude_amsl_m, None, Some(loiter_distance_m), obs);
        if outcome == CommandOutcome::Accepted {
            self.mode = FlightMode::Takeoff;
        }
        outcome
    }

    /// Starts the takeoff law (TAKEOFF mode, or AUTO's NAV_TAKEOFF) to
    /// `altitude_amsl_m` (None: `TKOFF_ALT` above home) at `pitch_deg` (None:
    /// `TKOFF_LVL_PITCH`): the roll on the ground, the climb-out in the air. With
    /// `loiter_distance_m` (TAKEOFF mode) the level-off circles that far ahead of
    /// the start on its heading; without, where the level-off began.
    pub(super) fn start_takeoff(
        &mut self,
        altitude_amsl_m: Option<f64>,
        pitch_deg: Option<f64>,
        loiter_distance_m: Option<f64>,
        obs: &Observation,
    ) -> CommandOutcome {
        let target = altitude_amsl_m.unwrap_or(self.home.altitude_amsl_m + self.takeoff_height_m());
        if let Err(e) = self.setpoints.settings().check_altitude(target) {
            return CommandOutcome::denied(format!("Takeoff refused: {e}"));
        }
        let pitch_deg = pitch_deg.unwrap_or_else(|| self.params.read(names::TKOFF_LVL_PITCH));
        // The climb-out trim must lie inside the controller's pitch box, with room to regulate.
        let pitch_max_deg = self.settings.limits.theta_deg[1] - CLIMB_PITCH_MARGIN_DEG;
        if pitch_deg > pitch_max_deg {
            self.notify(Severity::Info, format!("Takeoff pitch {pitch_deg:.0} deg limited to {pitch_max_deg:.0} deg"));
        }
        let pitch_deg = pitch_deg.min(pitch_max_deg);
        let plan = TakeoffPlan {
            throttle: self.takeoff_throttle(),
            rotate_speed_mps: self.params.read(names::TKOFF_ROTATE_SPD),
            climb_pitch_rad: pitch_deg.to_radians(),
            target_altitude_amsl_m: target,
            rest_pitch_rad: 0.0,
            airspeed_max_mps: self.setpoints.settings().airspeed_max_mps,
        };
        let climb = match plan.climb_trim(&self.aircraft, obs.state.altitude, obs.xi, f64::NAN) {
            Ok(t) => t,
            Err(e) => return CommandOutcome::denied(format!("Takeoff refused: no climb-out at {pitch_deg:.0} deg: {e}")),
        };
        self.landing = None;
        let phase = if obs.on_ground { TakeoffPhase::Roll } else { TakeoffPhase::Climb };
        let heading = obs.state.heading;
        let loiter_center =
            loiter_distance_m.map(|d| Ne::new(obs.state.north + d * heading.cos(), obs.state.east + d * heading.sin()));
        self.takeoff =
            Some(TakeoffRun { plan, phase, climb_airspeed_mps: climb.state.airspeed, trim_failed: false, loiter_center });
        if phase == TakeoffPhase::Climb {
            self.begin_climb_out(obs);
        }
        // The controller for the climb, built while the aircraft rolls (threaded) or now.
        self.refit_if_far(climb.state.airspeed, obs.state.altitude);
        self.nav.mode_anchor = Ne::new(obs.state.north, obs.state.east);
        let heading_deg = heading.to_degrees().rem_euclid(360.0);
        let above_home_m = target - self.home.altitude_amsl_m;
        let text = match loiter_distance_m {
            Some(d) => format!("Takeoff to {above_home_m:.0}m for {d:.1}m heading {heading_deg:.1} deg"),
            None => format!("Takeoff to {above_home_m:.0}m heading {heading_deg:.1} deg"),
        };
        self.notify(Severity::Info, text);
        CommandOutcome::Accepted
    }

    /// AUTO on the runway: only a mission whose current item is NAV_TAKEOFF, which
    /// starts at once.
    pub(super) fn auto_on_ground(&mut self, obs: &Observation) -> CommandOutcome {
        let current = usize::from(self.nav.mission.current_item());
        match self.nav.mission.mission().items.get(current) {
            Some(&MissionCommand::Takeoff { pitch_deg, altitude_m }) => {
                self.start_takeoff(Some(altitude_m), (pitch_deg > 0.0).then_some(pitch_deg), None, obs)
            }
            _ => CommandOutcome::denied("AUTO refused on the ground: the current item is not NAV_TAKEOFF"),
        }
    }

    /// The step's command while the autopilot is not flying its controller: idle
    /// when disarmed, the takeoff law while the takeoff is on the wheels. None
    /// otherwise (the controller flies, the climb-out too).
    pub(super) fn ground_step(&mut self, obs: &Observation) -> Option<PilotOutput> {
        let idle = ActuatorCommand { elevator: 0.0, throttle: 0.0, xi: self.xi_command, aileron: 0.0, rudder: 0.0 };
        if !self.armed {
            self.held = idle;
            self.nav.guidance = None;
            return Some(PilotOutput { command: idle, ran_controller: false, status: self.status });
        }
        if self.waiting_on_ground(obs.on_ground) {
            self.held = idle;
            self.nav.guidance = None;
            self.tick += 1;
            return Some(PilotOutput { command: idle, ran_controller: false, status: self.status });
        }
        let mut run = self.takeoff?;
        let climb_rate = obs.state.climb_rate_mps();
        let level_off = run.plan.level_off_altitude(climb_rate);
        let was = run.phase;
        run.phase = run.plan.advance(&self.aircraft, obs.xi, &obs.state, obs.on_ground, level_off, run.phase);
        self.takeoff = Some(run);
        match run.phase {
            TakeoffPhase::Complete => {
                self.takeoff = None;
                self.hand_over_after_takeoff(obs, &run);
                None
            }
            TakeoffPhase::Climb => {
                if was != TakeoffPhase::Climb {
                    self.begin_climb_out(obs);
                }
                None
            }
            TakeoffPhase::Roll | TakeoffPhase::Rotate => {
                let out = run.plan.command(&self.aircraft, obs.xi, &obs.symmetric_state(), run.phase);
                self.held = ActuatorCommand { elevator: out.elevator, throttle: out.throttle, ..idle };
                self.nav.guidance = None;
                Some(PilotOutput { command: self.held, ran_controller: false, status: self.status })
            }
        }
    }

    /// GUIDED armed on the runway with no takeoff under way: it waits, idle with the brakes on.
    pub(super) fn waiting_on_ground(&self, on_ground: bool) -> bool {
        on_ground && self.mode == FlightMode::Guided && self.takeoff.is_none() && self.landing.is_none()
    }

    /// A land command during the takeoff roll: the takeoff is given up on the runway,
    /// throttle idle and brakes on (a rollout where it stands), and the motor disarms
    /// `LAND_DISARMDELAY` s after, as after a landing.
    pub(super) fn abort_takeoff_roll(&mut self, obs: &Observation) -> CommandOutcome {
        let here = Ne::new(obs.state.north, obs.state.east);
        self.takeoff = None;
        self.begin_rollout(here, obs.state.altitude);
        self.mode = FlightMode::Land;
        self.notify(Severity::Info, "Takeoff aborted: throttle idle, brakes on".into());
        CommandOutcome::Accepted
    }

    /// The controller's climb-out starts: the reference restarts at the aircraft
    /// on the climb's airspeed and path, and the next sample flies it.
    fn begin_climb_out(&mut self, obs: &Observation) {
        let Some(run) = self.takeoff else { return };
        let v = if run.climb_airspeed_mps.is_finite() { run.climb_airspeed_mps } else { obs.state.airspeed };
        let climb_rate = obs.state.climb_rate_mps();
        self.setpoints.restart_at(obs.state.altitude, v, climb_rate);
        // Sampled from here on: the controller's first output comes at once.
        self.tick = 0;
    }

    /// Whether the controller is flying the climb-out.
    pub(super) fn climbing_out(&self) -> bool {
        self.takeoff.is_some_and(|t| t.phase == TakeoffPhase::Climb)
    }

    /// One controller sample of the climb-out: the plan's steady climb re-trimmed at
    /// the reference's altitude and the measured xi, its path followed by the
    /// setpoints near the aircraft. Where no trim is found the last one is kept.
    pub(super) fn plan_climb_out(&mut self, obs: &Observation) {
        let Some(mut run) = self.takeoff else { return };
        // Where the reference will be once its path is set (band 0: at the aircraft).
        let h = obs.state.altitude;
        let altitude = self.setpoints.reference().altitude.clamp(h - CLIMB_ALTITUDE_BAND_M, h + CLIMB_ALTITUDE_BAND_M);
        match run.plan.climb_trim(&self.aircraft, altitude, obs.xi, run.climb_airspeed_mps) {
            Ok(trim) => {
                let v = trim.state.airspeed;
                let t = TakeoffPlan::accelerating_climb(&trim, obs.state.airspeed);
                self.setpoints.fly_path(v, v * t.flight_path_angle.sin(), obs.state.altitude, CLIMB_ALTITUDE_BAND_M);
                self.reference = t;
                run.climb_airspeed_mps = v;
                run.trim_failed = false;
            }
            Err(e) => {
                if !run.trim_failed {
                    self.notify(Severity::Warning, format!("Climb-out trim kept: {e}"));
                }
                run.trim_failed = true;
            }
        }
        self.takeoff = Some(run);
    }

    /// The level-off: the reference restarts level at the takeoff altitude (or the
    /// aircraft's, above it), the controller pushes over to it, and the mode circles
    /// there or the mission goes on.
    fn hand_over_after_takeoff(&mut self, obs: &Observation, run: &TakeoffRun) {
        let target_m = run.plan.target_altitude_amsl_m;
        self.setpoints.restart_at(target_m.max(obs.state.altitude), obs.state.airspeed, 0.0);
        if let Err(e) = self.setpoints.set_altitude(&self.aircraft, target_m, obs.xi, self.xi_command) {
            self.notify(Severity::Warning, format!("Takeoff altitude refused: {e}"));
        }
        let cruise = self.params.read(names::AIRSPEED_CRUISE);
        if let Err(e) = self.setpoints.set_airspeed(&self.aircraft, cruise, obs.xi, self.xi_command) {
            self.notify(Severity::Warning, format!("Takeoff: cruise airspeed refused: {e}"));
        }
        self.nav.mode_anchor = run.loiter_center.unwrap_or(Ne::new(obs.state.north, obs.state.east));
        if self.mode == FlightMode::Auto {
            // As ArduPlane's verify_takeoff: the item completes at its altitude.
            self.nav.takeoff_item_altitude_m = Some(target_m);
        }
        // ArduPlane's text: the height still to climb.
        self.notify(
            Severity::Info,
            format!("Takeoff level-off starting at {}m", (target_m - obs.state.altitude).max(0.0) as i64),
        );
    }

    /// AUTO after a NAV_TAKEOFF's level-off: the item completes once the aircraft is
    /// within [`TAKEOFF_COMPLETE_BAND_M`] of its altitude ("Takeoff complete at 80.37m").
    pub(super) fn watch_takeoff_item(&mut self, obs: &Observation) {
        let Some(target_m) = self.nav.takeoff_item_altitude_m else { return };
        if obs.state.altitude < target_m - TAKEOFF_COMPLETE_BAND_M {
            return;
        }
        self.nav.takeoff_item_altitude_m = None;
        self.nav.mission.takeoff_complete(&nav_state(obs));
        self.notify(Severity::Info, format!("Takeoff complete at {:.2}m", obs.state.altitude - self.home.altitude_amsl_m));
    }
}
