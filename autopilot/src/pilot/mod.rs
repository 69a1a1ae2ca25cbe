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
//!   that altitude starts, and land at home on it ([`crate::landing`]); NAV_LAND in
//!   AUTO lands the same way on the line from the previous waypoint to its point.
//! - AUTO: fly the loaded mission ([`crate::mission_exec`]); refused without one.
//!   At the mission's end the aircraft circles where it ended ([`MissionEnd::Loiter`])
//!   or, as ArduPlane, switches to RTL ([`MissionEnd::Rtl`], "Mission complete,
//!   changing mode to RTL").
//!
//! Lateral guidance ([`crate::guidance`], L1) gives the bank command. Its limit is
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
//! Failures the autopilot watches for:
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
//! - **Engine failure** ([`crate::energy`]): the applied throttle
//!   ([`Observation::throttle_applied`], ESC telemetry) stays more than
//!   [`crate::energy::ENGINE_GAP`] below what the commands should have produced
//!   for [`crate::energy::ENGINE_DWELL_S`]. CRITICAL notice "Engine failure:
//!   ...", health Critical; the reference becomes the steady flight on the thrust
//!   still delivered (zero: a glide) at the best-glide airspeed (at least
//!   `STALL_MARGIN` x stall), sinking at that path's rate, and the altitude target
//!   is not held (WARNING "Altitude not held: ..."); lateral navigation carries on. The
//!   throttle is commanded full, so a restart shows; when the engine delivers
//!   again for the same dwell the reference returns to the targets (NOTICE).
//!   The underspeed protection stands aside while the engine is failed.
//! - **Angle-of-attack limiter** ([`crate::energy::limit_elevator`]): out of
//!   thrust (the engine failed, or underspeed) every
//!   controller output, fallbacks included, has its elevator kept on the
//!   nose-down side of the law that holds alpha at the stall angle less
//!   [`crate::energy::ALPHA_MARGIN_RAD`].
//!
//! `STALL_PREVENTION` (ArduPlane's name, default 1) set to 0 turns off the
//! underspeed descent, the glide reference and the angle-of-attack limiter; the
//! engine failure is still detected and announced, and the reference then keeps
//! to the targets, holding the last trim where none exists.
//!
//! The controller runs every `CTRL_TS` seconds on the LPV model fitted at the
//! current reference; its output is held in between. Switching controllers
//! (`CTRL_TYPE`), retuning them (`CTRL_*`, `RMPC_DELTA`, the limit
//! `AIRSPEED_MAX`) and refitting the LPV model when the reference has
//! moved ([`REFIT_AIRSPEED_MPS`], [`REFIT_ALTITUDE_M`]) build a new controller
//! through [`crate::rebuild`]: inline at the request ([`Builds::Inline`], the
//! default: replayable), or on the builder's thread while the current controller
//! keeps flying ([`Builds::Threaded`], [`Autopilot::set_builds`]), swapped in at
//! the first sample after it is done. A parameter write that needs a build is
//! answered [`CommandOutcome::InProgress`] when threaded; its final outcome
//! ([`Autopilot::poll_outcome`]) is Accepted once the new controller flies, with
//! the parameter changed at that moment, or Failed with the reason, the previous
//! controller and parameter kept. Builds asked for while one is under way are
//! merged into one request (the newest controller kind, settings and operating
//! point, every write still waiting), which supersedes the older one; its outcome
//! answers every command it merged. A refit that cannot build the selected robust
//! controller builds the MPC instead and says why; one that cannot build at all
//! keeps the controller and its model.

use std::collections::VecDeque;

use missions::Mission;
use sim::dynamics::LonVector;
use sim::envelope::AltitudeEnvelope;
use sim::lpv::LpvModel;
use sim::{ActuatorCommand, Aircraft, State, Trim};
use thiserror::Error;

use crate::energy::{EngineEvent, EngineMonitor};
use crate::guidance::{self, GuidanceOutput, GuidanceSettings, NavState, NavTarget, Ne};
use crate::mission_exec::{DoAction, ExecNews, ExecSettings, MissionExecutor};
use crate::rebuild::{BuildError, BuildRequest, BuildResult, Builder, Builds, Built, ModelSource};
use crate::servo::ElevatorEvent;

use crate::control::{
    ControlContext, ControlError, Controller, ControllerKind, ControllerSettings, ControllerStats, FallbackLevel, Reference,
    SolveStatus, StateLimits,
};
use crate::setpoint::{SetpointError, SetpointSettings, Setpoints};
mod arming;
mod battery;
mod builds;
mod commands;
mod fence;
mod ground;
mod landing;
mod manual;
mod navigation;
mod protection;
mod settings;

use builds::{Change, PendingBuild};
pub use ground::TAKEOFF_COMPLETE_BAND_M;
pub use manual::{fbwa_pitch_rad, MANUAL_ROLL_RATE_RAD_S, RC_FAILSAFE_S, STABILIZE_LEVEL_TIME_S};
use navigation::{nav_state, GuidedCircle};
use settings::{altitude_range_m, controller_settings, param, setpoint_settings};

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
    status: SolveStatus,
    reference: Trim,
    notices: VecDeque<Notice>,
    /// Mission items refused while flown, for the driver (bounded like the notices).
    refused_items: VecDeque<RefusedItem>,
    home: Home,
    mission: MissionExecutor,
    /// Where LOITER circles, or RTL's leg starts; set on mode entry.
    mode_anchor: Ne,
    /// RTL has reached home and circles it.
    rtl_home_reached: bool,
    /// The point GUIDED flies to and circles.
    guided: GuidedCircle,
    /// What AUTO does after the last item.
    mission_end: MissionEnd,
    /// The last guidance step (None when flying wings level).
    guidance: Option<GuidanceOutput>,
    /// Position and velocity at the last step.
    last_nav: NavState,
    /// An injected solver fault, applied to every controller flown.
    solver_fault: bool,
    /// Controller samples in a row without any QP solution.
    unsolved_run: u64,
    /// The controller emergency (switch to LQR) was declared.
    emergency: bool,
    /// Measured xi at the last step, and how long it has stayed put against its command.
    last_xi: f64,
    morph_stalled_s: f64,
    morph_jammed: bool,
    /// Trading altitude for airspeed (stall protection).
    underspeed: bool,
    /// The applied throttle against the commands.
    engine: EngineMonitor,
    elevator_watch: crate::servo::ElevatorMonitor,
    /// The battery monitor and its failsafe.
    battery: crate::battery::BatteryMonitor,
    builder: Builder,
    /// The controller build under way, if any.
    pending: Option<PendingBuild>,
    /// The writes made while it is under way, merged into the build that follows it.
    queued: Option<PendingBuild>,
    /// Generation of the newest build request.
    generation: u64,
    next_ticket: u64,
    /// Final outcomes of commands answered InProgress, oldest first.
    outcomes: VecDeque<(Ticket, CommandOutcome)>,
    /// The motor is armed (an air start is armed; a ground start is not).
    armed: bool,
    /// TAKEOFF mode's climb-out, until the controller takes over.
    takeoff: Option<ground::TakeoffRun>,
    /// AUTO's NAV_TAKEOFF levelled off: the item completes at this altitude, m AMSL.
    takeoff_item_altitude_m: Option<f64>,
    /// The geofence and rally points.
    geofence: fence::GeofenceState,
    /// Where RTL flies (home or a rally point); set on mode entry.
    rtl: fence::RtlTarget,
    /// RC overrides from the ground stations.
    rc: crate::rc::RcInput,
    /// An out-of-range override has been announced.
    rc_range_reported: bool,
    /// Time in a manual mode in the air without RC input, s.
    rc_lost_s: f64,
    /// The elevator at centred stick in MANUAL, rad: the start trim's.
    elevator_trim_rad: f64,
    /// A landing under way, from the approach to the rollout.
    landing: Option<landing::LandingRun>,
    /// AUTOLAND's final approach fix (north, east of home, m).
    autoland_fix: Option<Ne>,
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
        let Built { controller, lpv, fell_back } = crate::rebuild::build(&request, &aircraft)?;
        let ticks_per_sample = 1;
        let aircraft_for_engine = aircraft.clone();
        let aircraft_for_builder = aircraft.clone();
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
                bank: initial.state.bank,
            },
            status: SolveStatus::NotRun,
            reference: *initial,
            notices: VecDeque::new(),
            refused_items: VecDeque::new(),
            home: Home::default(),
            mission: MissionExecutor::new(Home::default().tangent_plane()),
            mode_anchor: Ne::default(),
            rtl_home_reached: false,
            guided: GuidedCircle::default(),
            mission_end: MissionEnd::default(),
            guidance: None,
            last_nav: nav_state(&initial.state),
            solver_fault: false,
            unsolved_run: 0,
            emergency: false,
            last_xi: initial.xi,
            morph_stalled_s: 0.0,
            morph_jammed: false,
            underspeed: false,
            engine: EngineMonitor::new(&aircraft_for_engine, initial.controls.throttle),
            elevator_watch: crate::servo::ElevatorMonitor::new(&aircraft_for_engine, initial.controls.elevator),
            battery: crate::battery::BatteryMonitor::default(),
            builder: Builder::new(aircraft_for_builder, Builds::Inline),
            pending: None,
            queued: None,
            generation: 0,
            next_ticket: 0,
            outcomes: VecDeque::new(),
            armed: true,
            takeoff: None,
            takeoff_item_altitude_m: None,
            geofence: fence::GeofenceState::default(),
            rtl: fence::RtlTarget::default(),
            rc: crate::rc::RcInput::default(),
            rc_range_reported: false,
            rc_lost_s: 0.0,
            elevator_trim_rad: initial.controls.elevator,
            landing: None,
            autoland_fix: None,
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

    /// Where controller builds run from now on. A build under way is dropped
    /// (its commands are answered Failed): call this before flying.
    pub fn set_builds(&mut self, builds: Builds) {
        if builds != self.builder.builds() {
            self.drop_pending("controller builder replaced");
            self.builder = Builder::new(self.aircraft.clone(), builds);
        }
    }

    pub fn builds(&self) -> Builds {
        self.builder.builds()
    }

    /// Whether a controller build is under way.
    pub fn building(&self) -> bool {
        self.pending.is_some()
    }

    /// The next final outcome of a command answered [`CommandOutcome::InProgress`].
    pub fn poll_outcome(&mut self) -> Option<(Ticket, CommandOutcome)> {
        self.outcomes.pop_front()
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
        self.params.get(names::MORPH_RATE).unwrap_or(1.0 / 30.0)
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

    /// Whether the controller emergency has been declared (and not cleared by the operator).
    pub fn controller_emergency(&self) -> bool {
        self.emergency
    }

    /// Whether the stall protection is trading altitude for airspeed.
    pub fn underspeed(&self) -> bool {
        self.underspeed
    }

    /// Whether the engine is seen not delivering the thrust commanded.
    pub fn engine_failed(&self) -> bool {
        self.engine.failed()
    }

    /// Whether the stall protections are on (`STALL_PREVENTION`).
    pub fn stall_prevention(&self) -> bool {
        self.params.get(names::STALL_PREVENTION).unwrap_or(1.0) != 0.0
    }

    /// Whether the elevator is seen not following its commands.
    pub fn elevator_failed(&self) -> bool {
        self.elevator_watch.failed()
    }

    /// Whether the morph actuator is seen not following its command.
    pub fn morph_jammed(&self) -> bool {
        self.morph_jammed
    }

    /// Health as the autopilot sees it.
    pub fn health(&self) -> SystemHealth {
        let failed = self.engine.failed() || self.elevator_watch.failed() || self.battery.failsafe() != BatteryFailsafe::None;
        if self.emergency || self.morph_jammed || self.underspeed || failed {
            SystemHealth::Critical
        } else {
            SystemHealth::Nominal
        }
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
    /// guidance and, when its sample is due, the controller, and returns the
    /// actuator command to hold.
    pub fn step(&mut self, obs: &Observation, dt: f64) -> PilotOutput {
        self.watch_battery(obs);
        if let Some(out) = self.ground_step(obs) {
            // Watched from the liftoff on, from where the elevator is then.
            self.elevator_watch = crate::servo::ElevatorMonitor::new(&self.aircraft, obs.elevator_applied);
            self.tick += 1;
            return out;
        }
        if self.mode.is_manual() {
            return self.manual_step(obs, dt);
        }
        self.watch_engine(obs, dt);
        self.watch_elevator(obs, dt);
        self.setpoints.step(dt);
        self.last_nav = nav_state(&obs.state);
        self.watch_fence(obs);
        let settings = self.guidance_settings(obs);
        self.guidance =
            self.nav_target(obs, settings.bank_limit_rad).map(|t| guidance::guide(&settings, &nav_state(&obs.state), &t));
        self.held.bank = self.guidance.map_or(0.0, |g| g.bank_command);
        if let Some(out) = self.landing_step(obs) {
            return out;
        }
        self.ticks_per_sample = ((self.controller.sample_time_s() / dt).round() as u64).max(1);
        let due = self.tick % self.ticks_per_sample == 0;
        self.tick += 1;
        if due {
            let protect = self.stall_prevention();
            let gliding = protect && self.engine.failed();
            // The climb-out is flown for its airspeed: it is its own stall protection.
            let climbing = !gliding && self.climbing_out();
            if gliding {
                self.plan_glide(obs);
            } else if climbing {
                self.plan_climb_out(obs);
            } else if self.setpoints.on_path() {
                self.setpoints.end_path();
            }
            if !self.engine.failed() && !climbing {
                self.watch_airspeed(obs);
            }
            self.collect_builds();
            self.reschedule();
            match self.setpoints.trim(&self.aircraft, obs.xi, obs.state.bank) {
                _ if gliding || climbing => {}
                Ok(t) => self.reference = t,
                // Where the thrust cannot fly the reference's path, fly the path it
                // can, and move the reference along it.
                Err(e) if protect => self.fly_available_path(obs, &e),
                // Unprotected: the last trim is kept.
                Err(_) => {}
            }
            // A jammed actuator will not move: predict xi staying where it is measured.
            let (xi_command, morph_rate) = if self.morph_jammed { (obs.xi, 0.0) } else { (self.xi_command, self.morph_rate()) };
            let ctx = ControlContext {
                time_s: obs.time_s,
                state: obs.state.lon(),
                xi: obs.xi,
                xi_command,
                xi_rate_max_per_s: morph_rate,
                reference: Reference { state: self.reference.state.lon(), input: self.reference.controls.to_vector() },
            };
            let out = self.controller.step(&ctx);
            self.held.elevator = if protect && (self.engine.failed() || self.underspeed) {
                let margin = self.setpoints.settings().stall_margin;
                crate::energy::limit_elevator(
                    &self.aircraft,
                    obs.xi,
                    &obs.state.lon(),
                    obs.throttle_applied,
                    out.elevator,
                    margin,
                )
            } else {
                out.elevator
            };
            // A failed engine gets full throttle: what it still delivers, and a restart shows.
            self.held.throttle = if self.engine.failed() { 1.0 } else { out.throttle };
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
        obs.state.lon() - self.reference.state.lon()
    }
}
