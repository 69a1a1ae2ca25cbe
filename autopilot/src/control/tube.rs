//! Robust MPC by constraint tightening on the pre-stabilised loop
//! (Chisci, Rossiter, Zappa 2001), the box form of the tube of Mayne, Seron,
//! Rakovic (2005).
//!
//! Inputs are `u_i = K_i dx_i + v_i` with K_i the LQR gain at the predicted
//! xi_i; the QP chooses the perturbations v_i. The error e = x - x_nominal of
//! the loop closed by K obeys `e_{i+1} = (Ad_i + Bd_i K_i) e_i + w_i`, so from
//! e_0 = 0 it lies in `F_i = sum_{j<i} Phi_cl(i, j+1) W`, whose box hull has
//! radius `t_i = sum_{j<i} |Phi_cl(i, j+1)| r_w` (exact box hull of a
//! Minkowski sum of boxes' linear images). This converges as i grows whenever
//! Ad + Bd K is stable (the box recursion `|Acl| t + r_w` would need the
//! stronger rho(|Acl|) < 1). Constraints are tightened accordingly:
//! `dx_i in X ⊖ t_i`, `du_i in U ⊖ |K_i Phi_cl| r_w`, and the terminal
//! condition `dx_N + [-t_N, t_N] ⊆ Omega(xi_N)` with Omega the maximum-volume
//! RCI box, so the true state at step N is inside a set from which it can be
//! kept. The cost is the MPC cost on the nominal trajectory with the DARE
//! terminal weight.

use std::sync::Arc;

use sim::lpv::LpvModel;
use sim::Aircraft;

use super::boxes::{max_volume_rci, RciProblem, StateBox, TerminalSet, INVARIANT_AXES};
use super::common::ActiveSetQp;
use super::common::Core;
use super::disturbance::DisturbanceObserver;
use super::mpc::{active_set_qp, Regulator, Robust};
use super::{ControlContext, ControlError, ControlOutput, ControllerSettings};

/// Omega on a coarse xi grid (11 points, like the paper's LPV grid), interpolated.
///
/// At each point Omega is the maximum-volume box that is robust control
/// invariant on the axes V, alpha, theta, q against the largest fraction
/// `w_fraction` of the disturbance box W for which such a box exists (found by
/// bisection; 1 when the full W is feasible). See docs/controllers.md for why the
/// altitude axis and the full 100 N m moment admit no invariant box.
#[derive(Clone, Debug)]
pub struct TerminalTable {
    pub problems: Vec<RciProblem>,
    pub sets: Vec<TerminalSet>,
    /// Per grid point, the fraction of r_w the box is invariant against.
    pub w_fraction: Vec<f64>,
}

/// Largest fraction of W (to 1 %) with an RCI box, and that box at 95 % of it
/// (so that it is not degenerate); the problem returned carries the scaled r_w.
fn largest_rci(p: &RciProblem) -> Result<(RciProblem, TerminalSet, f64), ControlError> {
    let scaled = |f: f64| RciProblem { rw: p.rw * f, ..*p };
    if let Ok(set) = max_volume_rci(p) {
        return Ok((*p, set, 1.0));
    }
    let (mut lo, mut hi) = (0.0, 1.0);
    while hi - lo > 0.01 {
        let mid = 0.5 * (lo + hi);
        if max_volume_rci(&scaled(mid)).is_ok() {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    if lo < 0.01 {
        return Err(ControlError::TerminalSet("no invariant box for 1 % of the disturbance bound".into()));
    }
    let f = 0.95 * lo;
    let q = scaled(f);
    Ok((q, max_volume_rci(&q)?, f))
}

impl TerminalTable {
    pub const POINTS: usize = 11;

    pub fn new(core: &Core) -> Result<Self, ControlError> {
        let t = core.settings.terminal_box.to_si();
        let mut problems = Vec::with_capacity(Self::POINTS);
        let mut sets = Vec::with_capacity(Self::POINTS);
        let mut w_fraction = Vec::with_capacity(Self::POINTS);
        for i in 0..Self::POINTS {
            let xi = i as f64 / (Self::POINTS - 1) as f64;
            let pt = core.sched.at(xi);
            let xe = core.sched.trim.state_at(xi);
            let ue = core.sched.trim.input_at(xi);
            let l = &core.limits;
            let p = RciProblem {
                ad: pt.ad,
                bd: pt.bd,
                rw: pt.rw,
                u_lo: l.u_min - ue,
                u_hi: l.u_max - ue,
                x_lo: (l.x_min - xe).sup(&-t),
                x_hi: (l.x_max_at(xi) - xe).inf(&t),
                invariant: INVARIANT_AXES,
            };
            let (p, set, f) = largest_rci(&p).map_err(|e| ControlError::TerminalSet(format!("at xi = {xi:.1}: {e}")))?;
            problems.push(p);
            sets.push(set);
            w_fraction.push(f);
        }
        Ok(Self { problems, sets, w_fraction })
    }

    pub fn at(&self, xi: f64) -> StateBox {
        let (i, s) = self.bracket(xi);
        self.sets[i].omega.lerp(&self.sets[i + 1].omega, s)
    }

    /// The fraction of W that Omega at `xi` is invariant against (interpolated).
    pub fn w_fraction_at(&self, xi: f64) -> f64 {
        let (i, s) = self.bracket(xi);
        self.w_fraction[i] + s * (self.w_fraction[i + 1] - self.w_fraction[i])
    }

    /// The grid interval holding `xi` and the position in it.
    fn bracket(&self, xi: f64) -> (usize, f64) {
        let n = self.sets.len();
        let x = xi.clamp(0.0, 1.0) * (n - 1) as f64;
        let i = (x.floor() as usize).min(n - 2);
        (i, x - i as f64)
    }

    /// The terminal ingredient at `xi`: Omega, and the tube scale that matches the
    /// disturbance Omega is invariant against (see [`TubeMpc`]).
    pub(crate) fn robust_at(&self, xi: f64) -> Robust {
        Robust { terminal: self.at(xi), terminal_tube_scale: self.w_fraction_at(xi) }
    }
}

/// Refuses a tube whose tightened input box is empty at some step of the
/// horizon, at trim on the xi grid of [`TerminalTable`]: the input rows are
/// hard in the slacked QP too, so such a tube has no solution at all and every
/// step would fall back to the trim input (open loop). This is what the paper's
/// Ts = 1 s does: the LQR gain's answer to one sample of W, `|K Phi_cl| r_w`,
/// needs 95 % of throttle at step 1 and 192 % by step 9 at xi = 0, against a
/// 0..100 % range (`TubeMpc` test `refuses_the_paper_sample_time`).
fn check_input_tightening(core: &mut Core) -> Result<(), ControlError> {
    const NAMES: [(&str, f64, &str); 2] = [("elevator", 180.0 / std::f64::consts::PI, "deg"), ("throttle", 100.0, "%")];
    let n = core.settings.horizon;
    for g in 0..TerminalTable::POINTS {
        let xi = g as f64 / (TerminalTable::POINTS - 1) as f64;
        let ctx = core.nominal_context(xi);
        core.predict_sparse(&ctx, n, true);
        for i in 0..n {
            let (lo, hi, t) = (core.pred.u_lo[i], core.pred.u_hi[i], core.cond.tube_u[i]);
            for (r, (name, unit_per_si, unit)) in NAMES.into_iter().enumerate() {
                if lo[r] + t[r] > hi[r] - t[r] {
                    return Err(ControlError::Tightening(format!(
                        "at xi = {xi:.1}, Ts = {} s: the {name} the LQR gain needs against one sample of the disturbance \
                         bound reaches {:.1} {unit} at step {i}, more than half its range {:.1}..{:.1} {unit} about trim, \
                         so the tightened input box is empty and no input sequence is robust",
                        core.settings.sample_time_s,
                        t[r] * unit_per_si,
                        lo[r] * unit_per_si,
                        hi[r] * unit_per_si
                    )));
                }
            }
        }
    }
    Ok(())
}

/// The tube MPC. State and input constraints are tightened by the tube of the
/// full disturbance box W, so they hold over the horizon against any disturbance
/// in W. The terminal condition `dx_N + f t_N inside Omega` uses the tube of
/// `f W`, where f is the fraction of W that Omega is invariant against: no box is
/// invariant against the full W (docs/controllers.md), so recursive feasibility can be
/// certified for disturbances in `f W` only, and asking for the full-W tube inside
/// Omega asks for more than Omega delivers. It is also infeasible where Omega is
/// thinner than the full tube (alpha at xi = 1, 45 m/s: Omega 0.740 deg against a
/// tube of 0.762 deg), which made every step fall back to the slack.
#[derive(Debug)]
pub struct TubeMpc {
    pub(crate) core: Core,
    pub(crate) omega: Arc<TerminalTable>,
    pub(crate) qps: Regulator,
    pub(crate) active: ActiveSetQp,
    pub(crate) observer: DisturbanceObserver,
}

impl TubeMpc {
    pub fn new(settings: &ControllerSettings, model: &LpvModel, aircraft: &Aircraft) -> Result<Self, ControlError> {
        let mut core = Core::new(settings, model, settings.limits_si(aircraft))?;
        check_input_tightening(&mut core)?;
        let omega = super::cache::terminal_table(&core)?;
        let robust = omega.robust_at(0.0);
        let qps = Regulator::new(&mut core, Some(&robust), true)?;
        let active = active_set_qp(settings.horizon, true)?;
        Ok(Self { core, omega, qps, active, observer: DisturbanceObserver::default() })
    }

    pub fn set_model(&mut self, model: &LpvModel) -> Result<(), ControlError> {
        let mut core = self.core.clone();
        core.set_model(model)?;
        check_input_tightening(&mut core)?;
        let omega = super::cache::terminal_table(&core)?;
        self.core = core;
        self.omega = omega;
        self.observer.reset();
        Ok(())
    }

    /// The terminal sets on the xi grid.
    pub fn terminal_table(&self) -> &TerminalTable {
        &self.omega
    }

    pub fn step(&mut self, ctx: &ControlContext) -> ControlOutput {
        self.core.stats.steps += 1;
        if !ctx.is_finite() {
            return self.core.fall_back(ctx, 0);
        }
        let n = self.core.settings.horizon;
        let shifted = self.observer.shift(&self.core, ctx);
        self.qps.predict(&mut self.core, &shifted, true, true);
        let robust = self.omega.robust_at(self.core.pred.xi[n]);
        let out = self.qps.solve_chain(&mut self.core, &mut self.active, &shifted, Some(&robust));
        self.observer.record(&self.core, ctx, &out);
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// At the paper's Ts = 1 s the tightened throttle box is empty (see
    /// [`check_input_tightening`]): the tube refuses to build and says why; at the
    /// default 0.1 s the same aircraft and point build.
    #[test]
    fn refuses_the_paper_sample_time() {
        let ac = Aircraft::default_aircraft();
        let model = LpvModel::fit(&ac, 40.0, 5000.0, 1).unwrap().model;
        match TubeMpc::new(&ControllerSettings::paper_preset(), &model, &ac) {
            Err(ControlError::Tightening(why)) => {
                assert!(why.contains("xi = 0.0") && why.contains("throttle"), "{why}");
            }
            other => panic!("expected a tightening error, got {:?}", other.map(|_| ())),
        }
        assert!(TubeMpc::new(&ControllerSettings::paper_box(), &model, &ac).is_ok());
        assert!(TubeMpc::new(&ControllerSettings::default(), &model, &ac).is_ok());
    }
}
