//! The autopilot proper: flight modes, setpoints, the morph command and the
//! controller in the loop, driven by commands and parameters. It sees the
//! aircraft only through an [`Observation`] and answers with an actuator
//! command; the vehicle that owns the plant calls [`Autopilot::step`] every
//! integration step and [`Autopilot::command`] between steps.
//!
//! Modes:
//! - CRUISE, FBWB: hold the altitude at mode entry and the current airspeed
//!   target, wings level (so the heading too); altitude and airspeed commands
//!   replace the held values.
//! - LOITER: as CRUISE, circling the point of mode entry (`WP_LOITER_RAD`; negative
//!   counter-clockwise, as ArduPlane).
//! - GUIDED: fly to the commanded point ([`VehicleCommand::FlyTo`]) with the L1
//!   guidance and circle it (the command's radius, else `WP_LOITER_RAD`; negative
//!   counter-clockwise), at the commanded altitude and airspeed. Entered without a
//!   point it circles the point of entry at the altitude of entry, as ArduPlane.
//!   A point farther than [`crate::vehicle::GUIDED_DISTANCE_MAX_M`] from home, not
//!   finite, or at an altitude the envelope refuses is denied and nothing changes.
//! - RTL: fly the leg to home at `RTL_ALTITUDE` above home (-1: the altitude
//!   flown; one the envelope refuses keeps the altitude flown, with a warning) and
//!   the cruise airspeed `AIRSPEED_CRUISE`, then circle home (`RTL_RADIUS`, 0:
//!   `WP_LOITER_RAD`); or to the nearest rally point at its altitude ([`fence`] module docs).
//! - MANUAL, STABILIZE, FBWA: flown from the RC sticks ([`manual`]).
//! - AUTOLAND ([`FlightMode::Land`]): fly at the altitude of entry to the final
//!   approach fix, on the runway heading behind home where a 3 deg glide path from
//!   that altitude starts, and land at home on it ([`crate::pilot::landing::law`]); NAV_LAND in
//!   AUTO lands the same way on the line from the previous waypoint to its point.
//! - AUTO: fly the loaded mission ([`crate::pilot::navigation::mission`]); refused without one.
//!   At the mission's end the aircraft circles where it ended ([`MissionEnd::Loiter`])
//!   or, as ArduPlane, switches to RTL ([`MissionEnd::Rtl`], "Mission complete,
//!   changing mode to RTL").
//!
//! Lateral guidance ([`crate::pilot::navigation::l1`], L1) gives the bank command. Its limit is
//! the smaller of `ROLL_LIMIT_DEG`, the airframe's bank limit and the bank whose
//! load factor keeps the stall margin: a level turn at bank phi needs
//! C_L = C_L,level / cos(phi), so with `STALL_MARGIN` m the bank is at most
//! acos(m^2 C_L,level / C_Lmax) (the short wing at the paper's 40 m/s, 1.036 x stall,
//! can bank only 14 deg). The controller regulates to the trim in the turn the
//! aircraft is flying (its load factor included), so turns cost neither height
//! nor airspeed beyond the transient.
//!
//! The geofence is checked every step; a breach is handled by `FENCE_ACTION`
//! (RTL by default), as ArduPlane does ([`fence`] module docs).
//!
//! Failures the autopilot watches for, and what it does about them: [`protection`].
//!
//! The controller runs every `CTRL_TS` seconds on the LPV model fitted at the
//! current reference, its output held in between; rebuilding it is [`builds`]'s.

use std::collections::VecDeque;

use missions::Mission;
use sim::dynamics::LonVector;
use sim::envelope::AltitudeEnvelope;
use sim::lpv::LpvModel;
use sim::{ActuatorCommand, Aircraft, State, Trim};
use thiserror::Error;

use crate::pilot::builds::worker::{BuildError, BuildRequest, BuildResult, Builder, Builds, Built, ModelSource};
use crate::pilot::navigation::l1::{self, GuidanceOutput, GuidanceSettings, NavState, NavTarget, Ne};
use crate::pilot::navigation::mission::{DoAction, ExecNews, ExecSettings, MissionExecutor};
use crate::pilot::protection::energy::{EngineEvent, EngineMonitor};
use crate::pilot::protection::servo::ElevatorEvent;

use crate::control::{
    ControlContext, ControlError, Controller, ControllerKind, ControllerSettings, ControllerStats, FallbackLevel, Reference,
    SolveStatus, StateLimits,
};
use crate::setpoint::{SetpointError, SetpointSettings, Setpoints};
pub mod attitude;
pub mod battery;
pub mod builds;
mod commands;
pub mod fence;
pub mod landing;
pub mod manual;
pub mod morph;
pub mod navigation;
pub mod protection;
mod settings;
pub mod takeoff;

use builds::{BuildQueue, Change};
use fence::FenceRoom;
use manual::ManualRoom;
pub use manual::{fbwa_pitch_rad, MANUAL_ROLL_RATE_RAD_S, RC_FAILSAFE_S, STABILIZE_LEVEL_TIME_S};
use navigation::over_ground::{nav_state, still_air_nav_state};
use navigation::GuidedCircle;
use navigation::Navigation;
use protection::Protection;
use settings::{altitude_range_m, controller_settings, param, setpoint_settings};
pub use takeoff::TAKEOFF_COMPLETE_BAND_M;

use crate::vehicle::{
    names, BatteryFailsafe, CommandOutcome, FlightMode, Home, MissionEnd, Notice, ParamTable, Severity, SystemHealth, Ticket,
    TrackedSetpoints, VehicleCommand,
};

/// What the autopilot knows of the aircraft at one step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Observation {
    pub time_s: f64,
    pub state: State,
    /// Current morphing ratio (the morph actuator's position).
    pub xi: f64,
    /// Throttle the engine applies now, fraction 0..1 (ESC telemetry: the
    /// throttle actuator's position, which a failed engine does not follow).
    pub throttle_applied: f64,
    /// The elevator's measured position now, rad (servo position feedback, which a
    /// stuck elevator does not follow).
    pub elevator_applied: f64,
    /// Weight on the wheels: the aircraft stands or rolls on the runway.
    pub on_ground: bool,
    /// The battery monitor's reading of the propulsion pack.
    pub battery: sim::propulsion::BatteryReading,
    /// Ground velocity (GPS), north and east, m/s: the air velocity plus the wind's.
    pub ground_velocity_ne_mps: (f64, f64),
    /// Air density, kg/m^3, as the air data measure it (static pressure and outside
    /// air temperature): the day's, not the standard day's.
    pub air_density_kgpm3: f64,
    /// The inertial sensors over the last step: body rates and specific force.
    pub imu: sim::imu::ImuReading,
}

impl Observation {
    /// The state as the longitudinal laws' symmetric-flight models are written: in a
    /// banked turn the pitch is the flight path plus alpha and the pitch rate the
    /// body's less a steady coordinated turn's, q - (g / V) tan(phi) sin(phi)
    /// cos(theta), both as [`sim::trim_in_turn`]'s point-mass trim has them (the
    /// Euler pitch of a level banked turn is below alpha, and the turn's own pitch
    /// rate is not the symmetric model's q); wings level, the measured state.
    pub fn symmetric_state(&self) -> State {
        let (s, bank) = (self.state, self.state.bank);
        if bank == 0.0 || s.airspeed <= 0.0 {
            return s;
        }
        let turn_q = sim::atmosphere::G0 / s.airspeed * bank.tan() * bank.sin() * s.theta.cos();
        State { theta: s.alpha + s.flight_path_angle(), pitch_rate: s.pitch_rate - turn_q, ..s }
    }

    /// [`Self::symmetric_state`]'s longitudinal states: what the controllers are given.
    pub fn lon(&self) -> LonVector {
        self.symmetric_state().lon()
    }
}

/// A mission item the autopilot could not carry out as written (an altitude the
/// envelope refuses, an action it cannot take); the mission goes on.
#[derive(Clone, Debug, PartialEq)]
pub struct RefusedItem {
    pub seq: u16,
    pub reason: String,
}

/// Refused items kept until polled.
const REFUSED_ITEMS_MAX: usize = 64;

/// One step's result.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PilotOutput {
    pub command: ActuatorCommand,
    /// The controller ran this step (the caller times such steps).
    pub ran_controller: bool,
    pub status: SolveStatus,
}

#[derive(Debug, Error)]
pub enum AutopilotError {
    #[error("no trim at the initial condition: {0}")]
    Trim(#[from] sim::TrimError),
    #[error("LPV model: {0}")]
    Lpv(#[from] sim::lpv::LpvError),
    #[error("controller: {0}")]
    Control(#[from] ControlError),
    #[error("setpoints: {0}")]
    Setpoint(#[from] SetpointError),
    #[error("parameter {0} is missing from the table")]
    MissingParam(&'static str),
    #[error("THR_MIN {min_pct}% must be below THR_MAX {max_pct}%")]
    ThrottleLimits { min_pct: f64, max_pct: f64 },
    #[error("controller builder stopped")]
    BuilderStopped,
}

impl From<BuildError> for AutopilotError {
    fn from(e: BuildError) -> Self {
        match e {
            BuildError::Lpv(e) => Self::Lpv(e),
            BuildError::Control(e) => Self::Control(e),
            BuildError::Stopped => Self::BuilderStopped,
        }
    }
}

/// Re-fit the LPV model when the reference moves this far from the point it was fitted at.
pub const REFIT_AIRSPEED_MPS: f64 = 3.0;
pub const REFIT_ALTITUDE_M: f64 = 500.0;

/// A morph command this far from the measured xi is one the actuator should be moving toward.
pub const MORPH_TOLERANCE: f64 = 0.005;
/// How long xi may stay put against its command before the actuator is declared jammed, s.
pub const MORPH_STALL_S: f64 = 1.0;

/// Throttle command at or above which the controller is taken to be out of thrust.
pub const UNDERSPEED_THROTTLE: f64 = 0.95;
/// How far below the aircraft the altitude target is held in underspeed, m.
pub const UNDERSPEED_STEP_M: f64 = 100.0;
/// Sink rate the reference may take in underspeed, m/s.
pub const UNDERSPEED_SINK_MPS: f64 = 6.0;
/// Airspeed below the target that still ends the underspeed, m/s.
pub const UNDERSPEED_HYSTERESIS_MPS: f64 = 0.5;

/// `CTRL_TYPE` values, in order.
const CONTROLLER_BY_PARAM: [ControllerKind; 4] =
    [ControllerKind::Mpc, ControllerKind::Rmpc, ControllerKind::Tube, ControllerKind::Lqr];

/// The controller a `CTRL_TYPE` value selects.
pub fn controller_for_param(value: f64) -> Option<ControllerKind> {
    if value.fract() != 0.0 || !(0.0..CONTROLLER_BY_PARAM.len() as f64).contains(&value) {
        return None;
    }
    CONTROLLER_BY_PARAM.get(value as usize).copied()
}

/// The `CTRL_TYPE` value of a controller (open loop has none).
pub fn param_for_controller(kind: ControllerKind) -> Option<f64> {
    CONTROLLER_BY_PARAM.iter().position(|k| *k == kind).map(|i| i as f64)
}

pub struct Autopilot {
    aircraft: Aircraft,
    /// The aircraft's altitude envelope (floor to absolute ceiling), computed once.
    envelope: AltitudeEnvelope,
    params: ParamTable,
    mode: FlightMode,
    setpoints: Setpoints,
    xi_command: f64,
    settings: ControllerSettings,
    lpv: LpvModel,
    controller: Controller,
    /// Failures and fallbacks of controllers replaced since start.
    retired_stats: ControllerStats,
    tick: u64,
    ticks_per_sample: u64,
    held: ActuatorCommand,
    /// What the inner loops fly the roll and yaw axes to ([`attitude`]).
    lateral: attitude::LateralDemand,
    attitude: attitude::AttitudeLoops,
    /// FBWA's and STABILIZE's pitch loop.
    pitch: attitude::pitch::PitchController,
    status: SolveStatus,
    reference: Trim,
    notices: VecDeque<Notice>,
    home: Home,
    /// An injected solver fault, applied to every controller flown.
    solver_fault: bool,
    /// The motor is armed (an air start is armed; a ground start is not).
    armed: bool,
    /// The battery monitor and its failsafe.
    battery: battery::monitor::BatteryMonitor,
    /// TAKEOFF mode's climb-out, until the controller takes over.
    takeoff: Option<takeoff::TakeoffRun>,
    /// A landing under way, from the approach to the rollout.
    landing: Option<landing::LandingRun>,
    /// AUTOLAND's final approach fix and base leg.
    autoland: Option<landing::autoland::AutolandPlan>,
    /// Where the modes that fly somewhere are going: the mission, the mode anchors, GUIDED's point, the last guidance step.
    nav: Navigation,
    /// The watches on the controller, the engine, the elevator, the morph actuator and the airspeed.
    protection: Protection,
    /// Controller builds: the builder, the build under way and the one queued behind it, and the outcomes of the commands they answer.
    build_queue: BuildQueue,
    /// The geofence, the rally points and where RTL flies.
    fence: FenceRoom,
    /// The RC overrides and what the manual modes keep between steps.
    manual: ManualRoom,
    /// The arming checks' periodic result while disarmed.
    prearm: takeoff::PrearmState,
    /// The automatic span schedule (`MORPH_MODE` 1).
    morph: morph::MorphRoom,
}

impl std::fmt::Debug for Autopilot {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Autopilot").field("mode", &self.mode).field("controller", &self.controller.kind()).finish_non_exhaustive()
    }
}

impl Autopilot {
    /// An autopilot holding the trim `initial` in CRUISE, with the parameters `params`.
    pub fn new(aircraft: Aircraft, params: ParamTable, initial: &Trim) -> Result<Self, AutopilotError> {
        let envelope = AltitudeEnvelope::of(&aircraft);
        let settings = controller_settings(&params, &envelope)?;
        let range = altitude_range_m(&envelope, &Home::default());
        let setpoints = Setpoints::new(setpoint_settings(&params, range)?, initial.state.altitude, initial.state.airspeed)?;
        let lpv = LpvModel::fit(&aircraft, initial.state.airspeed, initial.state.altitude, 1)?.model;
        let kind = controller_for_param(param(&params, names::CTRL_TYPE)?).unwrap_or(ControllerKind::Mpc);
        // Where a robust controller cannot be built at this operating point, the MPC flies.
        let request = BuildRequest {
            generation: 0,
            kind,
            settings: settings.clone(),
            model: ModelSource::Fitted(Box::new(lpv)),
            mpc_fallback: true,
        };
        let Built { controller, lpv, fell_back } = crate::pilot::builds::worker::build(&request, &aircraft)?;
        let ticks_per_sample = 1;
        let aircraft_for_engine = aircraft.clone();
        let aircraft_for_builder = aircraft.clone();
        let morph = morph::MorphRoom::new(&aircraft, &envelope, initial.xi);
        let params_for_loops = params.clone();
        let mut pilot = Self {
            aircraft,
            envelope,
            params,
            mode: FlightMode::Cruise,
            setpoints,
            xi_command: initial.xi,
            settings,
            lpv,
            controller,
            retired_stats: ControllerStats::default(),
            tick: 0,
            ticks_per_sample,
            held: ActuatorCommand {
                elevator: initial.controls.elevator,
                throttle: initial.controls.throttle,
                xi: initial.xi,
                aileron: 0.0,
                rudder: 0.0,
            },
            lateral: attitude::LateralDemand::bank(initial.state.bank),
            attitude: attitude::AttitudeLoops::new(&params_for_loops),
            pitch: attitude::pitch::PitchController::new(&params_for_loops),
            status: SolveStatus::NotRun,
            reference: *initial,
            notices: VecDeque::new(),
            home: Home::default(),
            solver_fault: false,
            armed: true,
            battery: battery::monitor::BatteryMonitor::default(),
            takeoff: None,
            landing: None,
            autoland: None,
            nav: Navigation {
                mission: MissionExecutor::new(Home::default().tangent_plane()),
                mode_anchor: Ne::default(),
                rtl_home_reached: false,
                guided: GuidedCircle::default(),
                mission_end: MissionEnd::default(),
                guidance: None,
                last_nav: still_air_nav_state(&initial.state),
                airspeed_filtered_mps: initial.state.airspeed,
                takeoff_item_altitude_m: None,
                refused_items: VecDeque::new(),
            },
            protection: Protection {
                unsolved_run: 0,
                emergency: false,
                last_xi: initial.xi,
                morph_stalled_s: 0.0,
                morph_jammed: false,
                underspeed: false,
                engine: EngineMonitor::new(&aircraft_for_engine, initial.controls.throttle),
                elevator_watch: crate::pilot::protection::servo::ElevatorMonitor::new(
                    &aircraft_for_engine,
                    initial.controls.elevator,
                ),
                glide: Default::default(),
                gust: Default::default(),
            },
            build_queue: BuildQueue {
                builder: Builder::new(aircraft_for_builder, Builds::Inline),
                pending: None,
                queued: None,
                generation: 0,
                next_ticket: 0,
                outcomes: VecDeque::new(),
            },
            fence: FenceRoom { geofence: fence::GeofenceState::default(), rtl: fence::RtlTarget::default() },
            manual: ManualRoom {
                rc: crate::pilot::manual::rc::StickState::default(),
                rc_lost_s: 0.0,
                elevator_trim_rad: initial.controls.elevator,
            },
            prearm: takeoff::PrearmState::default(),
            morph,
        };
        pilot.sync_xi_param();
        if let Some(why) = fell_back {
            pilot.notify(Severity::Warning, why);
        }
        Ok(pilot)
    }

    pub fn mode(&self) -> FlightMode {
        self.mode
    }

    pub fn params(&self) -> &ParamTable {
        &self.params
    }

    pub fn controller_kind(&self) -> ControllerKind {
        self.controller.kind()
    }

    /// The LPV model the controller in the loop was built on.
    pub fn lpv(&self) -> &LpvModel {
        &self.lpv
    }

    /// Sample time of the controller in the loop, s.
    pub fn sample_time_s(&self) -> f64 {
        self.controller.sample_time_s()
    }

    pub fn xi_command(&self) -> f64 {
        self.xi_command
    }

    /// Morph actuator rate the parameters ask for, 1/s (the vehicle applies it to the plant).
    pub fn morph_rate(&self) -> f64 {
        self.params.read(names::MORPH_RATE)
    }

    /// The bank the roll loop flies to now, rad (MANUAL's sticks: 0).
    pub fn bank_demand_rad(&self) -> f64 {
        self.lateral.bank_rad()
    }

    /// The trim the controller currently regulates to.
    pub fn reference(&self) -> &Trim {
        &self.reference
    }

    pub fn tracked_setpoints(&self) -> TrackedSetpoints {
        TrackedSetpoints {
            altitude_amsl_m: self.setpoints.target_altitude(),
            airspeed_mps: self.setpoints.target_airspeed(),
            xi: self.xi_command,
        }
    }

    /// Solves, failures and fallbacks of every controller flown so far.
    pub fn controller_stats(&self) -> ControllerStats {
        let s = self.controller.stats();
        ControllerStats {
            solves: self.retired_stats.solves + s.solves,
            failures: self.retired_stats.failures + s.failures,
            fallbacks: self.retired_stats.fallbacks + s.fallbacks,
            fast_path: self.retired_stats.fast_path + s.fast_path,
            active_set: self.retired_stats.active_set + s.active_set,
            refuted: self.retired_stats.refuted + s.refuted,
            steps: self.retired_stats.steps + s.steps,
        }
    }

    /// Failures plus fallbacks of every controller flown so far.
    pub fn controller_failures(&self) -> u64 {
        let s = self.controller.stats();
        self.retired_stats.failures + self.retired_stats.fallbacks + s.failures + s.fallbacks
    }

    pub fn poll_notice(&mut self) -> Option<Notice> {
        self.notices.pop_front()
    }

    /// Injects (or clears) a solver fault in the controller flown now and in any
    /// controller that replaces it.
    pub fn set_solver_fault(&mut self, on: bool) {
        self.solver_fault = on;
        self.controller.set_solver_fault(on);
    }

    fn notify(&mut self, severity: Severity, text: String) {
        // A bounded queue: a flood of notices must not grow memory while nobody drains it.
        if self.notices.len() >= 64 {
            self.notices.pop_front();
        }
        self.notices.push_back(Notice { severity, text });
    }

    fn sync_xi_param(&mut self) {
        if let Some(i) = self.params.index_of(names::MORPH_XI) {
            // In range: xi commands are checked against the same [0, 1].
            let _ = self.params.set(i, self.xi_command);
        }
    }

    /// One integration step of `dt` s: moves the reference, runs the lateral
    /// guidance and, when its sample is due, the controller, then the roll and
    /// yaw inner loops, and returns the actuator command to hold.
    pub fn step(&mut self, obs: &Observation, dt: f64) -> PilotOutput {
        let mut out = self.step_outer(obs, dt);
        let (aileron, rudder) = if obs.on_ground {
            self.attitude.reset();
            (0.0, 0.0)
        } else {
            self.lateral.fly(&mut self.attitude, &self.aircraft, obs, dt)
        };
        (self.held.aileron, self.held.rudder) = (aileron, rudder);
        (out.command.aileron, out.command.rudder) = (aileron, rudder);
        out
    }

    /// [`Autopilot::step`] up to the inner loops: the elevator, throttle and
    /// morph commands, and the lateral demand in [`Self::lateral`].
    fn step_outer(&mut self, obs: &Observation, dt: f64) -> PilotOutput {
        self.watch_battery(obs);
        self.update_prearm(obs);
        self.filter_airspeed(obs, dt);
        if self.tick % self.ticks_per_sample.max(1) == 0 {
            self.schedule_morph(obs);
        }
        if let Some(out) = self.ground_step(obs) {
            // Watched from the liftoff on, from where the elevator is then.
            self.protection.elevator_watch =
                crate::pilot::protection::servo::ElevatorMonitor::new(&self.aircraft, obs.elevator_applied);
            self.tick += 1;
            return out;
        }
        if self.mode.is_manual() {
            return self.manual_step(obs, dt);
        }
        self.watch_engine(obs, dt);
        self.watch_elevator(obs, dt);
        self.setpoints.step(dt);
        self.nav.last_nav = nav_state(obs);
        self.watch_fence(obs);
        let settings = self.guidance_settings(obs);
        let target = match self.glide_nav_target(obs) {
            Some(t) => Some(t),
            None => self.nav_target(obs),
        };
        self.nav.guidance = target.map(|t| l1::guide(&settings, &nav_state(obs), &t));
        self.lateral = attitude::LateralDemand::bank(self.nav.guidance.map_or(0.0, |g| g.bank_command));
        self.unplanned_touchdown(obs);
        if let Some(out) = self.landing_step(obs, dt) {
            return self.forced_rollout(obs, out);
        }
        self.ticks_per_sample = ((self.controller.sample_time_s() / dt).round() as u64).max(1);
        let due = self.tick % self.ticks_per_sample == 0;
        self.tick += 1;
        if due {
            let protect = self.stall_prevention();
            let gliding = protect && self.protection.engine.failed();
            // The climb-out is flown for its airspeed: it is its own stall protection.
            let climbing = !gliding && self.climbing_out();
            if gliding {
                self.plan_glide(obs);
            } else if climbing {
                self.plan_climb_out(obs);
            } else if self.setpoints.on_path() {
                self.setpoints.end_path();
            }
            if !gliding && !climbing {
                self.watch_turbulence(obs);
            }
            if !self.protection.engine.failed() && !climbing {
                self.watch_airspeed(obs);
            }
            self.collect_builds();
            self.reschedule();
            // The turn's trim at the bank the roll loop is on its way to (half way from
            // the bank flown to the demand): the pull comes with the roll, not after it.
            match self.setpoints.trim(&self.aircraft, obs.xi, 0.5 * (obs.state.bank + self.lateral.bank_rad())) {
                _ if gliding || climbing => {}
                Ok(t) => self.reference = t,
                // Where the thrust cannot fly the reference's path, fly the path it
                // can, and move the reference along it.
                Err(e) if protect => self.fly_available_path(obs, &e),
                // Unprotected: the last trim is kept.
                Err(_) => {}
            }
            // A jammed actuator will not move: predict xi staying where it is measured.
            let (xi_command, morph_rate) =
                if self.protection.morph_jammed { (obs.xi, 0.0) } else { (self.xi_command, self.morph_rate()) };
            let ctx = ControlContext {
                time_s: obs.time_s,
                state: obs.lon(),
                xi: obs.xi,
                xi_command,
                xi_rate_max_per_s: morph_rate,
                reference: Reference { state: self.reference.state.lon(), input: self.reference.controls.to_vector() },
            };
            let out = self.controller.step(&ctx);
            self.held.elevator = if protect && (self.protection.engine.failed() || self.protection.underspeed) {
                let margin = self.setpoints.settings().stall_margin;
                crate::pilot::protection::energy::limit_elevator(
                    &self.aircraft,
                    obs.xi,
                    &obs.lon(),
                    obs.throttle_applied,
                    out.elevator,
                    margin,
                )
            } else {
                out.elevator
            };
            // A failed engine gets full throttle: what it still delivers, and a restart shows.
            self.held.throttle = if self.protection.engine.failed() { 1.0 } else { out.throttle };
            if let (SolveStatus::Fallback(level), false) = (out.status, matches!(self.status, SolveStatus::Fallback(_))) {
                self.notify(Severity::Warning, format!("Controller fallback: {level}"));
            }
            self.status = out.status;
            self.watch_controller(out.status);
        }
        self.watch_morph(obs, dt);
        self.held.xi = self.xi_command;
        PilotOutput { command: self.held, ran_controller: due, status: self.status }
    }

    /// Deviation of the observed state from the reference, for tests and displays
    /// (the reference is the trim in the turn being flown).
    pub fn deviation(&self, obs: &Observation) -> LonVector {
        obs.lon() - self.reference.state.lon()
    }
}
