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
//! and from k = N on it is 1 (keep the one-step set in Omega).

use sim::dynamics::{LonVector, N_LON};
use sim::lpv::LpvModel;
use sim::Aircraft;

use super::common::{input_rows, le_box, slack_rows_and_cost, Core, Rows};
use super::qp::{DenseQp, QpOutcome};
use super::tube::TerminalTable;
use super::{ControlContext, ControlError, ControlOutput, ControllerSettings, FallbackLevel, SolveStatus};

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

#[derive(Debug)]
pub struct Rmpc {
    pub(crate) core: Core,
    pub(crate) omega: TerminalTable,
    /// Index n - 1 holds the problem of horizon n.
    hard: Vec<DenseQp>,
    soft: Vec<DenseQp>,
    steps: usize,
}

impl Rmpc {
    pub fn new(settings: &ControllerSettings, model: &LpvModel, aircraft: &Aircraft) -> Result<Self, ControlError> {
        let mut core = Core::new(settings, model, settings.limits_si(aircraft))?;
        let omega = TerminalTable::new(&core)?;
        let n_max = settings.horizon;
        let ctxs = [core.morphing_context(), core.nominal_context(0.0)];
        let (mut hard, mut soft) = (Vec::with_capacity(n_max), Vec::with_capacity(n_max));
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
        Ok(Self { core, omega, hard, soft, steps: 0 })
    }

    pub fn set_model(&mut self, model: &LpvModel) -> Result<(), ControlError> {
        let mut core = self.core.clone();
        core.set_model(model)?;
        let omega = TerminalTable::new(&core)?;
        self.core = core;
        self.omega = omega;
        Ok(())
    }

    /// Restarts the shrinking horizon.
    pub fn reset(&mut self) {
        self.steps = 0;
    }

    /// The horizon the next step will use.
    pub fn current_horizon(&self) -> usize {
        self.core.settings.horizon.saturating_sub(self.steps).max(1)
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
        // The centres may be condensed on the pre-stabilised prediction (a change
        // of variables); the radii use the open-loop |Ad| as the paper defines.
        self.core.predict(ctx, n, self.core.settings.prestabilised_prediction);
        let nv = 2 * n;
        let screen = self.core.settings.screen_rows;
        if screen {
            // The centres c_i are the nominal prediction over the untightened input box.
            self.core.cond.reach(&self.core.pred, false);
        }
        let (hard, soft) = (&mut self.hard[n - 1], &mut self.soft[n - 1]);
        fill(&self.core, &self.omega, hard, false, screen);
        let out = self.core.solve(hard);
        let mut iterations = hard.iterations;
        if out != QpOutcome::Failed {
            let status = if out == QpOutcome::Solved { SolveStatus::Solved } else { SolveStatus::AlmostSolved };
            return self.core.accept(&hard.x()[..nv], status, iterations);
        }
        fill(&self.core, &self.omega, soft, true, screen);
        let out = self.core.solve(soft);
        iterations += soft.iterations;
        if out != QpOutcome::Failed {
            return self.core.accept(&soft.x()[..nv], SolveStatus::Fallback(FallbackLevel::SlackedStateLimits), iterations);
        }
        self.core.fall_back(ctx, iterations)
    }
}

#[cfg(test)]
mod probe {
    use super::*;
    use crate::control::Reference;
    #[test]
    #[ignore]
    fn probe() {
        let ac = Aircraft::default_aircraft();
        let m = LpvModel::fit(&ac, 40.0, 5000.0, 1).unwrap().model;
        let s = ControllerSettings::paper_box();
        let xi = 0.5;
        let reference = Reference { state: m.trim.state_at(xi), input: m.trim.input_at(xi) };
        let ctx = ControlContext {
            time_s: 20.0,
            state: reference.state + LonVector::new(0.3, 0.2f64.to_radians(), 0.4f64.to_radians(), 0.5f64.to_radians(), -0.4),
            xi, xi_command: 1.0, xi_rate_max_per_s: 1.0 / 30.0, reference };
        let mut r = Rmpc::new(&s, &m, &ac).unwrap();
        let mut best = f64::INFINITY;
        for _ in 0..30 {
            r.reset();
            let t = std::time::Instant::now();
            let o = r.step(&ctx);
            best = best.min(t.elapsed().as_secs_f64());
            std::hint::black_box(o);
        }
        println!("full horizon best {:.3} ms", best * 1e3);
        r.reset();
        for k in 0..12 {
            let t = std::time::Instant::now();
            let o = r.step(&ctx);
            println!("step {k} n {} {:?} iters {} {:?} stats {:?}", r.current_horizon(), o.status, o.iterations, t.elapsed(), r.core.stats);
        }
    }
}
