//! Who flies the vehicle. [`Pilot::Autopilot`] is the whole autopilot (modes,
//! guidance, missions, protections, the controller `CTRL_TYPE` selects), as served.
//! [`Pilot::Bare`] is one controller holding one operating point with nothing
//! around it: the paper's experiments, where the controller alone is what is
//! measured. Both are stepped by the same [`crate::SimVehicle::step`], with the same
//! observation, schedule, faults and world; only what decides the actuator command
//! differs.
//!
//! The bare pilot regulates to the trim at the scenario's airspeed, altitude and
//! flight-path angle at the xi the airframe has (re-trimmed only when xi moves: the
//! trim is a pure function of them, remembered across the process's flights by
//! [`crate::trim_memo`]), previews the scenario's morph ramp to its
//! controller, and keeps the autopilot's angle-of-attack limiter
//! ([`autopilot::pilot::protection::energy::limit_elevator`]) for when its engine monitor sees the
//! engine failed (`STALL_PREVENTION`, `STALL_MARGIN`). It has no emergency switch to
//! the LQR, no modes and no guidance: those belong to the autopilot, and a bare
//! flight that loses its solver shows what the controller's own fallbacks do.

use autopilot::control::{
    ControlContext, Controller, ControllerKind, ControllerSettings, ControllerStats, Reference, SolveStatus,
};
use autopilot::pilot::attitude::{AttitudeLoops, LateralDemand};
use autopilot::pilot::protection::energy::EngineMonitor;
use autopilot::pilot::{Autopilot, Observation, PilotOutput};
use autopilot::vehicle::{names, CommandOutcome, ParamTable, SystemHealth, VehicleCommand};
use sim::lpv::LpvModel;
use sim::{ActuatorCommand, Aircraft, Trim};

use crate::schedule::ScheduleNow;
use crate::trim_memo::TrimMemo;

/// The operating point a bare controller holds: its reference is the trim there
/// at the current xi.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OperatingPoint {
    pub airspeed_mps: f64,
    pub altitude_m: f64,
    pub flight_path_rad: f64,
}

/// One controller at one operating point (see the module docs).
pub struct BarePilot {
    controller: Controller,
    aircraft: Aircraft,
    point: OperatingPoint,
    /// The trim at [`Self::reference_xi`].
    reference: Trim,
    reference_xi: f64,
    /// The trims at this aircraft and point, shared with the process's other flights there.
    trims: std::sync::Arc<TrimMemo>,
    tick: u64,
    held: ActuatorCommand,
    status: SolveStatus,
    engine: EngineMonitor,
    /// `STALL_PREVENTION` on and a controller that has an output to limit.
    alpha_limiter: bool,
    stall_margin: f64,
    /// The roll and yaw loops holding the wings level.
    attitude: AttitudeLoops,
}

/// Autopilot parameters a bare pilot takes from a scenario (its inner loops fly their defaults).
pub const BARE_PARAMS: [&str; 2] = [names::STALL_PREVENTION, names::STALL_MARGIN];

impl BarePilot {
    /// A bare `kind` flying `initial` (the trim at `point` and the starting xi).
    pub fn new(
        kind: ControllerKind,
        settings: &ControllerSettings,
        lpv: &LpvModel,
        aircraft: &Aircraft,
        point: OperatingPoint,
        initial: &Trim,
        params: &ParamTable,
    ) -> Result<Self, autopilot::control::ControlError> {
        let controller = Controller::new(kind, settings, lpv, aircraft)?;
        let mut pilot = Self {
            controller,
            aircraft: aircraft.clone(),
            point,
            reference: *initial,
            reference_xi: initial.xi,
            trims: TrimMemo::shared(aircraft, &point),
            tick: 0,
            held: ActuatorCommand {
                elevator: initial.controls.elevator,
                throttle: initial.controls.throttle,
                xi: initial.xi,
                aileron: 0.0,
                rudder: 0.0,
            },
            attitude: AttitudeLoops::new(params),
            status: SolveStatus::NotRun,
            engine: EngineMonitor::new(aircraft, initial.controls.throttle),
            alpha_limiter: false,
            stall_margin: 1.0,
        };
        pilot.read_params(params);
        Ok(pilot)
    }

    /// Takes `STALL_PREVENTION` and `STALL_MARGIN` from the vehicle's table.
    pub fn read_params(&mut self, params: &ParamTable) {
        self.attitude.read_params(params);
        let open_loop = self.controller.kind() == ControllerKind::OpenLoop;
        self.alpha_limiter = !open_loop && params.get(names::STALL_PREVENTION).is_some_and(|v| v != 0.0);
        if let Some(m) = params.get(names::STALL_MARGIN) {
            self.stall_margin = m;
        }
    }

    pub fn kind(&self) -> ControllerKind {
        self.controller.kind()
    }

    fn step(&mut self, obs: &Observation, dt: f64, schedule: &ScheduleNow) -> PilotOutput {
        let ticks_per_sample = ((self.controller.sample_time_s() / dt).round() as u64).max(1);
        let due = self.tick % ticks_per_sample == 0;
        self.tick += 1;
        if due {
            let ctx = ControlContext {
                time_s: obs.time_s,
                state: obs.lon(),
                xi: obs.xi,
                xi_command: schedule.xi_target,
                xi_rate_max_per_s: schedule.xi_rate_per_s.min(self.aircraft.actuators.morph_rate_max_per_s),
                reference: Reference { state: self.reference.state.lon(), input: self.reference.controls.to_vector() },
            };
            let out = self.controller.step(&ctx);
            self.held.elevator = if self.alpha_limiter && self.engine.failed() {
                autopilot::pilot::protection::energy::limit_elevator(
                    &self.aircraft,
                    obs.xi,
                    &ctx.state,
                    obs.throttle_applied,
                    out.elevator,
                    self.stall_margin,
                )
            } else {
                out.elevator
            };
            self.held.throttle = out.throttle;
            self.status = out.status;
        }
        self.held.xi = schedule.xi_command;
        (self.held.aileron, self.held.rudder) = LateralDemand::bank(0.0).fly(&mut self.attitude, &self.aircraft, obs, dt);
        PilotOutput { command: self.held, ran_controller: due, status: self.status }
    }

    /// After the world's step: the engine monitor compares what was commanded with
    /// what the engine applies, and the reference follows the airframe's xi.
    fn after_step(&mut self, obs: &Observation, sent: &ActuatorCommand, dt: f64) {
        self.engine.step(sent.throttle, obs.throttle_applied, dt);
        if obs.xi != self.reference_xi {
            // Where no trim exists at this xi the last one is kept.
            if let Some(t) = self.trims.trim(&self.aircraft, &self.point, obs.xi) {
                self.reference = t;
            }
            self.reference_xi = obs.xi;
        }
    }
}

/// Who flies the vehicle (see the module docs).
pub enum Pilot {
    Autopilot(Box<Autopilot>),
    Bare(Box<BarePilot>),
}

impl Pilot {
    pub fn autopilot(&self) -> Option<&Autopilot> {
        match self {
            Pilot::Autopilot(a) => Some(a),
            Pilot::Bare(_) => None,
        }
    }

    /// One integration step's command from the observation and the schedule's
    /// values now. The autopilot commands the morph itself; the bare pilot flies
    /// the schedule's.
    pub fn step(&mut self, obs: &Observation, dt: f64, schedule: &ScheduleNow) -> PilotOutput {
        match self {
            Pilot::Autopilot(a) => a.step(obs, dt),
            Pilot::Bare(b) => b.step(obs, dt, schedule),
        }
    }

    /// Told after the world's step what was sent and what the sensors read.
    pub fn after_step(&mut self, obs: &Observation, sent: &ActuatorCommand, dt: f64) {
        if let Pilot::Bare(b) = self {
            b.after_step(obs, sent, dt);
        }
    }

    /// A command between steps. A bare pilot takes only writes of the parameters
    /// it reads ([`BARE_PARAMS`]); the vehicle has already written them to its table.
    pub fn command(&mut self, command: VehicleCommand, obs: &Observation, params: &ParamTable) -> CommandOutcome {
        match self {
            Pilot::Autopilot(a) => a.command(command, obs),
            Pilot::Bare(b) => match command {
                VehicleCommand::SetParam { index, .. }
                    if params.descriptor(index).is_some_and(|d| BARE_PARAMS.contains(&d.name)) =>
                {
                    b.read_params(params);
                    CommandOutcome::Accepted
                }
                VehicleCommand::SetParam { index, .. } => CommandOutcome::denied(format!(
                    "{}: a bare {} flight reads only {} and the SIM_ parameters; fly a mission for the autopilot's",
                    params.descriptor(index).map_or("parameter", |d| d.name),
                    b.kind(),
                    BARE_PARAMS.join(", ")
                )),
                _ => CommandOutcome::denied(format!(
                    "a bare {} flight holds its scenario's operating point; modes and commands need a mission",
                    b.kind()
                )),
            },
        }
    }

    /// The trim the controller regulates to now.
    pub fn reference(&self) -> &Trim {
        match self {
            Pilot::Autopilot(a) => a.reference(),
            Pilot::Bare(b) => &b.reference,
        }
    }

    pub fn sample_time_s(&self) -> f64 {
        match self {
            Pilot::Autopilot(a) => a.sample_time_s(),
            Pilot::Bare(b) => b.controller.sample_time_s(),
        }
    }

    pub fn controller_kind(&self) -> ControllerKind {
        match self {
            Pilot::Autopilot(a) => a.controller_kind(),
            Pilot::Bare(b) => b.controller.kind(),
        }
    }

    pub fn controller_stats(&self) -> ControllerStats {
        match self {
            Pilot::Autopilot(a) => a.controller_stats(),
            Pilot::Bare(b) => b.controller.stats(),
        }
    }

    /// An injected solver fault: every QP solve reports failure.
    pub fn set_solver_fault(&mut self, on: bool) {
        match self {
            Pilot::Autopilot(a) => a.set_solver_fault(on),
            Pilot::Bare(b) => b.controller.set_solver_fault(on),
        }
    }

    pub fn health(&self) -> SystemHealth {
        match self {
            Pilot::Autopilot(a) => a.health(),
            Pilot::Bare(b) if b.engine.failed() => SystemHealth::Critical,
            Pilot::Bare(_) => SystemHealth::Nominal,
        }
    }

    /// The morph actuator's command now.
    pub fn xi_command(&self) -> f64 {
        match self {
            Pilot::Autopilot(a) => a.xi_command(),
            Pilot::Bare(b) => b.held.xi,
        }
    }

    pub fn braking(&self) -> bool {
        match self {
            Pilot::Autopilot(a) => a.braking(),
            Pilot::Bare(_) => false,
        }
    }
}
