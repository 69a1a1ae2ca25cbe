//! The MPC and tube MPC QP in sparse (uncondensed) form: inputs and states
//! are both variables, `z = [du_0, dx_1, du_1, dx_2, ..., du_{N-1}, dx_N, s]`,
//! and the prediction enters as equalities
//! `dx_{i+1} - Ad_i dx_i - Bd_i du_i = d_i` (`Ad_0 dx0 + d_0` on the right for i = 0).
//! The cost is block diagonal (`2R`, `2Q`, the terminal matrix) and every input
//! and state limit is a single entry, so Clarabel's KKT system is banded with
//! 7x7 blocks: measured ~35 us per interior-point iteration against ~55 us for
//! the condensed form's dense rows. The constraints and cost are those of
//! `mpc::fill_regulator` row by row (same order; for the tube the state box at
//! N is merged into the terminal rows), so the optimum is the same;
//! `tests/formulations.rs` checks it. The tube MPC's tightening is the
//! condensed tubes' (`Condensed::tubes`), which the sparse form needs without
//! the rest of the condensation.

use sim::dynamics::{LonVector, N_LON};

use super::common::{implied_sides, slack_coef, Core};
use super::condense::Condensed;
use super::mpc::{regulator_rows, Robust};
use super::qp::SparseQp;
use super::ControlError;

/// Variables per step: du_i (2) then dx_{i+1} (5).
pub(crate) const STRIDE: usize = 2 + N_LON;

pub(crate) fn du(i: usize) -> usize {
    STRIDE * i
}

/// dx_i for i >= 1 (dx_0 is the measurement).
pub(crate) fn dx(i: usize) -> usize {
    STRIDE * (i - 1) + 2
}

/// An empty sparse regulator QP of horizon n.
fn new_qp(n: usize, robust: bool, soft: bool) -> Result<SparseQp, ControlError> {
    let vars = STRIDE * n + if soft { N_LON } else { 0 };
    SparseQp::new(vars, N_LON * n, N_LON * n + regulator_rows(n, robust, soft))
}

/// Fills the sparse regulator QP for the current prediction (`core.pred`, and
/// for the tube `core.cond`'s tubes); `screen` voids the implied state rows.
pub(crate) fn fill(core: &Core, qp: &mut SparseQp, soft: bool, robust: Option<&Robust>, screen: bool) {
    qp.begin();
    let n = core.pred.len;
    let slack_at = soft.then_some(STRIDE * n);
    regulation_cost(core, qp, n, 1.0);
    dynamics(core, qp);
    let mut row = inequalities(core, qp, robust, screen, slack_at);
    if let Some(c) = slack_at {
        slack_rows_and_cost(core, qp, &mut row, c);
    }
    debug_assert_eq!(row, qp.m);
}

/// Whether `z` (the variables of the hard QP) satisfies every inequality row
/// [`fill`] writes, without writing them: the fast path's check, which needs
/// neither the cost nor the dynamics (`z` satisfies those by construction).
pub(crate) fn holds(core: &Core, z: &[f64], robust: Option<&Robust>, screen: bool) -> bool {
    let mut check = Holds { z, holds: true };
    inequalities(core, &mut check, robust, screen, None);
    check.holds
}

/// The input box, the state boxes and the tube's terminal rows, from the row
/// after the dynamics on; the row after them.
fn inequalities(core: &Core, rows: &mut impl BoxRows, robust: Option<&Robust>, screen: bool, slack_at: Option<usize>) -> usize {
    let pred = &core.pred;
    let cond = &core.cond;
    let n = pred.len;
    let mut row = N_LON * n;
    input_box(core, rows, &mut row, robust.is_some());
    let tight = |i: usize| {
        let t = if robust.is_some() { cond.tube_x[i] } else { LonVector::zeros() };
        (pred.x_lo[i] + t, pred.x_hi[i] - t)
    };
    for i in 1..=n {
        let (lo, hi) = tight(i);
        // The tube bounds dx_N twice, by the state box and by Omega, with the
        // same coefficients (and slack): only the tighter side of each pair
        // constrains, so the terminal rows carry both and the state rows at N
        // are void. Two parallel rows would make the KKT system nearly singular
        // when both are active, and cost iterative-refinement steps.
        state_box(rows, cond, &mut row, i, &lo, &hi, !(i == n && robust.is_some()), slack_at, screen);
    }
    if let Some(r) = robust {
        // dx_N + f tube_N inside Omega (and the state box).
        let half = r.terminal.radius - cond.tube_x[n] * r.terminal_tube_scale;
        let (lo, hi) = tight(n);
        let (lo, hi) = ((r.terminal.centre - half).sup(&lo), (r.terminal.centre + half).inf(&hi));
        state_box(rows, cond, &mut row, n, &lo, &hi, true, slack_at, screen);
    }
    row
}

/// Where the single-entry rows of the boxes go: the QP's data, or a check of
/// a point against them.
pub(crate) trait BoxRows {
    /// `sign z_col - coef s <= bound` at `row` (slack `s` at column `slack.0`,
    /// `coef` `slack.1`); a void row (`bound` None) constrains nothing.
    fn single(&mut self, row: usize, col: usize, sign: f64, bound: Option<f64>, slack: Option<(usize, f64)>);
}

impl BoxRows for SparseQp {
    fn single(&mut self, row: usize, col: usize, sign: f64, bound: Option<f64>, slack: Option<(usize, f64)>) {
        // A void row keeps its entries in the pattern, at zero: `0 <= 1` after scaling.
        let on = if bound.is_some() { 1.0 } else { 0.0 };
        self.a(row, col, on * sign);
        if let Some((c, coef)) = slack {
            self.a(row, c, -on * coef);
        }
        self.b[row] = bound.unwrap_or(self.void_b[row]);
    }
}

/// The rows a point with every slack zero satisfies.
struct Holds<'a> {
    z: &'a [f64],
    holds: bool,
}

impl BoxRows for Holds<'_> {
    fn single(&mut self, _row: usize, col: usize, sign: f64, bound: Option<f64>, _slack: Option<(usize, f64)>) {
        if let Some(b) = bound {
            // False for a NaN, as for a violated row.
            self.holds &= sign * self.z[col] <= b;
        }
    }
}

/// Slack variables s >= 0 at columns `col0..col0 + 5`, cost `w (sum s + 1/2 sum s^2)`.
pub(crate) fn slack_rows_and_cost(core: &Core, qp: &mut SparseQp, row: &mut usize, col0: usize) {
    let weight = core.settings.slack_weight;
    for j in 0..N_LON {
        qp.a(*row, col0 + j, -1.0);
        qp.b[*row] = 0.0;
        *row += 1;
        qp.q[col0 + j] += weight;
        qp.p(col0 + j, col0 + j, weight);
    }
}

/// Adds `scale` times the Hessian of `sum du'R du + sum_{0<i<N} dx'Q dx + dx_N' T dx_N`
/// over the first `STRIDE n` variables.
pub(crate) fn regulation_cost(core: &Core, qp: &mut SparseQp, n: usize, scale: f64) {
    let w = &core.weights;
    for i in 0..n {
        for r in 0..2 {
            qp.p(du(i) + r, du(i) + r, scale * 2.0 * w.r[r]);
        }
    }
    for i in 1..n {
        for r in 0..N_LON {
            qp.p(dx(i) + r, dx(i) + r, scale * 2.0 * w.q[r]);
        }
    }
    let term = core.terminal_matrix();
    for c in 0..N_LON {
        for r in 0..=c {
            qp.p(dx(n) + r, dx(n) + c, scale * (term[(r, c)] + term[(c, r)]));
        }
    }
}

/// The prediction as the equality rows 0..5N.
pub(crate) fn dynamics(core: &Core, qp: &mut SparseQp) {
    let pred = &core.pred;
    for i in 0..pred.len {
        let pt = &pred.point[i];
        let rhs = pred.drift[i] + if i == 0 { pt.ad * pred.dx0 } else { LonVector::zeros() };
        for r in 0..N_LON {
            let row = N_LON * i + r;
            qp.a(row, dx(i + 1) + r, 1.0);
            if i > 0 {
                for j in 0..N_LON {
                    qp.a(row, dx(i) + j, -pt.ad[(r, j)]);
                }
            }
            for c in 0..2 {
                qp.a(row, du(i) + c, -pt.bd[(r, c)]);
            }
            qp.b[row] = rhs[r];
        }
    }
}

/// The input box from `*row` on, tightened by the input tube if `tight`.
pub(crate) fn input_box(core: &Core, rows: &mut impl BoxRows, row: &mut usize, tight: bool) {
    let (pred, cond) = (&core.pred, &core.cond);
    for i in 0..pred.len {
        for r in 0..2 {
            let t = if tight { cond.tube_u[i][r] } else { 0.0 };
            rows.single(*row, du(i) + r, 1.0, Some(pred.u_hi[i][r] - t), None);
            rows.single(*row + 1, du(i) + r, -1.0, Some(-(pred.u_lo[i][r] + t)), None);
            *row += 2;
        }
    }
}

/// `lo <= dx_i <= hi` as single-entry rows from `*row` on, with the slack of
/// component j at column `slack_col0 + j` if given; sides [`implied_sides`]
/// finds redundant, or every side if not `keep`, are void rows.
#[allow(clippy::too_many_arguments)]
pub(crate) fn state_box(
    rows: &mut impl BoxRows,
    cond: &Condensed,
    row: &mut usize,
    i: usize,
    lo: &LonVector,
    hi: &LonVector,
    keep: bool,
    slack_col0: Option<usize>,
    screen: bool,
) {
    for j in 0..N_LON {
        let (upper_implied, lower_implied) = implied_sides(cond, i, j, lo[j], hi[j], screen);
        for (sign, bound, implied) in [(1.0, hi[j], upper_implied), (-1.0, -lo[j], lower_implied)] {
            let bound = (!implied && keep).then_some(bound);
            rows.single(*row, dx(i) + j, sign, bound, slack_col0.map(|c| (c + j, slack_coef(j))));
            *row += 1;
        }
    }
}

/// Builds hard and soft sparse regulator QPs on the nominal context at xi = 0
/// (unscreened, so that Clarabel's equilibration sees every row).
pub(crate) fn build_pair(core: &mut Core, robust: Option<&Robust>) -> Result<(SparseQp, SparseQp), ControlError> {
    let n = core.settings.horizon;
    let mut hard = new_qp(n, robust.is_some(), false)?;
    let mut soft = new_qp(n, robust.is_some(), true)?;
    let ctx = core.nominal_context(0.0);
    core.predict_sparse(&ctx, n, robust.is_some());
    fill(core, &mut hard, false, robust, false);
    fill(core, &mut soft, true, robust, false);
    hard.init(core.settings.clarabel())?;
    soft.init(core.settings.clarabel())?;
    Ok((hard, soft))
}

#[cfg(test)]
mod tests {
    use super::super::common::{implied_sides, Core};
    use super::super::ControllerSettings;

    /// At trim the input box cannot take V to 0 or 60 m/s nor h to 0 m within
    /// the 1 s horizon, so those rows are voided; q reaches its limits from the
    /// first step and alpha by the end, so those rows stay. h reaches 4.9 of the
    /// 5 m to 5005 m: from 1 m higher up, that row stays too.
    #[test]
    fn far_rows_are_voided_and_reachable_ones_kept() {
        let ac = sim::Aircraft::default_aircraft();
        let m = sim::lpv::LpvModel::fit(&ac, 40.0, 5000.0, 1).unwrap().model;
        // The paper's box: the h <= 5005 m rows are the subject.
        let s = ControllerSettings { state_limits: crate::control::StateLimits::Paper, ..ControllerSettings::default() };
        let mut core = Core::new(&s, &m, s.limits_si(&ac)).unwrap();
        let n = core.settings.horizon;
        let mut ctx = core.nominal_context(0.5);
        for h_offset in [0.0, 1.0] {
            ctx.state[4] = ctx.reference.state[4] + h_offset;
            core.predict_sparse(&ctx, n, false);
            core.cond.reach(&core.pred, false);
            let sides = |i: usize, j: usize| implied_sides(&core.cond, i, j, core.pred.x_lo[i][j], core.pred.x_hi[i][j], true);
            for i in 1..=n {
                assert_eq!(sides(i, 0), (true, true), "V at step {i}");
                assert_eq!(sides(i, 3), (false, false), "q at step {i}");
                assert!(sides(i, 4).1, "h >= 0 m at step {i}");
            }
            assert_eq!(sides(n, 1), (false, false), "alpha at step N");
            assert_eq!(sides(n, 4).0, h_offset == 0.0, "h <= 5005 m at step N, {h_offset} m above the reference");
            assert_eq!(implied_sides(&core.cond, n, 0, -1e3, 1e3, false), (false, false), "no screening when off");
        }
    }
}
