//! The paper's robust MPC (section 3.2), implemented as defined.
//!
//! Reachable sets are boxes X_i = c_i ± r_i propagated by interval
//! arithmetic on the LPV model: `c_{i+1} = Ad_i c_i + Bd_i du_i + d_i`,
//! `r_{i+1} = |Ad_i| r_i + r_w`, r_0 = 0 (the state is measured). The radii do
//! not depend on the inputs, so the problem is a nominal MPC with constraints
//! tightened by r_i:
//!
//! ```text
//! min  sum_{i<n} D_s(X_i, Omega_i) + delta D_s(X_n, Omega_n) + eps J_MPC
//! s.t. X_i ⊆ X (c_i ± r_i inside the state limits), u_i in U, X_n ⊆ Omega_n
//! D_s(X, Omega) = sum_j (p_j / rho_j)^2,  p_j = max(0, |c_j - o_j| + r_j - rho_j)
//! ```
//! where Omega = o ± rho is the maximum-volume RCI box at the predicted xi,
//! p_j is how far X sticks out of Omega along axis j (the inclusion degree;
//! zero when X ⊆ Omega), and eps J_MPC is the MPC's Q/R cost with the small
//! weight `rmpc_regulation_weight`: inside Omega the paper's cost is zero, and
//! this picks the input that brings the state closest to trim, as the paper's
//! one-step phase asks. Shrinking horizon: at step k the horizon is N - k,
//! and from k = N - floor on it is the floor ([`horizon_floor`]: 1 at the
//! paper's Ts = 1 s, 3 at 0.1 s, where one step is too short to act on the altitude).

use std::sync::Arc;

use sim::dynamics::{LonVector, N_LON};
use sim::lpv::LpvModel;
use sim::Aircraft;

use super::common::{input_rows, le_box, slack_rows_and_cost, ActiveSetQp, Core, Rows};
use super::qp::{DenseQp, QpOutcome, SparseQp};
use super::sparse::{self, dx, STRIDE};
use super::tube::TerminalTable;
use super::{ControlContext, ControlError, ControlOutput, ControllerSettings, FallbackLevel, QpForm, SolveStatus};

fn vars(n: usize, soft: bool) -> usize {
    2 * n + N_LON * n + if soft { N_LON } else { 0 }
}

fn rows(n: usize, soft: bool) -> usize {
    4 * n + 10 * n + 10 * n + 5 * n + 10 + if soft { 5 } else { 0 }
}

/// Fills the QP of the current horizon; `screen` voids the state-limit and
/// terminal rows the input box alone already keeps (`common::implied_sides`).
fn fill(core: &Core, omega: &TerminalTable, qp: &mut DenseQp, soft: bool, screen: bool) {
    qp.clear();
    let cond = &core.cond;
    let pred = &core.pred;
    let n = cond.len;
    let nv = 2 * n;
    let p0 = nv; // protrusion p_{i,j} at p0 + 5 (i - 1) + j
    let slack_col = if soft { Some(nv + N_LON * n) } else { None };
    let term = core.terminal_matrix();
    cond.add_cost(&mut qp.p, &mut qp.q, &core.weights.q, &core.weights.r, &term, core.settings.rmpc_regulation_weight);
    for i in 1..=n {
        let om = omega.at(pred.xi[i]);
        let w = if i < n { 1.0 } else { core.settings.delta };
        for j in 0..N_LON {
            let col = p0 + N_LON * (i - 1) + j;
            qp.p[(col, col)] += 2.0 * w / (om.radius[j] * om.radius[j]);
        }
    }
    let mut r = Rows { qp, row: 0 };
    input_rows(&mut r, cond, nv, &pred.u_lo, &pred.u_hi, None);
    for i in 1..=n {
        let ri = cond.open_x[i];
        le_box(&mut r, cond, i, nv, &(pred.x_lo[i] + ri), &(pred.x_hi[i] - ri), slack_col, screen);
        let om = omega.at(pred.xi[i]);
        for j in 0..N_LON {
            let row = N_LON * i + j;
            let col = p0 + N_LON * (i - 1) + j;
            let off = cond.sx0[row];
            // c - p <= o + rho - r ;  -c - p <= -o + rho - r ;  -p <= 0
            r.affine(&cond.sx, row, nv, 1.0, off, om.centre[j] + om.radius[j] - ri[j], Some((col, 1.0)));
            r.affine(&cond.sx, row, nv, -1.0, off, -om.centre[j] + om.radius[j] - ri[j], Some((col, 1.0)));
            r.sparse(&[(col, -1.0)], 0.0);
        }
    }
    let om = omega.at(pred.xi[n]);
    let half: LonVector = om.radius - cond.open_x[n];
    le_box(&mut r, cond, n, nv, &(om.centre - half), &(om.centre + half), slack_col, screen);
    if let Some(c) = slack_col {
        slack_rows_and_cost(&mut r, c, core.settings.slack_weight);
    }
    debug_assert!(r.row <= r.qp.m);
}

/// Sparse form (the default, `qp_form = "sparse"`): `z = [du_0, dx_1, ...,
/// du_{n-1}, dx_n, p, s]`, the prediction as equalities and every state,
/// protrusion and terminal row a single entry (plus its p or slack), so the KKT
/// system is banded where the condensed one is dense: the same optimum.
fn sparse_vars(n: usize, soft: bool) -> usize {
    STRIDE * n + N_LON * n + if soft { N_LON } else { 0 }
}

/// Fills the sparse QP of the current horizon, row for row the condensed [`fill`].
fn fill_sparse(core: &Core, omega: &TerminalTable, qp: &mut SparseQp, soft: bool, screen: bool) {
    qp.begin();
    let cond = &core.cond;
    let pred = &core.pred;
    let n = pred.len;
    let p0 = STRIDE * n; // protrusion p_{i,j} at p0 + 5 (i - 1) + j
    let slack_at = soft.then_some(p0 + N_LON * n);
    sparse::regulation_cost(core, qp, n, core.settings.rmpc_regulation_weight);
    for i in 1..=n {
        let om = omega.at(pred.xi[i]);
        let w = if i < n { 1.0 } else { core.settings.delta };
        for j in 0..N_LON {
            let col = p0 + N_LON * (i - 1) + j;
            qp.p(col, col, 2.0 * w / (om.radius[j] * om.radius[j]));
        }
    }
    sparse::dynamics(core, qp);
    let mut row = N_LON * n;
    sparse::input_box(core, qp, &mut row, false);
    for i in 1..=n {
        let ri = cond.open_x[i];
        sparse::state_box(qp, cond, &mut row, i, &(pred.x_lo[i] + ri), &(pred.x_hi[i] - ri), true, slack_at, screen);
        let om = omega.at(pred.xi[i]);
        for j in 0..N_LON {
            let col = p0 + N_LON * (i - 1) + j;
            // c - p <= o + rho - r ;  -c - p <= -o + rho - r ;  -p <= 0
            for (sign, rhs) in [(1.0, om.centre[j]), (-1.0, -om.centre[j])] {
                qp.a(row, dx(i) + j, sign);
                qp.a(row, col, -1.0);
                qp.b[row] = rhs + om.radius[j] - ri[j];
                row += 1;
            }
            qp.a(row, col, -1.0);
            qp.b[row] = 0.0;
            row += 1;
        }
    }
    let om = omega.at(pred.xi[n]);
    let half: LonVector = om.radius - cond.open_x[n];
    sparse::state_box(qp, cond, &mut row, n, &(om.centre - half), &(om.centre + half), true, slack_at, screen);
    if let Some(c) = slack_at {
        sparse::slack_rows_and_cost(core, qp, &mut row, c);
    }
    debug_assert_eq!(row, qp.m);
}

/// Whether the hard QP of the current horizon certainly has no solution: a
/// tightened state box or the terminal box shrunk by the open-loop radii is
/// empty, by a margin (1e-4 relative) far beyond the solver's feasibility
/// tolerance, so the interior-point solve would only prove what this shows.
/// From N = 5 on the radii outgrow Omega at trim, so the first steps of the shrinking
/// horizon always go to the slacked QP.
fn hard_qp_empty(core: &Core, omega: &TerminalTable) -> bool {
    let (pred, cond) = (&core.pred, &core.cond);
    let n = pred.len;
    let empty = |lo: &LonVector, hi: &LonVector| (0..N_LON).any(|j| lo[j] - hi[j] > 1e-4 * (1.0 + lo[j].abs() + hi[j].abs()));
    let om = omega.at(pred.xi[n]);
    let half: LonVector = om.radius - cond.open_x[n];
    empty(&(om.centre - half), &(om.centre + half))
        || (1..=n).any(|i| empty(&(pred.x_lo[i] + cond.open_x[i]), &(pred.x_hi[i] - cond.open_x[i])))
}

/// Where the shrinking horizon stops: one step short of the longest horizon
/// (at most N) whose hard QP at trim is not empty on the whole xi grid
/// ([`hard_qp_empty`]: the open-loop radii still fit in the state box and
/// Omega), and at least 1. The paper's one-step phase (horizon 1) was made for
/// its Ts = 1 s, a second over which the inputs move the altitude; at Ts = 0.1 s
/// one step is too short for them to (the altitude answers the elevator through
/// the pitch dynamics over several samples), so with horizon 1 nothing regulates
/// the altitude once a disturbance has pushed the one-step set out of the state
/// box: started 0.4 m under the 5005 m ceiling the controller check's RMPC fell
/// back at 590 of 700 steps and climbed 58.6 m. A short horizon whose hard QP has
/// solutions keeps the phase's intent and gives the inputs time to act. The
/// longest one feasible at trim (4 here) leaves no room off trim: the rectangle
/// example's turns fell back at 136 steps and it failed; one step shorter (3)
/// 11 steps, and under the ceiling 54 fallbacks and 1.6 m (measured). At the
/// paper's Ts = 1 s the floor is the paper's 1.
fn horizon_floor(core: &mut Core, omega: &TerminalTable) -> usize {
    let mut longest = 1;
    for n in 2..=core.settings.horizon {
        let feasible = (0..TerminalTable::POINTS).all(|g| {
            let ctx = core.nominal_context(g as f64 / (TerminalTable::POINTS - 1) as f64);
            core.predict_sparse(&ctx, n, true);
            !hard_qp_empty(core, omega)
        });
        if !feasible {
            break;
        }
        longest = n;
    }
    (longest - 1).max(1)
}

/// The hard and soft QPs of every horizon 1..=N (index n - 1: horizon n).
#[derive(Debug)]
enum Problems {
    Condensed { hard: Vec<DenseQp>, soft: Vec<DenseQp> },
    Sparse { hard: Vec<SparseQp>, soft: Vec<SparseQp> },
}

#[derive(Debug)]
pub struct Rmpc {
    pub(crate) core: Core,
    pub(crate) omega: Arc<TerminalTable>,
    qps: Problems,
    /// The slacked condensed QP of every horizon for the active-set method.
    active: Vec<ActiveSetQp>,
    steps: usize,
    /// The horizon the shrinking horizon stops at ([`horizon_floor`]).
    horizon_floor: usize,
}

impl Rmpc {
    pub fn new(settings: &ControllerSettings, model: &LpvModel, aircraft: &Aircraft) -> Result<Self, ControlError> {
        let mut core = Core::new(settings, model, settings.limits_si(aircraft))?;
        let omega = super::cache::terminal_table(&core)?;
        let n_max = settings.horizon;
        let (mut hard, mut soft) = (Vec::with_capacity(n_max), Vec::with_capacity(n_max));
        let qps = match settings.qp_form {
            QpForm::Condensed => {
                let ctxs = [core.morphing_context(), core.nominal_context(0.0)];
                for n in 1..=n_max {
                    for (list, is_soft) in [(&mut hard, false), (&mut soft, true)] {
                        let mut qp = DenseQp::new(vars(n, is_soft), rows(n, is_soft))?;
                        for ctx in &ctxs {
                            core.predict(ctx, n, settings.prestabilised_prediction);
                            // Unscreened: the pattern must hold every row.
                            fill(&core, &omega, &mut qp, is_soft, false);
                            qp.mark_pattern();
                        }
                        qp.init(settings.clarabel())?;
                        list.push(qp);
                    }
                }
                Problems::Condensed { hard, soft }
            }
            QpForm::Sparse => {
                let (mut hard, mut soft) = (Vec::with_capacity(n_max), Vec::with_capacity(n_max));
                let ctx = core.nominal_context(0.0);
                for n in 1..=n_max {
                    core.predict_sparse(&ctx, n, true);
                    for (list, is_soft) in [(&mut hard, false), (&mut soft, true)] {
                        let mut qp = SparseQp::new(sparse_vars(n, is_soft), N_LON * n, N_LON * n + rows(n, is_soft))?;
                        // Unscreened: Clarabel's equilibration sees every row.
                        fill_sparse(&core, &omega, &mut qp, is_soft, false);
                        qp.init(settings.clarabel())?;
                        list.push(qp);
                    }
                }
                Problems::Sparse { hard, soft }
            }
        };
        let active = (1..=n_max).map(|n| ActiveSetQp::new(vars(n, true), rows(n, true))).collect::<Result<_, _>>()?;
        let horizon_floor = horizon_floor(&mut core, &omega);
        Ok(Self { core, omega, qps, active, steps: 0, horizon_floor })
    }

    pub fn set_model(&mut self, model: &LpvModel) -> Result<(), ControlError> {
        let mut core = self.core.clone();
        core.set_model(model)?;
        let omega = super::cache::terminal_table(&core)?;
        self.horizon_floor = horizon_floor(&mut core, &omega);
        self.core = core;
        self.omega = omega;
        Ok(())
    }

    pub fn stats(&self) -> super::ControllerStats {
        self.core.stats
    }

    /// Restarts the shrinking horizon, from cold solves.
    pub fn reset(&mut self) {
        self.steps = 0;
        self.active.iter_mut().for_each(ActiveSetQp::forget);
    }

    /// The horizon the next step will use.
    pub fn current_horizon(&self) -> usize {
        self.core.settings.horizon.saturating_sub(self.steps).max(self.horizon_floor)
    }

    pub fn terminal_table(&self) -> &TerminalTable {
        &self.omega
    }

    pub fn step(&mut self, ctx: &ControlContext) -> ControlOutput {
        let n = self.current_horizon();
        self.steps = self.steps.saturating_add(1);
        self.core.stats.steps += 1;
        if !ctx.is_finite() {
            return self.core.fall_back(ctx, 0);
        }
        let screen = self.core.settings.screen_rows;
        let core = &mut self.core;
        match &mut self.qps {
            Problems::Condensed { .. } => {
                // The centres may be condensed on the pre-stabilised prediction (a change
                // of variables); the radii use the open-loop |Ad| as the paper defines.
                core.predict(ctx, n, core.settings.prestabilised_prediction);
            }
            // The open-loop radii come with the tubes.
            Problems::Sparse { .. } => core.predict_sparse(ctx, n, true),
        }
        if screen {
            // The centres c_i are the nominal prediction over the untightened input box.
            core.cond.reach(&core.pred, false);
        }
        let nv = 2 * n;
        let condensed = matches!(self.qps, Problems::Condensed { .. });
        // The solver alone (`unconstrained_fast_path` off) also runs the hard QP that has no solution.
        let skip_hard = core.settings.unconstrained_fast_path && hard_qp_empty(core, &self.omega);
        if core.active_set_on() {
            if !condensed {
                core.cond.condense(&core.pred);
            }
            let active = &mut self.active[n - 1];
            let omega = &self.omega;
            let fill = |core: &Core, qp: &mut DenseQp| fill(core, omega, qp, true, screen);
            // The shrinking horizon has a QP of its own per step: no previous rows to shift.
            if let Some(out) = active.solve(core, nv, nv + N_LON * n, skip_hard, fill, |_| None, |_, _, _| None) {
                return out;
            }
        }
        let mut iterations = 0;
        for soft_level in [false, true] {
            let (out, x): (QpOutcome, &[f64]) = match &mut self.qps {
                _ if !soft_level && skip_hard => (core.count(QpOutcome::Failed), &[]),
                Problems::Condensed { hard, soft } => {
                    let qp = if soft_level { &mut soft[n - 1] } else { &mut hard[n - 1] };
                    fill(core, &self.omega, qp, soft_level, screen);
                    let out = core.solve(qp);
                    iterations += qp.iterations;
                    (out, qp.x())
                }
                Problems::Sparse { hard, soft } => {
                    let qp = if soft_level { &mut soft[n - 1] } else { &mut hard[n - 1] };
                    fill_sparse(core, &self.omega, qp, soft_level, screen);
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
                core.accept_inputs(x, STRIDE, status, iterations)
            };
        }
        core.fall_back(ctx, iterations)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The shrinking horizon stops at 3 at the default Ts = 0.1 s (from N = 5 on
    /// the radii outgrow Omega at trim) and at the paper's 1 with its Ts = 1 s.
    #[test]
    fn the_shrinking_horizon_stops_at_the_longest_feasible_one() {
        let ac = Aircraft::default_aircraft();
        let model = LpvModel::fit(&ac, 40.0, 5000.0, 1).unwrap().model;
        let mut r = Rmpc::new(&ControllerSettings::paper_box(), &model, &ac).unwrap();
        assert_eq!(r.horizon_floor, 3);
        assert_eq!(r.current_horizon(), 10);
        let ctx = r.core.nominal_context(0.0);
        for _ in 0..20 {
            r.step(&ctx);
        }
        assert_eq!(r.current_horizon(), 3);
        r.reset();
        assert_eq!(r.current_horizon(), 10);
        let paper = Rmpc::new(&ControllerSettings::paper_preset(), &model, &ac).unwrap();
        assert_eq!(paper.horizon_floor, 1);
    }
}
