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
//! - LOITER: as CRUISE, circling the point of mode entry (`WP_LOITER_RAD`, clockwise).
//! - GUIDED: fly the commanded altitude and airspeed, wings level.
//! - RTL: fly the leg to home at the current altitude and the cruise airspeed
//!   `ARSPD_CRUISE`, then circle home (`WP_LOITER_RAD`).
//! - AUTO: fly the loaded mission ([`crate::mission_exec`]); refused without one.
//!   At the mission's end the aircraft circles where it ended.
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
//! (`CTRL_TYPE`), retuning them (`CTRL_*`, `RMPC_DELTA`, the limits `ALT_MIN`,
//! `ALT_MAX`, `ARSPD_MAX`) and refitting the LPV model when the reference has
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
use sim::lpv::LpvModel;
use sim::{ActuatorCommand, Aircraft, State, Trim};
use thiserror::Error;

use crate::energy::{EngineEvent, EngineMonitor};
use crate::guidance::{self, GuidanceOutput, GuidanceSettings, NavState, NavTarget, Ne};
use crate::mission_exec::{DoAction, ExecSettings, MissionExecutor};
use crate::rebuild::{BuildError, BuildRequest, BuildResult, Builder, Builds, Built, ModelSource};

use crate::control::{
    ControlContext, ControlError, Controller, ControllerKind, ControllerSettings, ControllerStats, FallbackLevel, Reference,
    SolveStatus, StateLimits, ALTITUDE_LIMIT_MARGIN_M,
};
use crate::setpoint::{SetpointError, SetpointSettings, Setpoints};
use crate::vehicle::{
    names, CommandOutcome, FlightMode, Home, Notice, ParamTable, Severity, SystemHealth, Ticket, TrackedSetpoints, VehicleCommand,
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
}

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
    home: Home,
    mission: MissionExecutor,
    /// Where LOITER circles, or RTL's leg starts; set on mode entry.
    mode_anchor: Ne,
    /// RTL has reached home and circles it.
    rtl_home_reached: bool,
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
    builder: Builder,
    /// The controller build under way, if any.
    pending: Option<PendingBuild>,
    /// Generation of the newest build request.
    generation: u64,
    next_ticket: u64,
    /// Final outcomes of commands answered InProgress, oldest first.
    outcomes: VecDeque<(Ticket, CommandOutcome)>,
}

/// A controller build under way and what waits on it.
#[derive(Debug)]
struct PendingBuild {
    generation: u64,
    kind: ControllerKind,
    settings: ControllerSettings,
    /// Operating point being refitted (airspeed, altitude); None: the current model.
    refit: Option<(f64, f64)>,
    /// Parameter writes (index, value) that take effect with the new controller.
    changes: Vec<(usize, f64)>,
    /// Commands answered InProgress that this build decides.
    waiters: Vec<Ticket>,
    /// The parameter of the newest write, for the reason of a refusal.
    label: &'static str,
    /// The operator chose the controller (`CTRL_TYPE`): a controller emergency ends with the swap.
    clears_emergency: bool,
}

/// What one request changes in the controller to build.
#[derive(Debug, Default)]
struct Change {
    kind: Option<ControllerKind>,
    settings: Option<ControllerSettings>,
    refit: Option<(f64, f64)>,
    /// The parameter write asking for it; None for a refit.
    param: Option<(usize, f64, &'static str)>,
    clears_emergency: bool,
}

impl std::fmt::Debug for Autopilot {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Autopilot").field("mode", &self.mode).field("controller", &self.controller.kind()).finish_non_exhaustive()
    }
}

fn param(params: &ParamTable, name: &'static str) -> Result<f64, AutopilotError> {
    params.get(name).ok_or(AutopilotError::MissingParam(name))
}

/// Controller settings from the `CTRL_*` parameters on top of the defaults, with the
/// altitude state limits following the setpoint limits (the paper's 0..5005 m box is
/// for its single trim point, not for a vehicle that climbs) and the alpha limit
/// `CTRL_STALL_MRG` below the stall angle (`CTRL_LIMITS` = 1: the paper's box;
/// `STALL_PREVENTION` = 0: no stall-derived bound, the fits' 12 deg).
fn controller_settings(params: &ParamTable) -> Result<ControllerSettings, AutopilotError> {
    let mut s = ControllerSettings {
        sample_time_s: param(params, "CTRL_TS")?,
        horizon: param(params, "CTRL_HORIZON")? as usize,
        state_weight: [
            param(params, "CTRL_Q_V")?,
            param(params, "CTRL_Q_ALPHA")?,
            param(params, "CTRL_Q_THETA")?,
            param(params, "CTRL_Q_Q")?,
            param(params, "CTRL_Q_H")?,
        ],
        input_weight: [param(params, "CTRL_R_ELEV")?, param(params, "CTRL_R_THR")?],
        delta: param(params, "RMPC_DELTA")?,
        state_limits: if param(params, names::CTRL_LIMITS)? == 1.0 {
            StateLimits::Paper
        } else if param(params, names::STALL_PREVENTION)? == 0.0 {
            StateLimits::Unprotected
        } else {
            StateLimits::Aircraft
        },
        stall_margin_deg: param(params, names::CTRL_STALL_MRG)?,
        ..ControllerSettings::default()
    };
    s.limits.altitude_m = [
        (param(params, names::ALT_MIN)? - ALTITUDE_LIMIT_MARGIN_M).max(0.0),
        param(params, names::ALT_MAX)? + ALTITUDE_LIMIT_MARGIN_M,
    ];
    s.limits.airspeed_mps[1] = s.limits.airspeed_mps[1].max(param(params, names::ARSPD_MAX)? + 5.0);
    s.validate()?;
    Ok(s)
}

fn setpoint_settings(params: &ParamTable) -> Result<SetpointSettings, AutopilotError> {
    let climb = param(params, "CLMB_RATE_MAX")?;
    let s = SetpointSettings {
        altitude_min_m: param(params, names::ALT_MIN)?,
        altitude_max_m: param(params, names::ALT_MAX)?,
        airspeed_min_mps: param(params, names::ARSPD_MIN)?,
        airspeed_max_mps: param(params, names::ARSPD_MAX)?,
        stall_margin: param(params, "STALL_MARGIN")?,
        climb_rate_max_mps: climb,
        descent_rate_max_mps: climb,
        acceleration_max_mps2: param(params, "ARSPD_RATE_MAX")?,
        ..SetpointSettings::default()
    };
    s.validate()?;
    Ok(s)
}

impl Autopilot {
    /// An autopilot holding the trim `initial` in CRUISE, with the parameters `params`.
    pub fn new(aircraft: Aircraft, params: ParamTable, initial: &Trim) -> Result<Self, AutopilotError> {
        let settings = controller_settings(&params)?;
        let setpoints = Setpoints::new(setpoint_settings(&params)?, initial.state.altitude, initial.state.airspeed)?;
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
            home: Home::default(),
            mission: MissionExecutor::new(Home::default().tangent_plane()),
            mode_anchor: Ne::default(),
            rtl_home_reached: false,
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
            builder: Builder::new(aircraft_for_builder, Builds::Inline),
            pending: None,
            generation: 0,
            next_ticket: 0,
            outcomes: VecDeque::new(),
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

    /// Whether the morph actuator is seen not following its command.
    pub fn morph_jammed(&self) -> bool {
        self.morph_jammed
    }

    /// Health as the autopilot sees it.
    pub fn health(&self) -> SystemHealth {
        if self.emergency || self.morph_jammed || self.underspeed || self.engine.failed() {
            SystemHealth::Critical
        } else {
            SystemHealth::Nominal
        }
    }

    /// Home: the origin of the north-east plane positions live on, and where RTL flies.
    pub fn home(&self) -> &Home {
        &self.home
    }

    /// Moves home (the plant's north/east must be relative to the same point).
    pub fn set_home(&mut self, home: Home) {
        self.home = home;
        self.mission.set_home(home.tangent_plane());
    }

    /// Loads `mission` after checking it against the setpoint limits. In AUTO the new
    /// mission starts at item 0 at the next step; otherwise it waits for AUTO.
    pub fn set_mission(&mut self, mission: Mission) -> CommandOutcome {
        let limits = self.params.setpoint_limits().mission_limits();
        if let Err(e) = mission.validate(&limits) {
            return CommandOutcome::denied(format!("Mission refused: {e}"));
        }
        self.mission.set_mission(mission);
        if self.mode == FlightMode::Auto {
            // Restart from here; an empty mission loiters here.
            let nav = self.last_nav;
            self.mission.start(&nav);
        }
        CommandOutcome::Accepted
    }

    /// Makes item `seq` current (MISSION_SET_CURRENT); in AUTO it is flown at once.
    pub fn set_current_item(&mut self, seq: u16) -> CommandOutcome {
        if self.mission.set_current_item(seq) {
            CommandOutcome::Accepted
        } else {
            CommandOutcome::denied(format!("no mission item {seq} ({} items)", self.mission.mission().items.len()))
        }
    }

    pub fn mission(&self) -> &Mission {
        self.mission.mission()
    }

    /// The current mission item (MISSION_CURRENT), 0 without a mission.
    pub fn current_item(&self) -> u16 {
        self.mission.current_item()
    }

    /// The next "mission item reached" event (MISSION_ITEM_REACHED), oldest first.
    pub fn poll_reached(&mut self) -> Option<u16> {
        self.mission.poll_reached()
    }

    /// The last guidance output (None when flying wings level).
    pub fn guidance(&self) -> Option<&GuidanceOutput> {
        self.guidance.as_ref()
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

    /// Answers one command. The state changes only when the answer is Accepted.
    pub fn command(&mut self, command: VehicleCommand, obs: &Observation) -> CommandOutcome {
        match command {
            VehicleCommand::SetMode(mode) => self.set_mode(mode, obs),
            VehicleCommand::Arm { arm: true, .. } => CommandOutcome::Accepted,
            VehicleCommand::Arm { arm: false, .. } => CommandOutcome::denied("Disarm refused: simulator starts in the air"),
            VehicleCommand::Takeoff => CommandOutcome::denied("Takeoff refused: simulator starts in the air"),
            VehicleCommand::Land => CommandOutcome::denied("Land refused: simulator starts in the air"),
            VehicleCommand::SetAltitudeAmsl { altitude_m } => {
                if !self.mode.accepts_setpoints() {
                    return CommandOutcome::denied(format!("{} ignores altitude commands", self.mode));
                }
                match self.setpoints.set_altitude(&self.aircraft, altitude_m, obs.xi, self.xi_command) {
                    Ok(()) => CommandOutcome::Accepted,
                    Err(e) => CommandOutcome::denied(format!("Altitude refused: {e}")),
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
        }
    }

    /// The ground-link failsafe (`FS_GCS_ENABLE`): on loss, continue, RTL or
    /// LOITER, and say so; on recovery, say so and stay in the failsafe mode
    /// (as ArduPilot does: the operator takes the aircraft back explicitly).
    fn ground_link(&mut self, lost: bool, obs: &Observation) -> CommandOutcome {
        if !lost {
            self.notify(Severity::Notice, "GCS link regained".into());
            return CommandOutcome::Accepted;
        }
        let action = match self.params.get(names::FS_GCS_ENABLE).unwrap_or(0.0) as u8 {
            1 => Some(FlightMode::Rtl),
            2 => Some(FlightMode::Loiter),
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
            None => self.notify(Severity::Warning, "GCS link lost: continuing (FS_GCS_ENABLE = 0)".into()),
        }
        CommandOutcome::Accepted
    }

    fn set_xi(&mut self, xi: f64, obs: &Observation) -> CommandOutcome {
        if !(xi.is_finite() && (0.0..=1.0).contains(&xi)) {
            return CommandOutcome::denied(format!("Morph refused: xi {xi} outside [0, 1]"));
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

    fn set_mode(&mut self, mode: FlightMode, obs: &Observation) -> CommandOutcome {
        self.mode_anchor = Ne::new(obs.state.north, obs.state.east);
        match mode {
            FlightMode::Auto => {
                if self.mission.mission().items.is_empty() {
                    return CommandOutcome::failed("AUTO refused: no mission loaded");
                }
                self.mission.start(&nav_state(&obs.state));
            }
            FlightMode::Rtl => {
                self.rtl_home_reached = false;
                let cruise = self.params.get(names::ARSPD_CRUISE).unwrap_or(40.0);
                let altitude = self.setpoints.target_altitude();
                if let Err(e) = self.setpoints.set_airspeed(&self.aircraft, cruise, obs.xi, self.xi_command) {
                    return CommandOutcome::denied(format!("RTL refused: {e}"));
                }
                // Come home at the height flown now.
                let _ = self.setpoints.set_altitude(&self.aircraft, altitude, obs.xi, self.xi_command);
            }
            m if m.is_hold() => {
                // Hold the altitude flown now, if it is a legal target (else keep the target).
                let _ = self.setpoints.set_altitude(&self.aircraft, obs.state.altitude, obs.xi, self.xi_command);
            }
            _ => {}
        }
        // The bridge announces mode changes (whatever caused them); no notice here.
        self.mode = mode;
        CommandOutcome::Accepted
    }

    fn set_param(&mut self, index: usize, value: f64, obs: &Observation) -> CommandOutcome {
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
        let (wanted_kind, wanted_settings) = match &self.pending {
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
            } else if self.emergency {
                // The operator has chosen the controller: the emergency is theirs to judge now.
                self.emergency = false;
                self.notify(Severity::Notice, "Controller emergency cleared by CTRL_TYPE".into());
            }
        } else if name.starts_with("CTRL_")
            || name == "RMPC_DELTA"
            || name == names::ALT_MIN
            || name == names::ALT_MAX
            || name == names::ARSPD_MAX
        {
            let settings = match controller_settings(&trial) {
                Ok(s) => s,
                Err(e) => return CommandOutcome::denied(format!("{name} refused: {e}")),
            };
            if settings != *wanted_settings {
                change.settings = Some(settings);
            }
        }
        if let Err(e) = setpoint_settings(&trial) {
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
        match setpoint_settings(&committed).map(|s| self.setpoints.set_settings(s)) {
            Ok(Ok(())) => {}
            Ok(Err(e)) => return CommandOutcome::denied(format!("{name} refused: {e}")),
            Err(e) => return CommandOutcome::denied(format!("{name} refused: {e}")),
        }
        self.params = committed;
        CommandOutcome::Accepted
    }

    /// The parameters as they will be once the build under way is swapped in.
    fn wanted_params(&self) -> ParamTable {
        let mut params = self.params.clone();
        for &(i, v) in self.pending.iter().flat_map(|p| &p.changes) {
            let _ = params.set(i, v);
        }
        params
    }

    /// Asks for a controller with `change` applied to the one flying (or to the
    /// build under way, which this request supersedes). Inline, the build is done
    /// and decided here; threaded, a parameter write is answered InProgress.
    fn request_build(&mut self, change: Change) -> CommandOutcome {
        let mut p = self.pending.take().unwrap_or_else(|| PendingBuild {
            generation: 0,
            kind: self.controller.kind(),
            settings: self.settings.clone(),
            refit: None,
            changes: Vec::new(),
            waiters: Vec::new(),
            label: "",
            clears_emergency: false,
        });
        if let Some(kind) = change.kind {
            p.kind = kind;
        }
        if let Some(settings) = change.settings {
            p.settings = settings;
        }
        if change.refit.is_some() {
            p.refit = change.refit;
        }
        p.clears_emergency |= change.clears_emergency;
        let threaded = self.builder.builds() == Builds::Threaded;
        let mut ticket = None;
        if let Some((index, value, name)) = change.param {
            p.changes.push((index, value));
            p.label = name;
            if threaded {
                let t = Ticket(self.next_ticket);
                self.next_ticket += 1;
                p.waiters.push(t);
                ticket = Some(t);
            }
        }
        self.generation += 1;
        p.generation = self.generation;
        let model = match p.refit {
            Some((airspeed_mps, altitude_m)) => ModelSource::Refit { airspeed_mps, altitude_m },
            None => ModelSource::Fitted(Box::new(self.lpv.clone())),
        };
        // A refit alone may fall back to the MPC; a write asked for its controller.
        let mpc_fallback = p.changes.is_empty();
        let request = BuildRequest { generation: p.generation, kind: p.kind, settings: p.settings.clone(), model, mpc_fallback };
        self.pending = Some(p);
        match (self.builder.submit(request), ticket) {
            (Some(result), _) => match self.finish_build(result) {
                Some(Err(reason)) => CommandOutcome::denied(reason),
                _ => CommandOutcome::Accepted,
            },
            (None, Some(ticket)) => CommandOutcome::InProgress { ticket },
            (None, None) => CommandOutcome::Accepted,
        }
    }

    /// Takes the builds finished since the last sample.
    fn collect_builds(&mut self) {
        while let Some(result) = self.builder.poll() {
            self.finish_build(result);
        }
    }

    /// Swaps a finished build in, or says why not, and answers the commands that
    /// waited on it. None for a result a newer request superseded.
    fn finish_build(&mut self, result: BuildResult) -> Option<Result<(), String>> {
        let current = self.pending.as_ref().map(|p| p.generation);
        if current != Some(result.generation) && !matches!(result.result, Err(BuildError::Stopped)) {
            return None;
        }
        let p = self.pending.take()?;
        let decided = match result.result {
            Ok(built) => {
                self.swap_in(&p, built);
                Ok(())
            }
            Err(e) if p.changes.is_empty() => {
                let text = match &e {
                    BuildError::Control(_) => format!("Controller kept its model: {e}"),
                    _ => e.to_string(),
                };
                self.notify(Severity::Warning, text);
                if let Some((airspeed, altitude)) = p.refit {
                    // Do not retry every sample: move the fit point.
                    self.lpv.airspeed = airspeed;
                    self.lpv.altitude = altitude;
                }
                Err(e.to_string())
            }
            Err(e) => Err(format!("{} refused: {e}", p.label)),
        };
        for &t in &p.waiters {
            let outcome = match &decided {
                Ok(()) => CommandOutcome::Accepted,
                Err(reason) => CommandOutcome::failed(reason.clone()),
            };
            self.outcomes.push_back((t, outcome));
        }
        Some(decided)
    }

    /// Puts a built controller in the loop with the writes that waited for it.
    fn swap_in(&mut self, p: &PendingBuild, built: Built) {
        let from = self.controller.kind();
        for &(i, v) in &p.changes {
            let _ = self.params.set(i, v);
        }
        if let Ok(s) = setpoint_settings(&self.params) {
            // Checked when the writes were made.
            let _ = self.setpoints.set_settings(s);
        }
        self.settings = p.settings.clone();
        self.lpv = built.lpv;
        let kind = built.controller.kind();
        self.replace_controller(built.controller);
        if let Some(why) = built.fell_back {
            self.notify(Severity::Warning, why);
        } else if kind != from {
            self.notify(Severity::Notice, format!("Controller {}", kind.as_str().to_uppercase()));
        }
        if p.clears_emergency && self.emergency {
            self.emergency = false;
            self.notify(Severity::Notice, "Controller emergency cleared by CTRL_TYPE".into());
        }
    }

    /// Drops the build under way; the commands waiting on it fail with `reason`.
    fn drop_pending(&mut self, reason: &str) {
        if let Some(p) = self.pending.take() {
            for &t in &p.waiters {
                self.outcomes.push_back((t, CommandOutcome::failed(format!("{} refused: {reason}", p.label))));
            }
        }
    }

    fn replace_controller(&mut self, controller: Controller) {
        let old = self.controller.stats();
        self.retired_stats.failures += old.failures;
        self.retired_stats.fallbacks += old.fallbacks;
        self.retired_stats.solves += old.solves;
        self.controller = controller;
        self.controller.set_solver_fault(self.solver_fault);
        self.unsolved_run = 0;
        // Run the new controller at the next step.
        self.tick = 0;
    }

    /// Re-fits the LPV model at the reference when it has moved far from the fit
    /// point (or from the point a refit under way is for).
    fn reschedule(&mut self) {
        let r = self.setpoints.reference();
        let (airspeed, altitude) = self.pending.as_ref().and_then(|p| p.refit).unwrap_or((self.lpv.airspeed, self.lpv.altitude));
        if (r.airspeed - airspeed).abs() < REFIT_AIRSPEED_MPS && (r.altitude - altitude).abs() < REFIT_ALTITUDE_M {
            return;
        }
        self.request_build(Change { refit: Some((r.airspeed, r.altitude)), ..Change::default() });
    }

    /// Bank limit now, rad: `ROLL_LIMIT_DEG`, the airframe's limit and the stall
    /// margin's load factor at the reference, for the shortest wing in play.
    pub fn bank_limit(&self, obs: &Observation) -> f64 {
        let roll_limit = self.params.get(names::ROLL_LIMIT_DEG).unwrap_or(45.0).to_radians();
        let r = self.setpoints.reference();
        let xi = obs.xi.min(self.xi_command).clamp(0.0, 1.0);
        let airspeed = r.airspeed.min(obs.state.airspeed).max(1.0);
        let cl_level = sim::stall::level_lift_coefficient(&self.aircraft, airspeed, r.altitude, xi);
        let margin = self.setpoints.settings().stall_margin;
        let ratio = margin * margin * cl_level / self.aircraft.aero.cl_max;
        let stall_bank = if ratio < 1.0 { ratio.acos() } else { 0.0 };
        roll_limit.min(self.aircraft.bank_max()).min(stall_bank)
    }

    fn guidance_settings(&self, obs: &Observation) -> GuidanceSettings {
        let d = GuidanceSettings::default();
        GuidanceSettings {
            period_s: self.params.get(names::NAVL1_PERIOD).unwrap_or(d.period_s),
            damping: self.params.get(names::NAVL1_DAMPING).unwrap_or(d.damping),
            bank_limit_rad: self.bank_limit(obs),
        }
    }

    /// Where the mode wants to fly (None: wings level), applying mission actions.
    fn nav_target(&mut self, obs: &Observation, bank_limit: f64) -> Option<NavTarget> {
        let loiter_radius = self.params.get(names::WP_LOITER_RAD).unwrap_or(400.0);
        // The tightest circle the bank limit allows (5 deg floor: a circle is flown
        // even where the stall margin leaves almost no bank), with 10 % to spare.
        let min_radius = 1.1 * guidance::min_turn_radius(obs.state.airspeed, bank_limit.max(5f64.to_radians()));
        let nav = nav_state(&obs.state);
        match self.mode {
            FlightMode::Loiter => {
                Some(NavTarget::Loiter { center: self.mode_anchor, radius_m: loiter_radius.max(min_radius), clockwise: true })
            }
            FlightMode::Rtl => {
                let home = Ne::default();
                let radius = self.params.get(names::WP_RADIUS).unwrap_or(90.0);
                if !self.rtl_home_reached && crate::mission_exec::passed(self.mode_anchor, home, nav.position, radius) {
                    self.rtl_home_reached = true;
                    self.notify(Severity::Info, "RTL: home reached, loitering".into());
                }
                Some(if self.rtl_home_reached {
                    NavTarget::Loiter { center: home, radius_m: loiter_radius.max(min_radius), clockwise: true }
                } else {
                    NavTarget::Leg { from: self.mode_anchor, to: home }
                })
            }
            FlightMode::Auto => {
                let settings = ExecSettings {
                    acceptance_radius_m: self.params.get(names::WP_RADIUS).unwrap_or(90.0),
                    loiter_radius_m: loiter_radius,
                    min_radius_m: min_radius,
                    ..ExecSettings::default()
                };
                let was_complete = self.mission.is_complete();
                let step = self.mission.step(&nav, obs.time_s, &settings);
                if let Some(altitude) = step.altitude_m {
                    if let Err(e) = self.setpoints.set_altitude(&self.aircraft, altitude, obs.xi, self.xi_command) {
                        self.notify(Severity::Warning, format!("Item {} altitude refused: {e}", self.mission.current_item()));
                    }
                }
                if let Some(action) = step.action {
                    self.apply_action(action, obs);
                }
                if self.mission.is_complete() && !was_complete {
                    self.notify(Severity::Info, "Mission complete: loitering".into());
                }
                Some(step.target)
            }
            FlightMode::Fbwb | FlightMode::Cruise | FlightMode::Guided => None,
        }
    }

    fn apply_action(&mut self, action: DoAction, obs: &Observation) {
        let refused = match action {
            DoAction::ChangeSpeed { airspeed_mps } => {
                self.setpoints.set_airspeed(&self.aircraft, airspeed_mps, obs.xi, self.xi_command).err().map(|e| e.to_string())
            }
            DoAction::ChangeAltitude { altitude_m } => {
                self.setpoints.set_altitude(&self.aircraft, altitude_m, obs.xi, self.xi_command).err().map(|e| e.to_string())
            }
            DoAction::SetMorph { xi } => self.set_xi(xi, obs).reason().map(str::to_owned),
        };
        if let Some(why) = refused {
            self.notify(Severity::Warning, format!("Mission action refused: {why}"));
        }
    }

    /// One integration step of `dt` s: moves the reference, runs the lateral
    /// guidance and, when its sample is due, the controller, and returns the
    /// actuator command to hold.
    pub fn step(&mut self, obs: &Observation, dt: f64) -> PilotOutput {
        self.watch_engine(obs, dt);
        self.setpoints.step(dt);
        self.last_nav = nav_state(&obs.state);
        let settings = self.guidance_settings(obs);
        self.guidance =
            self.nav_target(obs, settings.bank_limit_rad).map(|t| guidance::guide(&settings, &nav_state(&obs.state), &t));
        self.held.bank = self.guidance.map_or(0.0, |g| g.bank_command);
        self.ticks_per_sample = ((self.controller.sample_time_s() / dt).round() as u64).max(1);
        let due = self.tick % self.ticks_per_sample == 0;
        self.tick += 1;
        if due {
            let protect = self.stall_prevention();
            let gliding = protect && self.engine.failed();
            if gliding {
                self.plan_glide(obs);
            } else if self.setpoints.on_path() {
                self.setpoints.end_path();
            }
            if !self.engine.failed() {
                self.watch_airspeed(obs);
            }
            self.collect_builds();
            self.reschedule();
            match self.setpoints.trim(&self.aircraft, obs.xi, obs.state.bank) {
                _ if gliding => {}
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
            if matches!(out.status, SolveStatus::Fallback(_)) && !matches!(self.status, SolveStatus::Fallback(_)) {
                self.notify(Severity::Warning, format!("Controller fallback: {:?}", out.status));
            }
            self.status = out.status;
            self.watch_controller(out.status);
        }
        self.watch_morph(obs, dt);
        self.held.xi = self.xi_command;
        PilotOutput { command: self.held, ran_controller: due, status: self.status }
    }

    /// Counts samples without a QP solution and declares the controller emergency
    /// after `CTRL_FB_MAX` of them in a row: the LQR takes over (it solves no QP).
    fn watch_controller(&mut self, status: SolveStatus) {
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
    fn watch_engine(&mut self, obs: &Observation, dt: f64) {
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

    /// The glide on the thrust available (see [`crate::energy`]): the reference
    /// trim and the path the setpoints follow.
    fn plan_glide(&mut self, obs: &Observation) {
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
    fn fly_available_path(&mut self, obs: &Observation, e: &sim::TrimError) {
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
    fn watch_airspeed(&mut self, obs: &Observation) {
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
            if let Ok(settings) = setpoint_settings(&self.params) {
                let _ = self.setpoints.set_settings(settings);
            }
            let _ = self.setpoints.set_altitude(&self.aircraft, s.altitude, obs.xi, self.xi_command);
            self.notify(Severity::Notice, format!("Airspeed recovered: holding {:.0} m", s.altitude));
            return;
        }
        let floor = self.setpoints.settings().altitude_min_m;
        let target = (s.altitude - UNDERSPEED_STEP_M).max(floor);
        // Refused only at ALT_MIN's floor or outside the envelope: the target stays.
        let _ = self.setpoints.set_altitude(&self.aircraft, target, obs.xi, self.xi_command);
    }

    /// Declares the morph actuator jammed when xi stays put against its command,
    /// and clears the flag when it moves again.
    fn watch_morph(&mut self, obs: &Observation, dt: f64) {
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

    /// Deviation of the observed state from the reference, for tests and displays
    /// (the reference is the trim in the turn being flown).
    pub fn deviation(&self, obs: &Observation) -> LonVector {
        obs.state.lon() - self.reference.state.lon()
    }
}

/// Position and ground velocity for the guidance (still air: the air-relative velocity).
fn nav_state(state: &State) -> NavState {
    let (vn, ve) = state.velocity_ne();
    NavState { position: Ne::new(state.north, state.east), velocity: Ne::new(vn, ve) }
}
