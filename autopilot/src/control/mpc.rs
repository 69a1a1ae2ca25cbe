//! The paper's MPC (section 3.1): QP over the horizon on the discretised LPV
//! model scheduled on the predicted xi, subject to the input and state boxes
//! (absolute limits, so in deviation variables they move with the reference).
//! Condensed, `min 1/2 U'HU + U'F x0`, or sparse (`sparse.rs`, the default):
//! the same optimum. The terminal weight is the DARE solution by default, the
//! paper's S = 5 I with the paper preset.

use super::common::{box_unreachable, input_box_min, input_rows, le_box, slack_rows_and_cost, ActiveSetQp, Core, Rows};
use super::disturbance::DisturbanceObserver;
use super::qp::{DenseQp, QpOutcome, SparseQp};
use super::sparse;
use super::{ControlContext, ControlError, ControlOutput, ControllerSettings, FallbackLevel, QpForm, SolveStatus, StateBox};
use sim::dynamics::{InputVector, LonVector};
use sim::lpv::LpvModel;
use sim::Aircraft;

/// Extra ingredients of the tube MPC: tightening from the condensed tubes and a terminal box.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Robust {
    pub terminal: StateBox,
    /// Fraction of the error tube at N that must fit inside `terminal` (the
    /// fraction of W the terminal box is invariant against).
    pub terminal_tube_scale: f64,
}

/// Rows of the regulator QP (horizon `n`): inputs 4n, states 10n, terminal 10 if robust, slack 5 if soft.
pub(crate) fn regulator_rows(n: usize, robust: bool, soft: bool) -> usize {
    14 * n + if robust { 10 } else { 0 } + if soft { 5 } else { 0 }
}

/// The row of the regulator QP (horizon `n`, as [`fill_regulator`] lays it
/// out) that holds, one step later, the bound of `row` one stage earlier in
/// the horizon: stage i's input and state rows become stage i - 1's; the
/// terminal and slack rows stay. None for the first stage's rows (gone).
pub(crate) fn shifted_row(n: usize, row: usize) -> Option<usize> {
    // Per stage: 4 input rows (stages 0..n), 10 state rows (stages 1..=n).
    let (inputs, states) = (4 * n, 4 * n + 10 * n);
    match row {
        r if r < 4 || (inputs..inputs + 10).contains(&r) => None,
        r if r < inputs => Some(r - 4),
        r if r < states => Some(r - 10),
        r => Some(r),
    }
}

/// Fills the condensed regulator QP for the current prediction; `screen` voids the implied state rows.
pub(crate) fn fill_regulator(core: &Core, qp: &mut DenseQp, soft: bool, robust: Option<&Robust>, screen: bool) {
    qp.clear();
    let cond = &core.cond;
    let pred = &core.pred;
    let len = cond.len;
    let nv = 2 * len;
    let term = core.terminal_matrix();
    cond.add_cost(&mut qp.p, &mut qp.q, &core.weights.q, &core.weights.r, &term, 1.0);
    let slack_col = if soft { Some(nv) } else { None };
    let mut rows = Rows { qp, row: 0 };
    let tight_u: Option<&[InputVector]> = robust.map(|_| &cond.tube_u[..]);
    input_rows(&mut rows, cond, nv, &pred.u_lo, &pred.u_hi, tight_u);
    for i in 1..=len {
        let t = if robust.is_some() { cond.tube_x[i] } else { LonVector::zeros() };
        le_box(&mut rows, cond, i, nv, &(pred.x_lo[i] + t), &(pred.x_hi[i] - t), slack_col, screen);
    }
    if let Some(r) = robust {
        // dx_N + f tube_N inside Omega.
        let half = r.terminal.radius - cond.tube_x[len] * r.terminal_tube_scale;
        le_box(&mut rows, cond, len, nv, &(r.terminal.centre - half), &(r.terminal.centre + half), slack_col, screen);
    }
    if soft {
        slack_rows_and_cost(&mut rows, nv, core.settings.slack_weight);
    }
    debug_assert!(rows.row <= rows.qp.m);
}

/// Whether the hard regulator QP certainly has no solution: the state box of
/// some stage or the terminal box, as [`fill_regulator`] writes them, lies
/// outside what the (tightened) input box can reach ([`box_unreachable`];
/// `core.cond.reach` filled for this prediction). What the hard solve would
/// prove, without it.
fn hard_regulator_empty(core: &Core, robust: Option<&Robust>) -> bool {
    let (cond, pred) = (&core.cond, &core.pred);
    let len = cond.len;
    let tube = |i: usize| if robust.is_some() { cond.tube_x[i] } else { LonVector::zeros() };
    let stage = (1..=len).any(|i| box_unreachable(cond, i, &(pred.x_lo[i] + tube(i)), &(pred.x_hi[i] - tube(i))));
    stage
        || robust.is_some_and(|r| {
            let half = r.terminal.radius - cond.tube_x[len] * r.terminal_tube_scale;
            box_unreachable(cond, len, &(r.terminal.centre - half), &(r.terminal.centre + half))
        })
}

/// Builds hard and soft condensed regulator QPs from the nominal context at xi = 0.
fn build_condensed_pair(core: &mut Core, robust: Option<&Robust>, feedback: bool) -> Result<(DenseQp, DenseQp), ControlError> {
    let n = core.settings.horizon;
    let mut hard = DenseQp::new(2 * n, regulator_rows(n, robust.is_some(), false))?;
    let mut soft = DenseQp::new(2 * n + 5, regulator_rows(n, robust.is_some(), true))?;
    for ctx in [core.morphing_context(), core.nominal_context(0.0)] {
        core.predict(&ctx, n, feedback);
        // Unscreened: the pattern must hold every row.
        fill_regulator(core, &mut hard, false, robust, false);
        fill_regulator(core, &mut soft, true, robust, false);
        hard.mark_pattern();
        soft.mark_pattern();
    }
    hard.init(core.settings.clarabel())?;
    soft.init(core.settings.clarabel())?;
    Ok((hard, soft))
}

/// The hard and soft regulator QPs of the MPC or tube MPC, in one of the two forms.
#[derive(Debug)]
pub(crate) enum Regulator {
    Condensed { hard: DenseQp, soft: DenseQp },
    Sparse { hard: SparseQp, soft: SparseQp },
}

impl Regulator {
    /// Builds the pair in `core.settings.qp_form`; `feedback` is the condensed
    /// form's pre-stabilisation (the tube always has it).
    pub(crate) fn new(core: &mut Core, robust: Option<&Robust>, feedback: bool) -> Result<Self, ControlError> {
        Ok(match core.settings.qp_form {
            QpForm::Condensed => {
                let (hard, soft) = build_condensed_pair(core, robust, feedback)?;
                Self::Condensed { hard, soft }
            }
            QpForm::Sparse => {
                let (hard, soft) = sparse::build_pair(core, robust)?;
                Self::Sparse { hard, soft }
            }
        })
    }

    /// The prediction this form needs (the tube's error tubes if `tubes`).
    pub(crate) fn predict(&self, core: &mut Core, ctx: &ControlContext, feedback: bool, tubes: bool) {
        let n = core.settings.horizon;
        match self {
            Self::Condensed { .. } => core.predict(ctx, n, feedback),
            Self::Sparse { .. } => core.predict_sparse(ctx, n, tubes),
        }
    }

    /// The multipliers of the hard QP's inequality rows in its last interior-point solve.
    #[cfg(test)]
    pub(crate) fn hard_multipliers(&self) -> &[f64] {
        match self {
            Self::Condensed { hard, .. } => hard.multipliers(),
            Self::Sparse { hard, .. } => &hard.multipliers()[hard.m_eq..],
        }
    }

    /// The unconstrained optimum if it holds, else the slacked QP by the active-set
    /// method (`active`), else Clarabel's hard QP, then its soft QP, then the shifted plan or trim.
    pub(crate) fn solve_chain(
        &mut self,
        core: &mut Core,
        active: &mut ActiveSetQp,
        ctx: &ControlContext,
        robust: Option<&Robust>,
    ) -> ControlOutput {
        let screen = core.settings.screen_rows;
        if screen {
            core.cond.reach(&core.pred, robust.is_some());
        }
        let mut iterations = 0;
        let nv = 2 * core.cond.len;
        let condensed = matches!(self, Self::Condensed { .. });
        // The hard QP's optimum without inequality rows, tried before any solve.
        if core.try_unconstrained() {
            let holds = match self {
                Self::Condensed { hard, .. } => {
                    fill_regulator(core, hard, false, robust, screen);
                    hard.holds(core.fast.fill_condensed(&core.pred))
                }
                Self::Sparse { .. } => {
                    core.fast.fill_sparse(core.pred.len, sparse::STRIDE);
                    sparse::holds(core, &core.fast.z, robust, screen)
                }
            };
            if holds {
                return core.accept_unconstrained();
            }
        }
        if core.active_set_on() {
            if !condensed {
                core.cond.condense(&core.pred);
            }
            let n = core.cond.len;
            let fill = |core: &Core, qp: &mut DenseQp| fill_regulator(core, qp, true, robust, screen);
            let hard_empty = screen && hard_regulator_empty(core, robust);
            let input_min = |core: &Core, c: &[f64], g: &mut [f64]| {
                let tight = robust.map(|_| &core.cond.tube_u[..]);
                input_box_min(&core.cond, (&core.pred.u_lo, &core.pred.u_hi), tight, c, g)
            };
            if let Some(out) = active.solve(core, nv, nv, hard_empty, fill, |row| shifted_row(n, row), input_min) {
                return out;
            }
        }
        for soft_level in [false, true] {
            let (out, x): (QpOutcome, &[f64]) = match self {
                Self::Condensed { hard, soft } => {
                    let qp = if soft_level { soft } else { hard };
                    fill_regulator(core, qp, soft_level, robust, screen);
                    let out = core.count(qp.solve());
                    iterations += qp.iterations;
                    (out, qp.x())
                }
                Self::Sparse { hard, soft } => {
                    let qp = if soft_level { soft } else { hard };
                    sparse::fill(core, qp, soft_level, robust, screen);
                    let out = core.count(qp.solve());
                    iterations += qp.iterations;
                    (out, qp.x())
                }
            };
            if out == QpOutcome::Failed {
                continue;
            }
            let status = match (soft_level, out) {
                (true, _) => SolveStatus::Fallback(FallbackLevel::SlackedStateLimits),
                (false, QpOutcome::Solved) => SolveStatus::Solved,
                (false, _) => SolveStatus::AlmostSolved,
            };
            // A condensed solution holds the v of `U = su0 + Su V`, a sparse one du itself.
            return if condensed {
                core.accept(&x[..nv], status, iterations)
            } else {
                core.accept_inputs(x, sparse::STRIDE, status, iterations)
            };
        }
        core.fall_back(ctx, iterations)
    }
}

/// The paper's MPC.
#[derive(Debug)]
pub struct Mpc {
    pub(crate) core: Core,
    pub(crate) qps: Regulator,
    pub(crate) active: ActiveSetQp,
    pub(crate) observer: DisturbanceObserver,
}

/// The slacked condensed regulator QP for the active-set method.
pub(crate) fn active_set_qp(n: usize, robust: bool) -> Result<ActiveSetQp, ControlError> {
    ActiveSetQp::new(2 * n + 5, regulator_rows(n, robust, true))
}

impl Mpc {
    pub fn new(settings: &ControllerSettings, model: &LpvModel, aircraft: &Aircraft) -> Result<Self, ControlError> {
        let mut core = Core::new(settings, model, settings.limits_si(aircraft))?;
        let qps = Regulator::new(&mut core, None, settings.prestabilised_prediction)?;
        let active = active_set_qp(settings.horizon, false)?;
        Ok(Self { core, qps, active, observer: DisturbanceObserver::default() })
    }

    pub fn set_model(&mut self, model: &LpvModel) -> Result<(), ControlError> {
        self.core.set_model(model)?;
        self.observer.reset();
        Ok(())
    }

    pub fn step(&mut self, ctx: &ControlContext) -> ControlOutput {
        self.core.stats.steps += 1;
        if !ctx.is_finite() {
            return self.core.fall_back(ctx, 0);
        }
        let feedback = self.core.settings.prestabilised_prediction;
        let shifted = self.observer.shift(&self.core, ctx);
        self.qps.predict(&mut self.core, &shifted, feedback, false);
        let out = self.qps.solve_chain(&mut self.core, &mut self.active, &shifted, None);
        self.observer.record(&self.core, ctx, &out);
        out
    }
}
