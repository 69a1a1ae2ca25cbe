//! The failures the autopilot watches for: controller
//! emergency, engine failure and the glide, underspeed, a jammed morph actuator.
//!
//! In detail:
//! - **Controller emergency**: `CTRL_FB_MAX` samples in a row (default 20, 2 s
//!   at 0.1 s) whose output came from the last fallback levels (shifted plan or
//!   trim: no QP produced a solution at all) switch the controller to the LQR,
//!   which solves no QP, with a CRITICAL notice; `CTRL_TYPE` then reads 3 and
//!   the health is [`SystemHealth::Critical`] until the operator writes
//!   `CTRL_TYPE` again. The slacked QP counts as a solution: it still respects the
//!   inputs and the model, only the state limits are softened.
//! - **Morph actuator not following**: when xi has stayed put for
//!   [`MORPH_STALL_S`] while its command is more than [`MORPH_TOLERANCE`] away,
//!   the actuator is declared jammed (CRITICAL notice, health Critical) and the
//!   controller predicts xi staying where it is measured instead of moving toward
//!   the command; when xi moves again the flag clears. Scheduling (the trim, the
//!   LPV model's xi, the bank limit) always uses the measured xi.
//!
//! - **Underspeed** (stall protection, after ArduPilot TECS's underspeed
//!   handling): when the measured airspeed is below `STALL_MARGIN` times the
//!   1 g stall speed at the measured xi and altitude, sqrt(2 m g / (rho S(xi)
//!   C_Lmax)), while the controller already commands at least
//!   [`UNDERSPEED_THROTTLE`] throttle, the autopilot trades altitude for airspeed:
//!   the altitude target is kept [`UNDERSPEED_STEP_M`] below the aircraft and the
//!   reference may sink at [`UNDERSPEED_SINK_MPS`] (about the zero-thrust glide
//!   of the short wing at 40 m/s, V / (L/D) = 40 / 7.7; CRITICAL notice, health
//!   Critical). It ends when the airspeed is back within
//!   [`UNDERSPEED_HYSTERESIS_MPS`] of its target with throttle to spare, and the
//!   aircraft holds the altitude it has then. It is the protection for thrust
//!   that is there but not enough; a lost engine is the next item's.
//! - **Engine failure** ([`crate::pilot::protection::energy`]): the applied throttle
//!   ([`Observation::throttle_applied`], ESC telemetry) stays more than
//!   [`crate::pilot::protection::energy::ENGINE_GAP`] below what the commands should have produced
//!   for [`crate::pilot::protection::energy::ENGINE_DWELL_S`]. CRITICAL notice "Engine failure:
//!   ...", health Critical; the reference becomes the steady flight on the thrust
//!   still delivered (zero: a glide) at the glide's airspeed (at least
//!   `STALL_MARGIN` x stall), sinking at that path's rate, and the altitude target
//!   is not held (WARNING "Altitude not held: ..."). Where the glide goes and how
//!   it ends (the morph to the best-glide shape, the speed, the turn to home or a
//!   rally point in reach, the forced landing) is [`glide`]'s. The
//!   throttle is commanded full, so a restart shows; when the engine delivers
//!   again for the same dwell the reference returns to the targets (NOTICE).
//!   The underspeed protection stands aside while the engine is failed.
//! - **Angle-of-attack limiter** ([`crate::pilot::protection::energy::limit_elevator`]): out of
//!   thrust (the engine failed, or underspeed) every
//!   controller output, fallbacks included, has its elevator kept on the
//!   nose-down side of the law that holds alpha at the stall angle less
//!   [`crate::pilot::protection::energy::ALPHA_MARGIN_RAD`].
//!
//! - **Turbulence** ([`gust`]): sensed from the measured angle of attack's
//!   variance; the airspeed target gets a gust margin, the turbulence
//!   penetration speed of the gust measured.
//!
//! `STALL_PREVENTION` (ArduPlane's name, default 1) set to 0 turns off the
//! underspeed descent, the glide reference, the gust margin and the angle-of-attack limiter; the
//! engine failure is still detected and announced, and the reference then keeps
//! to the targets, holding the last trim where none exists.
//!

pub mod energy;
pub mod glide;
pub mod gust;
pub mod servo;

use super::*;

/// The watches on the controller, the engine, the elevator, the morph actuator and the airspeed.
pub(in crate::pilot) struct Protection {
    /// Controller samples in a row without any QP solution.
    pub(in crate::pilot) unsolved_run: u64,
    /// The controller emergency (switch to LQR) was declared.
    pub(in crate::pilot) emergency: bool,
    /// Measured xi at the last step, and how long it has stayed put against its command.
    pub(in crate::pilot) last_xi: f64,
    pub(in crate::pilot) morph_stalled_s: f64,
    pub(in crate::pilot) morph_jammed: bool,
    /// Trading altitude for airspeed (stall protection).
    pub(in crate::pilot) underspeed: bool,
    /// The applied throttle against the commands.
    pub(in crate::pilot) engine: EngineMonitor,
    pub(in crate::pilot) elevator_watch: crate::pilot::protection::servo::ElevatorMonitor,
    /// The engine-out glide's plan ([`glide`]).
    pub(in crate::pilot) glide: glide::GlideState,
    /// Turbulence sensed and the gust margin ([`gust`]).
    pub(in crate::pilot) gust: gust::GustWatch,
}

impl Autopilot {
    /// Counts samples without a QP solution and declares the controller emergency
    /// after `CTRL_FB_MAX` of them in a row: the LQR takes over (it solves no QP).
    pub(super) fn watch_controller(&mut self, status: SolveStatus) {
        let unsolved = matches!(status, SolveStatus::Fallback(FallbackLevel::ShiftedPlan | FallbackLevel::Trim));
        self.protection.unsolved_run = if unsolved { self.protection.unsolved_run + 1 } else { 0 };
        let limit = self.params.read(names::CTRL_FB_MAX) as u64;
        if limit == 0 || self.protection.unsolved_run < limit || self.protection.emergency {
            return;
        }
        self.protection.emergency = true;
        let run = self.protection.unsolved_run;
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
            if !self.protection.engine.failed() {
                self.protection.engine = EngineMonitor::new(&self.aircraft, obs.throttle_applied);
            }
            return;
        }
        match self.protection.engine.step(self.held.throttle, obs.throttle_applied, dt) {
            Some(EngineEvent::Failed { expected, applied }) => {
                // Each notice fits MAVLink's 50 characters.
                let plan = if self.stall_prevention() { "gliding" } else { "STALL_PREVENTION 0" };
                self.notify(
                    Severity::Critical,
                    format!("Engine failure: thr {:.0}% of {:.0}%, {plan}", 100.0 * applied, 100.0 * expected),
                );
                if self.stall_prevention() {
                    self.begin_glide(obs);
                }
            }
            Some(EngineEvent::Restored { applied }) => {
                self.notify(Severity::Notice, format!("Engine restored: thr {:.0}%, resuming targets", 100.0 * applied));
                self.end_glide();
            }
            None => {}
        }
    }

    /// Compares the measured elevator with the commands held (see [`crate::pilot::protection::servo`]);
    /// on a failure, morphs to the shape whose trim needs the elevator where it is.
    pub(super) fn watch_elevator(&mut self, obs: &Observation, dt: f64) {
        match self.protection.elevator_watch.step(self.held.elevator, obs.elevator_applied, dt) {
            Some(ElevatorEvent::Failed { applied_rad, .. }) => {
                self.notify(
                    Severity::Critical,
                    format!("Elevator failure: stuck at {:.1} deg, no pitch control", applied_rad.to_degrees()),
                );
                let airspeed = self.setpoints.reference().airspeed;
                match crate::pilot::protection::servo::morph_that_trims(
                    &self.aircraft,
                    airspeed,
                    obs.state.altitude,
                    applied_rad,
                    obs.xi,
                ) {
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

    /// The glide on the thrust available (see [`crate::pilot::protection::energy`]): the reference
    /// trim and the path the setpoints follow.
    pub(super) fn plan_glide(&mut self, obs: &Observation) {
        let h = obs.state.altitude;
        let Some(airspeed) = self.glide_sample(obs) else { return };
        let altitude = self.setpoints.reference().altitude;
        let available = self.protection.engine.available();
        match crate::pilot::protection::energy::reference_on_thrust(
            &self.aircraft,
            airspeed,
            altitude,
            obs.xi,
            obs.state.bank,
            available,
        ) {
            Ok(t) => {
                self.setpoints.fly_path(
                    airspeed,
                    airspeed * t.flight_path_angle.sin(),
                    h,
                    crate::pilot::protection::energy::GLIDE_ALTITUDE_BAND_M,
                );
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
            sim::TrimError::ThrustInsufficient { .. } => self.protection.engine.available(),
            _ => return,
        };
        let r = self.setpoints.reference();
        if let Ok(t) = crate::pilot::protection::energy::reference_on_thrust(
            &self.aircraft,
            r.airspeed,
            r.altitude,
            obs.xi,
            obs.state.bank,
            throttle,
        ) {
            self.setpoints.fly_path(
                r.airspeed,
                r.airspeed * t.flight_path_angle.sin(),
                obs.state.altitude,
                crate::pilot::protection::energy::GLIDE_ALTITUDE_BAND_M,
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
        if !self.protection.underspeed {
            if !(s.airspeed < protect && out_of_thrust && self.stall_prevention()) {
                return;
            }
            self.protection.underspeed = true;
            let mut settings = self.setpoints.settings().clone();
            settings.descent_rate_max_mps = settings.descent_rate_max_mps.max(UNDERSPEED_SINK_MPS);
            let _ = self.setpoints.set_settings(settings);
            self.notify(Severity::Critical, format!("Underspeed {:.1} < {protect:.1} m/s: descending", s.airspeed));
        } else if s.airspeed > self.setpoints.target_airspeed() - UNDERSPEED_HYSTERESIS_MPS && !out_of_thrust {
            self.protection.underspeed = false;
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
        let moved = (obs.xi - self.protection.last_xi).abs();
        self.protection.last_xi = obs.xi;
        let expected = self.morph_rate() * dt;
        let gap = (self.xi_command - obs.xi).abs();
        if self.protection.morph_jammed {
            if moved >= 0.5 * expected {
                self.protection.morph_jammed = false;
                self.protection.morph_stalled_s = 0.0;
                self.notify(Severity::Notice, format!("Morph actuator following again at xi {:.2}", obs.xi));
            }
            return;
        }
        if gap > MORPH_TOLERANCE && moved < 0.1 * expected {
            self.protection.morph_stalled_s += dt;
        } else {
            self.protection.morph_stalled_s = 0.0;
        }
        if self.protection.morph_stalled_s >= MORPH_STALL_S {
            self.protection.morph_jammed = true;
            self.notify(Severity::Critical, format!("Morph actuator stuck: xi {:.2}, commanded {:.2}", obs.xi, self.xi_command));
        }
    }
}

impl Autopilot {
    /// Whether the controller emergency has been declared (and not cleared by the operator).
    pub fn controller_emergency(&self) -> bool {
        self.protection.emergency
    }
    /// Whether the stall protection is trading altitude for airspeed.
    pub fn underspeed(&self) -> bool {
        self.protection.underspeed
    }
    /// Whether the engine is seen not delivering the thrust commanded.
    pub fn engine_failed(&self) -> bool {
        self.protection.engine.failed()
    }
    /// Whether the stall protections are on (`STALL_PREVENTION`).
    pub fn stall_prevention(&self) -> bool {
        self.params.read(names::STALL_PREVENTION) != 0.0
    }
    /// Whether the elevator is seen not following its commands.
    pub fn elevator_failed(&self) -> bool {
        self.protection.elevator_watch.failed()
    }
    /// Whether the morph actuator is seen not following its command.
    pub fn morph_jammed(&self) -> bool {
        self.protection.morph_jammed
    }
    /// Health as the autopilot sees it.
    pub fn health(&self) -> SystemHealth {
        if self.protection.emergency
            || self.protection.morph_jammed
            || self.protection.underspeed
            || self.protection.engine.failed()
            || self.protection.elevator_watch.failed()
            || self.battery.failsafe() != BatteryFailsafe::None
        {
            SystemHealth::Critical
        } else {
            SystemHealth::Nominal
        }
    }
}
