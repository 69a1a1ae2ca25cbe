//! The exact fast path of the MPC and tube MPC QPs.
//!
//! Without its inequality rows the regulator QP is a linear-quadratic problem
//! on the time-varying prediction `dx_{i+1} = Ad_i dx_i + Bd_i du_i + d_i`
//! with cost `sum_{i<N} dx_i' Q dx_i + du_i' R du_i + dx_N' T dx_N`. Its optimum
//! is one backward Riccati sweep (affine, for the drift) and one forward
//! rollout. The condensed and sparse forms are changes of variables of this
//! problem, so the same optimum fills either. If it satisfies every inequality
//! row the QP holds (screened rows are void and always hold), it satisfies the
//! KKT conditions of the QP with zero multipliers, so it is the QP's optimum
//! (unique: the cost is strictly convex in du), and the interior-point solve can
//! be skipped. Buffers are sized at construction; nothing is allocated per step.

use nalgebra::Matrix2;
use sim::dynamics::{InputVector, LonVector, N_LON};
use sim::linearise::MatrixA;

use super::dare::Gain;
use super::schedule::Prediction;

#[derive(Clone, Debug)]
pub(crate) struct Unconstrained {
    /// Feedback of the optimal policy `du_i = -gain_i dx_i - offset_i`.
    gain: Vec<Gain>,
    offset: Vec<InputVector>,
    /// The optimum: du_0..du_{N-1}, dx_0..dx_N.
    pub du: Vec<InputVector>,
    pub dx: Vec<LonVector>,
    /// The optimum as the decision vector of either form.
    pub z: Vec<f64>,
}

impl Unconstrained {
    /// Buffers for horizons up to `n` and decision vectors up to `vars` entries.
    pub fn new(n: usize, vars: usize) -> Self {
        Self {
            gain: vec![Gain::zeros(); n],
            offset: vec![InputVector::zeros(); n],
            du: vec![InputVector::zeros(); n],
            dx: vec![LonVector::zeros(); n + 1],
            z: vec![0.0; vars],
        }
    }

    /// The optimum of the prediction `p` without inequality rows, for stage
    /// weights `q_w`, `r_w` (diagonal, SI) and terminal matrix `term`. False if a
    /// step's input Hessian `R + Bd' P Bd` is not invertible or a number is not finite.
    pub fn solve(&mut self, p: &Prediction, q_w: &LonVector, r_w: &InputVector, term: &MatrixA) -> bool {
        let n = p.len;
        if n > self.gain.len() {
            return false;
        }
        let q = MatrixA::from_diagonal(q_w);
        let r = Matrix2::from_diagonal(r_w);
        // Value function V_i(x) = x' P x + 2 s' x + const.
        let mut pm = 0.5 * (term + term.transpose());
        let mut s = LonVector::zeros();
        for i in (0..n).rev() {
            let (ad, bd, d) = (&p.point[i].ad, &p.point[i].bd, &p.drift[i]);
            let pb = pm * bd;
            let Some(h_inv) = (r + bd.transpose() * pb).try_inverse() else {
                return false;
            };
            let gain = h_inv * pb.transpose() * ad;
            let ps = pm * d + s;
            let offset = h_inv * (bd.transpose() * ps);
            let acl = ad - bd * gain;
            let next = q + ad.transpose() * pm * acl;
            s = ad.transpose() * (ps - pb * offset);
            pm = 0.5 * (next + next.transpose());
            self.gain[i] = gain;
            self.offset[i] = offset;
        }
        self.dx[0] = p.dx0;
        for i in 0..n {
            let u = -self.gain[i] * self.dx[i] - self.offset[i];
            self.du[i] = u;
            self.dx[i + 1] = p.point[i].ad * self.dx[i] + p.point[i].bd * u + p.drift[i];
        }
        self.du[..n].iter().all(|u| u.iter().all(|v| v.is_finite()))
            && self.dx[..=n].iter().all(|x| x.iter().all(|v| v.is_finite()))
    }

    /// The optimum as the sparse form's `[du_0, dx_1, ..., du_{N-1}, dx_N]`
    /// (`stride` entries per step), the rest of `z` zero.
    pub fn fill_sparse(&mut self, n: usize, stride: usize) -> &[f64] {
        self.z.iter_mut().for_each(|v| *v = 0.0);
        for i in 0..n {
            self.z[stride * i] = self.du[i][0];
            self.z[stride * i + 1] = self.du[i][1];
            for j in 0..N_LON {
                self.z[stride * i + 2 + j] = self.dx[i + 1][j];
            }
        }
        &self.z
    }

    /// The optimum as the condensed form's `v_i = du_i - K_i dx_i` (K of the
    /// prediction, zero without pre-stabilisation), the rest of `z` zero.
    pub fn fill_condensed(&mut self, p: &Prediction) -> &[f64] {
        self.z.iter_mut().for_each(|v| *v = 0.0);
        for i in 0..p.len {
            let v = self.du[i] - p.k[i] * self.dx[i];
            self.z[2 * i] = v[0];
            self.z[2 * i + 1] = v[1];
        }
        &self.z
    }
}

#[cfg(test)]
mod tests {
    use super::super::settings::input_scale;
    use super::super::{ControlContext, Controller, ControllerKind, ControllerSettings, QpForm, Reference, SolveStatus};
    use sim::dynamics::LonVector;
    use sim::lpv::LpvModel;
    use sim::Aircraft;

    /// A deterministic uniform generator in [-1, 1) (xorshift64*).
    struct Uniform(u64);
    impl Uniform {
        fn next(&mut self) -> f64 {
            self.0 ^= self.0 >> 12;
            self.0 ^= self.0 << 25;
            self.0 ^= self.0 >> 27;
            let bits = self.0.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 11;
            2.0 * (bits as f64 / (1u64 << 53) as f64) - 1.0
        }
    }

    /// States around trim at random xi, from small perturbations (every row
    /// inactive) to large ones past the state box (rows active, hard QP infeasible).
    fn random_context(m: &LpvModel, g: &mut Uniform) -> ControlContext {
        let xi = 0.5 + 0.5 * g.next();
        let reference = Reference { state: m.trim.state_at(xi), input: m.trim.input_at(xi) };
        let size = [0.05, 0.3, 1.0, 2.5][((g.next() + 1.0) * 2.0) as usize % 4];
        let d = std::f64::consts::PI / 180.0;
        let dx = LonVector::new(6.0 * g.next(), 3.0 * d * g.next(), 6.0 * d * g.next(), 12.0 * d * g.next(), 20.0 * g.next());
        ControlContext {
            time_s: 0.0,
            state: reference.state + size * dx,
            xi,
            xi_command: 0.5 + 0.5 * g.next(),
            xi_rate_max_per_s: 1.0 / 30.0,
            reference,
        }
    }

    fn hard_multipliers(c: &Controller) -> &[f64] {
        match c {
            Controller::Mpc(c) => c.qps.hard_multipliers(),
            Controller::Tube(c) => c.qps.hard_multipliers(),
            _ => unreachable!(),
        }
    }

    /// A row of Clarabel's solution is active when its multiplier exceeds this
    /// (cost per SI unit of the row; one step of 1 deg alpha error costs 10).
    /// Measured on the states below: at most 3e-6 on every row when the fast path
    /// holds, at least 2.3 on some row when it does not.
    const ACTIVE_MULTIPLIER: f64 = 1e-3;

    /// On 1000 random states per controller, inside and outside the state box:
    /// the fast path (here without the active-set method after it) is taken exactly when Clarabel's solution of the hard QP has
    /// no active row (or no solution at all: then the soft QP runs, as before), and
    /// the first input then agrees with Clarabel's to 1e-6 deg / 1e-6 %. Clarabel's
    /// reference is the condensed form at the default tolerance 1e-8, accurate to
    /// about 1e-7 here; the sparse form's at 1e-8 is off the exact optimum by up to
    /// 2e-4 deg (see `SolverSettings::tol_gap`). When the fast path is not taken the
    /// output is that of the solver alone in the same form, bit for bit (the
    /// controllers keep no state that a taken fast path would leave behind:
    /// both store the plan they output).
    #[test]
    fn fast_path_is_the_qp_optimum_exactly_when_no_row_is_active() {
        let ac = Aircraft::default_aircraft();
        let m = LpvModel::fit(&ac, 40.0, 5000.0, 1).unwrap().model;
        let us = input_scale();
        for kind in [ControllerKind::Mpc, ControllerKind::Tube] {
            let base = ControllerSettings::paper_box();
            let solver_only = |form| ControllerSettings { qp_form: form, unconstrained_fast_path: false, ..base.clone() };
            let base = ControllerSettings { active_set: false, ..base.clone() };
            let mut reference = Controller::new(kind, &solver_only(QpForm::Condensed), &m, &ac).unwrap();
            let mut pairs: Vec<_> = [QpForm::Sparse, QpForm::Condensed]
                .into_iter()
                .map(|form| {
                    let fast = ControllerSettings { qp_form: form, ..base.clone() };
                    (Controller::new(kind, &fast, &m, &ac).unwrap(), Controller::new(kind, &solver_only(form), &m, &ac).unwrap())
                })
                .collect();
            let mut g = Uniform(0x9e37_79b9_7f4a_7c15);
            let (mut taken, mut infeasible) = (0, 0);
            for _ in 0..1000 {
                let ctx = random_context(&m, &mut g);
                let r = reference.step(&ctx);
                let hard = matches!(r.status, SolveStatus::Solved | SolveStatus::AlmostSolved);
                let active = !hard || hard_multipliers(&reference).iter().any(|&z| z > ACTIVE_MULTIPLIER);
                infeasible += usize::from(!hard);
                for (fast, alone) in &mut pairs {
                    let before = fast.stats().fast_path;
                    let a = fast.step(&ctx);
                    let took = fast.stats().fast_path > before;
                    assert_eq!(took, !active, "{kind} {ctx:?}");
                    if took {
                        let de = ((a.elevator - r.elevator) * us[0]).abs();
                        let dt = ((a.throttle - r.throttle) * us[1]).abs();
                        assert!(de <= 1e-6 && dt <= 1e-6, "{kind}: {de:e} deg, {dt:e} % at {ctx:?}");
                    } else {
                        assert_eq!(a, alone.step(&ctx), "{kind}: the solver's output");
                    }
                }
                taken += usize::from(!active);
            }
            // Both classes well represented: free states, active rows, infeasible hard QPs.
            assert!(
                taken > 200 && 1000 - taken - infeasible > 100 && infeasible > 100,
                "{kind}: {taken} taken, {infeasible} infeasible"
            );
        }
    }

    /// On 1000 random states per controller and form, inside and outside the
    /// state box: whenever the fast path is not taken the active-set method
    /// answers (Clarabel's chain is not needed), with the status of Clarabel's
    /// chain (solved when the hard QP has a solution, the slacked fallback when it
    /// has none), and its first input is closer to Clarabel's at a tight tolerance
    /// (1e-10, the tightest at which Clarabel still solves every one of these) than
    /// Clarabel's own at the default 1e-8 is. Measured: within 6.4e-8 deg /
    /// 1.3e-6 % of it when solved (Clarabel at 1e-8: 5e-5 deg / 8.5e-5 %), 3.2e-5
    /// deg / 3.9e-3 % when slacked (Clarabel at 1e-8: 6e-3 deg / 0.23 %: the slack
    /// penalty makes those objectives large, and the tolerance is relative).
    #[test]
    fn active_set_is_clarabels_optimum_where_rows_bind() {
        let ac = Aircraft::default_aircraft();
        let m = LpvModel::fit(&ac, 40.0, 5000.0, 1).unwrap().model;
        let us = input_scale();
        let base = ControllerSettings::paper_box();
        let tight = super::super::SolverSettings { tol_gap: 1e-10, tol_feas: 1e-10, ..Default::default() };
        for kind in [ControllerKind::Mpc, ControllerKind::Tube] {
            let clarabel = ControllerSettings { qp_form: QpForm::Condensed, unconstrained_fast_path: false, ..base.clone() };
            let mut reference =
                Controller::new(kind, &ControllerSettings { solver: tight, ..clarabel.clone() }, &m, &ac).unwrap();
            let mut flown = Controller::new(kind, &clarabel, &m, &ac).unwrap();
            for form in [QpForm::Sparse, QpForm::Condensed] {
                let mut c = Controller::new(kind, &ControllerSettings { qp_form: form, ..base.clone() }, &m, &ac).unwrap();
                let mut g = Uniform(0x9e37_79b9_7f4a_7c15);
                // Worst (deg, %) off the reference, [solved, slacked], of the active set and of Clarabel at 1e-8.
                let (mut ours, mut theirs) = ([(0.0f64, 0.0f64); 2], [(0.0f64, 0.0f64); 2]);
                let mut count = [0; 2];
                for _ in 0..1000 {
                    let ctx = random_context(&m, &mut g);
                    let before = c.stats();
                    let a = c.step(&ctx);
                    let after = c.stats();
                    if after.fast_path > before.fast_path {
                        continue;
                    }
                    let r = reference.step(&ctx);
                    assert!(after.active_set > before.active_set, "{kind} {form:?}: active set not used at {ctx:?}");
                    // Only a hard QP without a solution counts as a failed solve.
                    let failed = usize::from(!matches!(r.status, SolveStatus::Solved | SolveStatus::AlmostSolved));
                    assert_eq!(after.failures, before.failures + failed as u64, "{kind} {form:?}");
                    let expected = match r.status {
                        SolveStatus::Solved | SolveStatus::AlmostSolved => SolveStatus::Solved,
                        other => other,
                    };
                    assert_eq!(a.status, expected, "{kind} {form:?} at {ctx:?}");
                    let k = usize::from(a.status != SolveStatus::Solved);
                    count[k] += 1;
                    let off = |o: &super::super::ControlOutput| {
                        (((o.elevator - r.elevator) * us[0]).abs(), ((o.throttle - r.throttle) * us[1]).abs())
                    };
                    let (de, dt) = off(&a);
                    let (le, lt) = off(&flown.step(&ctx));
                    ours[k] = (ours[k].0.max(de), ours[k].1.max(dt));
                    theirs[k] = (theirs[k].0.max(le), theirs[k].1.max(lt));
                }
                for (k, (name, bound)) in [("solved", (1e-6, 1e-5)), ("slacked", (1e-3, 1e-2))].into_iter().enumerate() {
                    let ((de, dt), (le, lt)) = (ours[k], theirs[k]);
                    assert!(
                        de <= bound.0 && dt <= bound.1 && de <= le && dt <= lt,
                        "{kind} {form:?} {name}: {de:e} deg, {dt:e} % off (Clarabel at 1e-8: {le:e} deg, {lt:e} %)"
                    );
                }
                // Both binding classes well represented: active rows, and hard QPs without a solution.
                assert!(count[0] > 100 && count[1] > 100, "{kind} {form:?}: {count:?} solved, slacked");
            }
        }
    }

    /// Runs of binding states one control step apart (the state and xi moving
    /// a little, as in a gust): where the last step's proof that the hard QP
    /// has no solution holds again it replaces the hard solve, and the status
    /// and first input stay Clarabel's chain's (every proof taken again is
    /// also checked against the hard solve in debug builds). Measured: 30 of
    /// 186 slacked MPC steps and 65 of 390 tube steps refuted so here (these
    /// states lie far outside the box; in the moderate gust 240 of 250).
    #[test]
    fn a_proof_taken_again_refutes_only_hard_qps_without_a_solution() {
        let ac = Aircraft::default_aircraft();
        let m = LpvModel::fit(&ac, 40.0, 5000.0, 1).unwrap().model;
        let us = input_scale();
        let base = ControllerSettings::paper_box();
        for kind in [ControllerKind::Mpc, ControllerKind::Tube] {
            let clarabel = ControllerSettings { qp_form: QpForm::Condensed, unconstrained_fast_path: false, ..base.clone() };
            let mut reference = Controller::new(kind, &clarabel, &m, &ac).unwrap();
            let mut c = Controller::new(kind, &base, &m, &ac).unwrap();
            let mut g = Uniform(0x2545_f491_4f6c_dd1d);
            let (mut refuted, mut slacked) = (0, 0);
            for _ in 0..150 {
                let mut ctx = random_context(&m, &mut g);
                let drift = LonVector::new(0.05 * g.next(), 0.002 * g.next(), 0.002 * g.next(), 0.005 * g.next(), 0.1 * g.next());
                for _ in 0..5 {
                    let before = c.stats();
                    let a = c.step(&ctx);
                    let r = reference.step(&ctx);
                    let expected = match r.status {
                        SolveStatus::Solved | SolveStatus::AlmostSolved => SolveStatus::Solved,
                        other => other,
                    };
                    assert_eq!(a.status, expected, "{kind} at {ctx:?}");
                    if a.status != SolveStatus::Solved {
                        slacked += 1;
                        let (de, dt) = (((a.elevator - r.elevator) * us[0]).abs(), ((a.throttle - r.throttle) * us[1]).abs());
                        assert!(de <= 0.1 && dt <= 1.0, "{kind}: {de} deg, {dt} % off Clarabel's slacked optimum");
                    }
                    refuted += c.stats().refuted - before.refuted;
                    ctx.state += drift;
                    ctx.xi = (ctx.xi + 0.003).min(1.0);
                }
            }
            assert!(slacked > 100 && refuted > 10, "{kind}: {refuted} refuted of {slacked} slacked steps");
        }
    }
}
