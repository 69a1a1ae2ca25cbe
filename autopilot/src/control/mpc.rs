//! The paper's MPC (section 3.1): condensed QP over the horizon on the
//! discretised LPV model scheduled on the predicted xi,
//! `min 1/2 U'HU + U'F x0` subject to the input and state boxes (absolute
//! limits, so in deviation variables they move with the reference).
//! The terminal weight is the DARE solution by default, the paper's S = 5 I
//! with the paper preset.

use super::common::{input_rows, le_box, slack_rows_and_cost, Core, Rows};
use super::qp::{DenseQp, QpOutcome};
use super::{ControlContext, ControlError, ControlOutput, ControllerSettings, FallbackLevel, SolveStatus, StateBox};
use sim::dynamics::{InputVector, LonVector};
use sim::lpv::LpvModel;

/// Extra ingredients of the tube MPC: tightening from the condensed tubes and a terminal box.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Robust {
    pub terminal: StateBox,
}

/// Rows of the regulator QP (horizon `n`): inputs 4n, states 10n, terminal 10 if robust, slack 5 if soft.
pub(crate) fn regulator_rows(n: usize, robust: bool, soft: bool) -> usize {
    14 * n + if robust { 10 } else { 0 } + if soft { 5 } else { 0 }
}

/// Fills the regulator QP for the current prediction.
pub(crate) fn fill_regulator(core: &Core, qp: &mut DenseQp, soft: bool, robust: Option<&Robust>) {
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
        le_box(&mut rows, cond, i, nv, &(pred.x_lo[i] + t), &(pred.x_hi[i] - t), slack_col);
    }
    if let Some(r) = robust {
        // dx_N + tube_N inside Omega.
        let half = r.terminal.radius - cond.tube_x[len];
        le_box(&mut rows, cond, len, nv, &(r.terminal.centre - half), &(r.terminal.centre + half), slack_col);
    }
    if soft {
        slack_rows_and_cost(&mut rows, nv, core.settings.slack_weight);
    }
    debug_assert!(rows.row <= rows.qp.m);
}

/// Builds hard and soft regulator QPs from the nominal context at xi = 0.
pub(crate) fn build_pair(core: &mut Core, robust: Option<&Robust>, feedback: bool) -> Result<(DenseQp, DenseQp), ControlError> {
    let n = core.settings.horizon;
    let mut hard = DenseQp::new(2 * n, regulator_rows(n, robust.is_some(), false))?;
    let mut soft = DenseQp::new(2 * n + 5, regulator_rows(n, robust.is_some(), true))?;
    for ctx in [core.morphing_context(), core.nominal_context(0.0)] {
        core.predict(&ctx, n, feedback);
        fill_regulator(core, &mut hard, false, robust);
        fill_regulator(core, &mut soft, true, robust);
        hard.mark_pattern();
        soft.mark_pattern();
    }
    hard.init(core.settings.clarabel())?;
    soft.init(core.settings.clarabel())?;
    Ok((hard, soft))
}

/// Hard QP, then soft QP, then the shifted plan or trim.
pub(crate) fn solve_chain(
    core: &mut Core,
    hard: &mut DenseQp,
    soft: &mut DenseQp,
    ctx: &ControlContext,
    robust: Option<&Robust>,
) -> ControlOutput {
    let nv = 2 * core.cond.len;
    fill_regulator(core, hard, false, robust);
    let out = core.solve(hard);
    let mut iterations = hard.iterations;
    if out != QpOutcome::Failed {
        let status = if out == QpOutcome::Solved { SolveStatus::Solved } else { SolveStatus::AlmostSolved };
        return core.accept(&hard.x()[..nv], status, iterations);
    }
    fill_regulator(core, soft, true, robust);
    let out = core.solve(soft);
    iterations += soft.iterations;
    if out != QpOutcome::Failed {
        return core.accept(&soft.x()[..nv], SolveStatus::Fallback(FallbackLevel::SlackedStateLimits), iterations);
    }
    core.fall_back(ctx, iterations)
}

/// The paper's MPC.
#[derive(Debug)]
pub struct Mpc {
    pub(crate) core: Core,
    hard: DenseQp,
    soft: DenseQp,
}

impl Mpc {
    pub fn new(settings: &ControllerSettings, model: &LpvModel) -> Result<Self, ControlError> {
        let mut core = Core::new(settings, model)?;
        let (hard, soft) = build_pair(&mut core, None, settings.prestabilised_prediction)?;
        Ok(Self { core, hard, soft })
    }

    pub fn set_model(&mut self, model: &LpvModel) -> Result<(), ControlError> {
        self.core.set_model(model)
    }

    pub fn step(&mut self, ctx: &ControlContext) -> ControlOutput {
        if !ctx.is_finite() {
            return self.core.fall_back(ctx, 0);
        }
        self.core.predict(ctx, self.core.settings.horizon, self.core.settings.prestabilised_prediction);
        solve_chain(&mut self.core, &mut self.hard, &mut self.soft, ctx, None)
    }
}
