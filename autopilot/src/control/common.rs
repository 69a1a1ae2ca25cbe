//! What the QP controllers share: the schedule, prediction and condensation
//! buffers, the stored plan, the fallback chain and the counters, and the
//! writers of constraint rows.

use std::sync::Arc;

use sim::dynamics::{DisturbanceVector, InputVector, LonVector, N_LON};
use sim::linearise::MatrixA;
use sim::lpv::LpvModel;

use super::active_set::{ActiveSetOutcome, DualActiveSet, Kept, FEAS_TOL};
use super::cache;
use super::condense::Condensed;
use super::fast::Unconstrained;
use super::qp::{DenseQp, QpOutcome};
use super::schedule::{Prediction, Schedule};
use super::settings::{LimitsSi, WeightsSi};
use super::{
    ControlContext, ControlError, ControlOutput, ControllerSettings, ControllerStats, FallbackLevel, Reference, SolveStatus,
    TerminalWeight,
};

/// A finite input inside the limits: the trim if it is usable, else the middle of the box.
pub fn safe_input(limits: &LimitsSi, trim: Option<&InputVector>) -> InputVector {
    match trim {
        Some(u) if u.iter().all(|v| v.is_finite()) => limits.clamp_input(u),
        _ => {
            // Elevator at zero if zero is allowed, throttle at mid-travel.
            let mid = 0.5 * (limits.u_min + limits.u_max);
            InputVector::new(0.0f64.clamp(limits.u_min[0], limits.u_max[0]), mid[1])
        }
    }
}

/// The last solved input sequence (absolute), and how many steps old it is.
#[derive(Clone, Debug)]
pub struct Plan {
    pub u: Vec<InputVector>,
    pub len: usize,
    pub age: usize,
}

#[derive(Clone, Debug)]
pub struct Core {
    pub settings: ControllerSettings,
    pub weights: WeightsSi,
    pub limits: LimitsSi,
    pub w_max: DisturbanceVector,
    /// Shared with every controller built on the same model and settings ([`super::cache`]).
    pub sched: Arc<Schedule>,
    /// The schedule's cache key, part of the terminal table's.
    pub sched_key: String,
    pub pred: Prediction,
    pub cond: Condensed,
    pub plan: Plan,
    pub stats: ControllerStats,
    /// An injected solver fault: every QP solve reports failure (it still runs, as
    /// a failing solver would), so the fallback chain takes over.
    pub forced_failure: bool,
    /// The optimum without inequality rows ([`Core::try_unconstrained`]).
    pub(crate) fast: Unconstrained,
}

impl Core {
    /// `limits` from [`ControllerSettings::limits_si`].
    pub fn new(settings: &ControllerSettings, model: &LpvModel, limits: LimitsSi) -> Result<Self, ControlError> {
        settings.validate()?;
        let n = settings.horizon;
        let d = &settings.disturbance;
        let w_max = DisturbanceVector::new(d.lift_n, d.drag_n, d.moment_nm);
        let weights = settings.weights();
        let sched = cache::schedule(model, settings.sample_time_s, &weights, &w_max, settings.schedule_points)?;
        let sched_key = cache::schedule_key(model, settings.sample_time_s, &weights, &w_max, settings.schedule_points);
        Ok(Self {
            settings: settings.clone(),
            weights,
            limits,
            w_max,
            pred: Prediction::new(n, &sched),
            cond: Condensed::new(n),
            sched,
            sched_key,
            plan: Plan { u: vec![InputVector::zeros(); n], len: 0, age: 0 },
            stats: ControllerStats::default(),
            forced_failure: false,
            fast: Unconstrained::new(n, super::sparse::STRIDE * n + N_LON),
        })
    }

    /// Rebuilds the schedule on a new model (allocates).
    pub fn set_model(&mut self, model: &LpvModel) -> Result<(), ControlError> {
        let s = &self.settings;
        self.sched = cache::schedule(model, s.sample_time_s, &self.weights, &self.w_max, s.schedule_points)?;
        self.sched_key = cache::schedule_key(model, s.sample_time_s, &self.weights, &self.w_max, s.schedule_points);
        self.plan.len = 0;
        Ok(())
    }

    /// A context at trim at `xi` with the morph at rest: the representative
    /// data the solvers are built from.
    pub fn nominal_context(&self, xi: f64) -> ControlContext {
        let reference = Reference { state: self.sched.trim.state_at(xi), input: self.sched.trim.input_at(xi) };
        ControlContext { time_s: 0.0, state: reference.state, xi, xi_command: xi, xi_rate_max_per_s: 0.0, reference }
    }

    /// A second representative context: mid-morph, off trim.
    pub fn morphing_context(&self) -> ControlContext {
        let mut ctx = self.nominal_context(0.45);
        ctx.xi_command = 1.0;
        ctx.xi_rate_max_per_s = 1.0 / 30.0;
        ctx.state += LonVector::new(0.5, 0.01, 0.02, 0.01, -0.5);
        ctx
    }

    pub fn predict(&mut self, ctx: &ControlContext, len: usize, feedback: bool) {
        self.pred.fill(&self.sched, ctx, &self.limits, len, feedback);
        self.cond.condense(&self.pred);
    }

    /// The prediction without condensation (the sparse QP has the states as
    /// variables); with `tubes`, the error tubes of the loop closed by the LQR gain.
    pub fn predict_sparse(&mut self, ctx: &ControlContext, len: usize, tubes: bool) {
        self.pred.fill(&self.sched, ctx, &self.limits, len, tubes);
        self.cond.len = len;
        if tubes {
            self.cond.tubes(&self.pred);
        }
    }

    /// Terminal weight at the end of the current prediction.
    pub fn terminal_matrix(&self) -> MatrixA {
        match self.settings.terminal {
            TerminalWeight::Dare => self.pred.point[self.pred.len].p,
            TerminalWeight::Paper => MatrixA::from_diagonal(&self.weights.s),
        }
    }

    /// The optimum of the current prediction without inequality rows, into
    /// `self.fast`, if the fast path is on and no solver fault is injected (a
    /// faulty solver fails every solve); false if it is not to be used.
    pub fn try_unconstrained(&mut self) -> bool {
        if !self.settings.unconstrained_fast_path || self.forced_failure {
            return false;
        }
        let term = self.terminal_matrix();
        self.fast.solve(&self.pred, &self.weights.q, &self.weights.r, &term)
    }

    /// Whether the slacked QP goes to the active-set method before Clarabel.
    pub fn active_set_on(&self) -> bool {
        self.settings.unconstrained_fast_path && self.settings.active_set && !self.forced_failure
    }

    /// Adopts the unconstrained optimum in `self.fast`, which satisfied every
    /// row of the hard QP, as that QP's solution.
    pub fn accept_unconstrained(&mut self) -> ControlOutput {
        self.stats.solves += 1;
        self.stats.fast_path += 1;
        let len = self.pred.len.min(self.plan.u.len());
        for i in 0..len {
            self.plan.u[i] = self.pred.u_ref[i] + self.fast.du[i];
        }
        self.adopt_plan(len, SolveStatus::Solved, 0)
    }

    /// Solves one QP and counts it.
    pub fn solve(&mut self, qp: &mut DenseQp) -> QpOutcome {
        self.count(qp.solve())
    }

    /// Counts the outcome of one QP solve.
    pub fn count(&mut self, out: QpOutcome) -> QpOutcome {
        let out = if self.forced_failure { QpOutcome::Failed } else { out };
        self.stats.solves += 1;
        if out == QpOutcome::Failed {
            self.stats.failures += 1;
        }
        out
    }

    /// Stores the predicted inputs of solution v as the plan, and returns the
    /// first input with its status.
    pub fn accept(&mut self, v: &[f64], status: SolveStatus, iterations: u32) -> ControlOutput {
        let len = self.pred.len.min(self.plan.u.len());
        for i in 0..len {
            self.plan.u[i] = self.pred.u_ref[i] + self.cond.input(i, v);
        }
        self.adopt_plan(len, status, iterations)
    }

    /// As [`Core::accept`] for a solution holding du_i itself at `z[stride i..stride i + 2]`.
    pub fn accept_inputs(&mut self, z: &[f64], stride: usize, status: SolveStatus, iterations: u32) -> ControlOutput {
        let len = self.pred.len.min(self.plan.u.len());
        for i in 0..len {
            self.plan.u[i] = self.pred.u_ref[i] + InputVector::new(z[stride * i], z[stride * i + 1]);
        }
        self.adopt_plan(len, status, iterations)
    }

    /// Makes the first `len` entries of `plan.u` the current plan and outputs its first input.
    fn adopt_plan(&mut self, len: usize, status: SolveStatus, iterations: u32) -> ControlOutput {
        self.plan.len = len;
        self.plan.age = 0;
        if matches!(status, SolveStatus::Fallback(_)) {
            self.stats.fallbacks += 1;
        }
        self.output(self.plan.u[0], status, iterations)
    }

    /// Levels 2 and 3 of the fallback chain.
    pub fn fall_back(&mut self, ctx: &ControlContext, iterations: u32) -> ControlOutput {
        self.stats.fallbacks += 1;
        self.plan.age += 1;
        if self.plan.age < self.plan.len {
            let u = self.plan.u[self.plan.age];
            return self.output(u, SolveStatus::Fallback(FallbackLevel::ShiftedPlan), iterations);
        }
        self.plan.len = 0;
        let trim = if ctx.reference.input.iter().all(|v| v.is_finite()) {
            ctx.reference.input
        } else {
            let xi = if ctx.xi.is_finite() { ctx.xi.clamp(0.0, 1.0) } else { 0.0 };
            self.sched.trim.input_at(xi)
        };
        let u = safe_input(&self.limits, Some(&trim));
        self.output(u, SolveStatus::Fallback(FallbackLevel::Trim), iterations)
    }

    pub fn output(&self, u: InputVector, status: SolveStatus, iterations: u32) -> ControlOutput {
        let u = if u.iter().all(|v| v.is_finite()) { self.limits.clamp_input(&u) } else { safe_input(&self.limits, None) };
        ControlOutput { elevator: u[0], throttle: u[1], status, iterations }
    }
}

/// The slacked condensed QP of a controller, solved by the dense dual
/// active-set method ([`ControllerSettings::active_set`]), and its hard QP as
/// the same QP with the slacks held at zero (N_LON rows `s_j <= 0` after the
/// slacked QP's, taken in by [`DualActiveSet::resume`]). The `DenseQp` holds
/// only the data (its Clarabel solver is never built): the caller's fill
/// writes it as for Clarabel.
#[derive(Debug)]
pub(crate) struct ActiveSetQp {
    soft: DenseQp,
    solver: DualActiveSet,
    /// Rows of the slacked QP, the rows holding the slacks at zero after them.
    rows: usize,
    /// The slacked optimum, kept while the hard QP is solved from it.
    slacked_x: Vec<f64>,
    /// The rows active at the last slacked optimum (but the slack bounds), and
    /// the step ([`ControllerStats::steps`]) it was solved at; the warm start.
    last_active: Vec<usize>,
    last_step: u64,
    guess: Vec<usize>,
    /// The factorisation at the last step's slacked optimum.
    kept: Kept,
    /// The rows and weights of the last proof that the hard QP has no
    /// solution, and scratch for trying it again: its combination over the inputs
    /// (`refute_c`), and in the input box's coordinates (`refute_g`).
    refutation: Vec<(usize, f64)>,
    refute_c: Vec<f64>,
    refute_g: Vec<f64>,
}

impl ActiveSetQp {
    /// `vars` and `rows` of the slacked QP.
    pub fn new(vars: usize, rows: usize) -> Result<Self, ControlError> {
        Ok(Self {
            soft: DenseQp::new(vars, rows + N_LON)?,
            solver: DualActiveSet::new(vars, rows + N_LON),
            rows,
            slacked_x: vec![0.0; vars],
            last_active: Vec::with_capacity(vars),
            last_step: 0,
            guess: Vec::with_capacity(vars + N_LON),
            kept: Kept::new(vars),
            refutation: Vec::with_capacity(vars + 1),
            refute_c: vec![0.0; vars],
            refute_g: vec![0.0; vars],
        })
    }

    /// Forgets the last step's optimum: the next solve starts cold.
    pub fn forget(&mut self) {
        self.last_active.clear();
        self.kept.clear();
    }

    /// Solves the slacked QP that `fill(core, qp)` writes, whose first `nv`
    /// variables are the condensed v and `slack_col..slack_col + 5` the state
    /// slacks. With every slack zero the point is the hard QP's optimum (the slack
    /// rows' multipliers take up the penalty; the other KKT conditions are the hard
    /// QP's): one solve, status `Solved`. A slack above zero says the hard QP has
    /// no solution or multipliers beyond the slack weight (far outside the state
    /// box the penalty is not exact), so the hard QP decides, as in Clarabel's
    /// chain: its optimum if it has one, else the slacked optimum with the slacked
    /// fallback's status; `hard_empty` says it has none without a solve (an empty
    /// box, see the RMPC's `hard_qp_empty`). None if an answer is not checked (the
    /// caller then runs Clarabel).
    ///
    /// The solve is warm-started: from the factorisation kept at the last
    /// step's optimum while P and those rows are unchanged (the morph at rest,
    /// [`DualActiveSet::solve_kept`]), else ([`DualActiveSet::solve_warm`]) the slack
    /// bounds `s >= 0` (the fill's last N_LON rows, as [`slack_rows_and_cost`]
    /// writes them) enter first, which puts the iterate at the fast path's
    /// optimum with every slack zero, then the rows active at the previous
    /// step's optimum, `shift` mapping each to the same bound one stage
    /// earlier in this step's horizon (None: no counterpart).
    #[allow(clippy::too_many_arguments)]
    pub fn solve(
        &mut self,
        core: &mut Core,
        nv: usize,
        slack_col: usize,
        hard_empty: bool,
        fill: impl Fn(&Core, &mut DenseQp),
        shift: impl Fn(usize) -> Option<usize>,
        input_min: impl Fn(&Core, &[f64], &mut [f64]) -> Option<(f64, f64)>,
    ) -> Option<ControlOutput> {
        let rows = self.rows;
        self.guess.clear();
        self.guess.extend(rows - N_LON..rows);
        if self.last_step + 1 == core.stats.steps {
            self.guess.extend(self.last_active.iter().filter_map(|&r| shift(r)));
        } else {
            self.kept.clear();
        }
        self.last_active.clear();
        self.last_step = core.stats.steps;
        let qp = &mut self.soft;
        fill(core, qp);
        let o = self.solver.solve_kept(&qp.p, &qp.q, &qp.a, &qp.b, rows, &self.kept, &self.guess);
        if o != ActiveSetOutcome::Solved {
            self.kept.clear();
            return None;
        }
        self.solver.keep(&mut self.kept);
        self.last_active.extend(self.solver.active_rows().iter().filter(|&&r| r < rows - N_LON));
        let slacked = self.solver.x()[slack_col..slack_col + N_LON].iter().any(|&s| s > FEAS_TOL);
        let fallback = SolveStatus::Fallback(FallbackLevel::SlackedStateLimits);
        let (x, status, solves) = if !slacked {
            (self.solver.x(), SolveStatus::Solved, 1)
        } else if hard_empty {
            // The hard QP's solve is a failed one, as Clarabel's would be.
            core.stats.failures += 1;
            (self.solver.x(), fallback, 2)
        } else if refutes(&self.solver, &qp.b, (nv, rows), &self.refutation, (&mut self.refute_c, &mut self.refute_g), |c, g| {
            input_min(core, c, g)
        }) {
            core.stats.failures += 1;
            core.stats.refuted += 1;
            self.slacked_x.copy_from_slice(self.solver.x());
            #[cfg(debug_assertions)]
            {
                // Every proof taken again is checked against the hard solve it replaces.
                for j in 0..N_LON {
                    qp.a[(rows + j, slack_col + j)] = 1.0;
                    qp.b[rows + j] = 0.0;
                }
                let hard = self.solver.resume(&qp.p, &qp.q, &qp.a, &qp.b, rows + N_LON);
                debug_assert_ne!(hard, ActiveSetOutcome::Solved, "a refuted hard QP has a solution");
            }
            (&self.slacked_x[..], fallback, 2)
        } else {
            self.slacked_x.copy_from_slice(self.solver.x());
            for j in 0..N_LON {
                qp.a[(rows + j, slack_col + j)] = 1.0;
                qp.b[rows + j] = 0.0;
            }
            match self.solver.resume(&qp.p, &qp.q, &qp.a, &qp.b, rows + N_LON) {
                ActiveSetOutcome::Solved => (self.solver.x(), SolveStatus::Solved, 2),
                ActiveSetOutcome::Infeasible => {
                    core.stats.failures += 1;
                    self.refutation.clear();
                    self.refutation.extend_from_slice(self.solver.proof());
                    (&self.slacked_x[..], fallback, 2)
                }
                ActiveSetOutcome::Failed => return None,
            }
        };
        let iterations = self.solver.iterations;
        core.stats.solves += solves;
        core.stats.active_set += solves;
        Some(core.accept(&x[..nv], status, iterations))
    }
}

/// Whether `proof` (rows of the hard QP and weights y >= 0, the rows at and
/// after `rows` those holding the slacks at zero) shows on this step's rows
/// that the hard QP has no solution. A hard-feasible point has its slacks at
/// zero and its inputs in their box, so c'v = y'A z <= y'b + tol (c: the
/// combination over the first `nv` variables), while c'v is at least its
/// least over the input box (`input_min`): a least value above y'b + tol, with
/// a margin for rounding, leaves no point. The weights are those of the last
/// step's proof (the Farkas certificate of the dual method's infeasible row):
/// in a gust the same rows stay infeasible from step to step, and trying them
/// is a pass over about 26 rows where the hard solve from the slacked optimum
/// takes the method 7-19 steps.
fn refutes(
    solver: &DualActiveSet,
    b: &[f64],
    (nv, rows): (usize, usize),
    proof: &[(usize, f64)],
    (c, g): (&mut [f64], &mut [f64]),
    input_min: impl Fn(&[f64], &mut [f64]) -> Option<(f64, f64)>,
) -> bool {
    if proof.is_empty() {
        return false;
    }
    let c = &mut c[..nv];
    c.fill(0.0);
    let (mut yb, mut tol, mut scale) = (0.0, 0.0, 0.0);
    for &(i, y) in proof {
        if i >= rows {
            // s_j <= 0, held to the feasibility tolerance.
            tol += y * FEAS_TOL;
            continue;
        }
        for (ck, a) in c.iter_mut().zip(solver.row(i)) {
            *ck += y * a;
        }
        yb += y * b[i];
        tol += y * FEAS_TOL * (1.0 + b[i].abs());
        scale += (y * b[i]).abs();
    }
    match input_min(c, &mut g[..nv]) {
        Some((least, least_scale)) => least > yb + tol + 1e-9 * (1.0 + scale + least_scale),
        None => false,
    }
}

/// The least c'v over the v whose inputs lie in the box [`input_rows`] writes
/// (`lo_i + t_i <= du_i = su_i v + su0_i <= hi_i - t_i`), with the scale of its
/// terms; None where that is not a box in other coordinates (Su not lower
/// triangular with a nonzero diagonal, a side empty or not finite). Input i
/// depends on v_0..v_i, so du = Su v + su0 is a bijection and c'v = g'(du - su0)
/// with Su' g = c, least at one corner per component.
pub fn input_box_min(
    cond: &Condensed,
    (lo, hi): (&[InputVector], &[InputVector]),
    tight: Option<&[InputVector]>,
    c: &[f64],
    g: &mut [f64],
) -> Option<(f64, f64)> {
    let n = 2 * cond.len;
    let ld = cond.su.nrows();
    if ld < n || cond.su.ncols() < n || c.len() < n || g.len() < n || lo.len() < cond.len || hi.len() < cond.len {
        return None;
    }
    let su = cond.su.as_slice();
    for k in (0..n).rev() {
        let col = &su[k * ld..k * ld + n];
        let d = col[k];
        if !(d != 0.0 && d.is_finite()) || col[..k].iter().any(|&v| v != 0.0) {
            return None;
        }
        let s: f64 = col[k + 1..].iter().zip(&g[k + 1..n]).map(|(a, gj)| a * gj).sum();
        g[k] = (c[k] - s) / d;
    }
    let (mut least, mut scale) = (0.0, 0.0);
    for i in 0..cond.len {
        for r in 0..2 {
            let k = 2 * i + r;
            let t = tight.map(|t| t[i][r]).unwrap_or(0.0);
            let (l, h) = (lo[i][r] + t, hi[i][r] - t);
            if !(l <= h && l.is_finite() && h.is_finite()) {
                return None;
            }
            let corner = if g[k] > 0.0 { l } else { h };
            least += g[k] * (corner - cond.su0[k]);
            scale += (g[k] * corner).abs() + (g[k] * cond.su0[k]).abs();
        }
    }
    least.is_finite().then_some((least, scale))
}

/// Writes rows `sign * (M[row] v + m0[row]) - slack <= rhs` into the QP.
pub struct Rows<'a> {
    pub qp: &'a mut DenseQp,
    pub row: usize,
}

impl Rows<'_> {
    /// One row from a condensed matrix row: `sign * (src[src_row, :nv] v + off) - s_coef s_col <= rhs`.
    #[allow(clippy::too_many_arguments)]
    pub fn affine(
        &mut self,
        src: &nalgebra::DMatrix<f64>,
        src_row: usize,
        nv: usize,
        sign: f64,
        off: f64,
        rhs: f64,
        slack: Option<(usize, f64)>,
    ) {
        for c in 0..nv {
            self.qp.a[(self.row, c)] = sign * src[(src_row, c)];
        }
        if let Some((col, coef)) = slack {
            self.qp.a[(self.row, col)] = -coef;
        }
        self.qp.b[self.row] = rhs - sign * off;
        self.row += 1;
    }

    /// The row `0 <= 1` in place of a redundant one: the pattern stays, the row
    /// constrains nothing, and its slack sits at 1.
    pub fn void(&mut self) {
        self.qp.b[self.row] = self.qp.void_b[self.row];
        self.row += 1;
    }

    /// `sum coef_i z_{col_i} <= rhs`.
    pub fn sparse(&mut self, entries: &[(usize, f64)], rhs: f64) {
        for &(c, v) in entries {
            self.qp.a[(self.row, c)] += v;
        }
        self.qp.b[self.row] = rhs;
        self.row += 1;
    }
}

/// Scale of one slack variable per state component: the slack is in the
/// paper's units, so one penalty fits all.
pub fn slack_coef(j: usize) -> f64 {
    1.0 / super::settings::state_scale()[j]
}

/// Which sides (upper, lower) of `lo <= dx_i[j] <= hi` the input box alone
/// already keeps, by [`Condensed::reach`] with a 1e-9 relative margin for
/// rounding; none without `screen` or a valid reach. Such a side is written as
/// a void row: the feasible set and so the optimum are unchanged, and the
/// interior-point method no longer carries far-away rows (h near 0 m, V near 0
/// or 60 m/s) whose slacks of thousands cost it iterations (17 -> 10 measured).
pub fn implied_sides(cond: &Condensed, i: usize, j: usize, lo: f64, hi: f64, screen: bool) -> (bool, bool) {
    if !(screen && cond.reach_valid) {
        return (false, false);
    }
    let margin = |b: f64| 1e-9 * (1.0 + b.abs());
    (cond.reach_hi[i][j] <= hi - margin(hi), cond.reach_lo[i][j] >= lo + margin(lo))
}

/// Whether no input sequence in the input box of [`Condensed::reach`] puts
/// dx_i inside `lo <= dx_i <= hi`: on some component the reachable interval
/// misses the box by a margin (1e-4 relative, as the RMPC's empty boxes) far
/// beyond the solvers' feasibility tolerance. Then a QP with these input and
/// state rows hard has no solution; false without a valid reach.
pub fn box_unreachable(cond: &Condensed, i: usize, lo: &LonVector, hi: &LonVector) -> bool {
    cond.reach_valid
        && (0..N_LON).any(|j| {
            let margin = 1e-4 * (1.0 + lo[j].abs() + hi[j].abs());
            cond.reach_hi[i][j] < lo[j] - margin || cond.reach_lo[i][j] > hi[j] + margin || lo[j] - hi[j] > margin
        })
}

/// `lo <= dx_i <= hi` (with the slack of component j if soft); sides that
/// [`implied_sides`] finds redundant are void rows.
#[allow(clippy::too_many_arguments)]
pub fn le_box(
    rows: &mut Rows<'_>,
    cond: &Condensed,
    i: usize,
    nv: usize,
    lo: &LonVector,
    hi: &LonVector,
    slack_col0: Option<usize>,
    screen: bool,
) {
    for j in 0..N_LON {
        let row = N_LON * i + j;
        let off = cond.sx0[row];
        let slack = slack_col0.map(|c| (c + j, slack_coef(j)));
        let (upper_implied, lower_implied) = implied_sides(cond, i, j, lo[j], hi[j], screen);
        if upper_implied {
            rows.void();
        } else {
            rows.affine(&cond.sx, row, nv, 1.0, off, hi[j], slack);
        }
        if lower_implied {
            rows.void();
        } else {
            rows.affine(&cond.sx, row, nv, -1.0, off, -lo[j], slack);
        }
    }
}

/// `lo <= du_i <= hi` for i in 0..len.
pub fn input_rows(
    rows: &mut Rows<'_>,
    cond: &Condensed,
    nv: usize,
    lo: &[InputVector],
    hi: &[InputVector],
    tight: Option<&[InputVector]>,
) {
    for i in 0..cond.len {
        for r in 0..2 {
            let row = 2 * i + r;
            let t = tight.map(|t| t[i][r]).unwrap_or(0.0);
            rows.affine(&cond.su, row, nv, 1.0, cond.su0[row], hi[i][r] - t, None);
            rows.affine(&cond.su, row, nv, -1.0, cond.su0[row], -(lo[i][r] + t), None);
        }
    }
}

/// Slack variables s >= 0 with cost `w (sum s + 1/2 sum s^2)`.
pub fn slack_rows_and_cost(rows: &mut Rows<'_>, col0: usize, weight: f64) {
    for j in 0..N_LON {
        rows.sparse(&[(col0 + j, -1.0)], 0.0);
        rows.qp.q[col0 + j] += weight;
        rows.qp.p[(col0 + j, col0 + j)] += weight;
    }
}
