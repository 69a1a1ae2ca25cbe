//! Longitudinal controllers of the morphing aircraft, behind one closed
//! interface ([`Controller`]) so the runner and the MAVLink autopilot can
//! switch between them at run time. See `docs/controllers.md` for the
//! formulations, the derivations of W and Omega, and measurements.
//!
//! - [`Mpc`]: the paper's condensed MPC (section 3.1) on the ZOH-discretised
//!   LPV model scheduled on the predicted xi, solved by Clarabel.
//! - [`Rmpc`]: the paper's robust MPC (section 3.2): box reachable sets by
//!   interval arithmetic, inclusion-degree cost with weight delta, shrinking
//!   horizon, and a maximum-volume RCI terminal box Omega.
//! - [`TubeMpc`]: constraint tightening on the pre-stabilised loop
//!   A + B K (Chisci, Rossiter, Zappa 2001; the tube idea of Mayne, Seron,
//!   Rakovic 2005), terminal box Omega.
//! - [`Lqr`]: LQR gain-scheduled on xi (DARE on a fine xi grid).
//! - open loop: the trim input.
//!
//! The MPC and tube MPC can be made offset-free (`disturbance.rs`): a
//! disturbance estimate moves the reference to the steady state that cancels it.
//!
//! Every `step` is allocation-free, never panics, and returns a finite input
//! inside the input limits. When a QP fails the fallback chain is: the same
//! problem with penalised slack on the state limits, then the previous plan
//! shifted by one step, then trim ([`FallbackLevel`]). A solver fault can be
//! injected ([`Controller::set_solver_fault`]) to exercise that chain.

mod active_set;
mod boxes;
mod cache;
mod common;
mod condense;
mod dare;
mod disturbance;
mod fast;
mod lqr;
mod mpc;
mod qp;
mod rmpc;
mod schedule;
mod settings;
mod sparse;
mod tube;

use std::fmt;

use serde::{Deserialize, Serialize};
use thiserror::Error;

use sim::dynamics::{InputVector, LonVector};
use sim::lpv::LpvModel;

pub use boxes::{invariance_violation, max_volume_rci, vertex_signs, RciProblem, StateBox, TerminalSet, INVARIANT_AXES};
pub use dare::{dare, spectral_radius, Gain};
pub use disturbance::OffsetFreeSettings;
pub use lqr::Lqr;
pub use mpc::Mpc;
pub use rmpc::Rmpc;
pub use schedule::{disturbance_radius, predicted_xi, Schedule, ScheduledPoint};
pub use settings::{
    altitude_limits_m, ControllerSettings, DisturbanceBound, Limits, LimitsSi, QpForm, SolverSettings, StateLimits, TerminalBox,
    TerminalWeight, WeightsSi, ALPHA_TABLE_POINTS, ALTITUDE_LIMIT_MARGIN_M, DEFAULT_STALL_MARGIN_DEG,
};
pub use tube::TubeMpc;

/// Errors building a controller. Solve outcomes are not errors (see [`SolveStatus`]).
#[derive(Debug, Error, Clone, PartialEq)]
pub enum ControlError {
    #[error("controller settings: `{field}` {reason}")]
    InvalidSettings { field: &'static str, reason: String },
    #[error("no stabilising LQR (DARE failed) at xi = {xi:.3}")]
    Riccati { xi: f64 },
    #[error("QP solver setup failed: {0}")]
    Solver(String),
    #[error("terminal set: {0}")]
    TerminalSet(String),
    /// The tube MPC's tightened input box is empty somewhere on its horizon.
    #[error("tube tightening: {0}")]
    Tightening(String),
    #[error(transparent)]
    UnknownKind(#[from] UnknownControllerKind),
}

pub use interface::controller::{ControllerKind, UnknownControllerKind};

/// The trim to regulate to (absolute values, SI).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Reference {
    pub state: LonVector,
    /// Elevator rad, throttle fraction.
    pub input: InputVector,
}

/// What a controller sees at one sample.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ControlContext {
    pub time_s: f64,
    /// Measured state [V m/s, alpha rad, theta rad, q rad/s, h m].
    pub state: LonVector,
    /// Current morphing ratio.
    pub xi: f64,
    /// Commanded morphing ratio (xi slews toward it).
    pub xi_command: f64,
    /// Morph actuator rate limit, 1/s.
    pub xi_rate_max_per_s: f64,
    /// Trim at the current xi.
    pub reference: Reference,
}

impl ControlContext {
    /// True when every number the controllers use is finite.
    pub fn is_finite(&self) -> bool {
        self.state.iter().chain(self.reference.state.iter()).chain(self.reference.input.iter()).all(|v| v.is_finite())
            && self.xi.is_finite()
    }
}

/// Which fallback produced the output.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum FallbackLevel {
    /// The QP with penalised slack on the state limits (and terminal set).
    SlackedStateLimits,
    /// The previous solved plan, shifted by the steps since it was solved.
    ShiftedPlan,
    /// The reference (trim) input.
    Trim,
}

impl fmt::Display for FallbackLevel {
    /// In words, for operators' texts.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            FallbackLevel::SlackedStateLimits => "state limits relaxed",
            FallbackLevel::ShiftedPlan => "previous plan reused",
            FallbackLevel::Trim => "trim input held",
        })
    }
}

/// How the output was obtained.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum SolveStatus {
    Solved,
    /// Clarabel's reduced-accuracy solution, used as is.
    AlmostSolved,
    Fallback(FallbackLevel),
    /// No optimisation runs in this controller (LQR, open loop).
    NotRun,
}

/// One sample's command: absolute elevator (rad) and throttle (0..1).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ControlOutput {
    pub elevator: f64,
    pub throttle: f64,
    pub status: SolveStatus,
    /// Solver iterations summed over the QPs solved this step: interior-point
    /// iterations, or rows added and dropped by the active-set method.
    pub iterations: u32,
}

/// Counters since construction.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct ControllerStats {
    /// QP solves attempted.
    pub solves: u64,
    /// QP solves that returned no usable solution.
    pub failures: u64,
    /// Steps whose output came from a fallback level.
    pub fallbacks: u64,
    /// QP solves (counted in `solves`) answered by the unconstrained optimum,
    /// which satisfied every row, without the interior-point solver.
    pub fast_path: u64,
    /// QP solves (counted in `solves`, a failed one in `failures` too) by the
    /// dense active-set method (`ControllerSettings::active_set`), without the
    /// interior-point solver.
    #[serde(default)]
    pub active_set: u64,
    /// Hard QPs of the active-set method (counted in `failures`) shown to have
    /// no solution by the last step's proof, without their solve.
    #[serde(default)]
    pub refuted: u64,
    /// Control steps of the QP controllers (MPC, tube MPC, RMPC).
    pub steps: u64,
}

impl ControllerStats {
    /// Share of the QP controllers' steps that took the fast path (0 without any).
    pub fn fast_path_share(&self) -> f64 {
        if self.steps == 0 {
            0.0
        } else {
            self.fast_path as f64 / self.steps as f64
        }
    }
}

/// The open-loop controller: holds the reference input.
#[derive(Clone, Debug)]
pub struct OpenLoop {
    limits: LimitsSi,
    ts: f64,
    fallbacks: u64,
}

impl OpenLoop {
    pub fn new(settings: &ControllerSettings) -> Result<Self, ControlError> {
        settings.validate()?;
        Ok(Self { limits: settings.limits.to_si(), ts: settings.sample_time_s, fallbacks: 0 })
    }

    pub fn step(&mut self, ctx: &ControlContext) -> ControlOutput {
        let u = ctx.reference.input;
        if u.iter().all(|v| v.is_finite()) {
            let u = self.limits.clamp_input(&u);
            ControlOutput { elevator: u[0], throttle: u[1], status: SolveStatus::NotRun, iterations: 0 }
        } else {
            self.fallbacks += 1;
            let u = common::safe_input(&self.limits, None);
            ControlOutput { elevator: u[0], throttle: u[1], status: SolveStatus::Fallback(FallbackLevel::Trim), iterations: 0 }
        }
    }
}

/// Every controller, one closed set.
#[derive(Debug)]
pub enum Controller {
    Mpc(Mpc),
    Rmpc(Rmpc),
    Tube(TubeMpc),
    Lqr(Lqr),
    OpenLoop(OpenLoop),
}

impl Controller {
    /// Builds a controller of `kind` on the LPV model; `aircraft` supplies
    /// the stall angle of the alpha limit (the model carries the dynamics).
    pub fn new(
        kind: ControllerKind,
        settings: &ControllerSettings,
        model: &LpvModel,
        aircraft: &sim::Aircraft,
    ) -> Result<Self, ControlError> {
        Ok(match kind {
            ControllerKind::Mpc => Self::Mpc(Mpc::new(settings, model, aircraft)?),
            ControllerKind::Rmpc => Self::Rmpc(Rmpc::new(settings, model, aircraft)?),
            ControllerKind::Tube => Self::Tube(TubeMpc::new(settings, model, aircraft)?),
            ControllerKind::Lqr => Self::Lqr(Lqr::new(settings, model, aircraft)?),
            ControllerKind::OpenLoop => Self::OpenLoop(OpenLoop::new(settings)?),
        })
    }

    /// One control step. Allocation-free; never panics; the output is finite
    /// and inside the input limits.
    pub fn step(&mut self, ctx: &ControlContext) -> ControlOutput {
        match self {
            Self::Mpc(c) => c.step(ctx),
            Self::Rmpc(c) => c.step(ctx),
            Self::Tube(c) => c.step(ctx),
            Self::Lqr(c) => c.step(ctx),
            Self::OpenLoop(c) => c.step(ctx),
        }
    }

    /// Re-schedules on a new LPV model (new operating point). May allocate.
    /// If the new model cannot be used (no DARE solution, no terminal set),
    /// the controller keeps its previous model and the error is returned.
    pub fn try_set_model(&mut self, model: &LpvModel) -> Result<(), ControlError> {
        match self {
            Self::Mpc(c) => c.set_model(model),
            Self::Rmpc(c) => c.set_model(model),
            Self::Tube(c) => c.set_model(model),
            Self::Lqr(c) => c.set_model(model),
            Self::OpenLoop(_) => Ok(()),
        }
    }

    /// [`Controller::try_set_model`], logging a refusal.
    pub fn set_model(&mut self, model: &LpvModel) {
        if let Err(e) = self.try_set_model(model) {
            tracing::warn!("controller {} keeps its previous model: {e}", self.kind());
        }
    }

    /// Injects (or clears) a solver fault: every QP solve of the MPC, RMPC or
    /// tube MPC reports failure. LQR and open loop solve no QP and fly on.
    pub fn set_solver_fault(&mut self, on: bool) {
        match self {
            Self::Mpc(c) => c.core.forced_failure = on,
            Self::Rmpc(c) => c.core.forced_failure = on,
            Self::Tube(c) => c.core.forced_failure = on,
            Self::Lqr(_) | Self::OpenLoop(_) => {}
        }
    }

    /// Whether the controller solves a QP (and so can suffer a solver fault).
    pub fn solves_qp(&self) -> bool {
        matches!(self, Self::Mpc(_) | Self::Rmpc(_) | Self::Tube(_))
    }

    pub fn kind(&self) -> ControllerKind {
        match self {
            Self::Mpc(_) => ControllerKind::Mpc,
            Self::Rmpc(_) => ControllerKind::Rmpc,
            Self::Tube(_) => ControllerKind::Tube,
            Self::Lqr(_) => ControllerKind::Lqr,
            Self::OpenLoop(_) => ControllerKind::OpenLoop,
        }
    }

    pub fn sample_time_s(&self) -> f64 {
        match self {
            Self::Mpc(c) => c.core.settings.sample_time_s,
            Self::Rmpc(c) => c.core.settings.sample_time_s,
            Self::Tube(c) => c.core.settings.sample_time_s,
            Self::Lqr(c) => c.sample_time_s(),
            Self::OpenLoop(c) => c.ts,
        }
    }

    pub fn stats(&self) -> ControllerStats {
        match self {
            Self::Mpc(c) => c.core.stats,
            Self::Rmpc(c) => c.stats(),
            Self::Tube(c) => c.core.stats,
            Self::Lqr(c) => c.stats(),
            Self::OpenLoop(c) => ControllerStats { fallbacks: c.fallbacks, ..Default::default() },
        }
    }
}
