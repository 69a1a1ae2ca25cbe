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
//! kept. Where Omega is invariant only against a fraction f < 1 of W (see
//! [`TerminalTable`]), the terminal condition holds the tube of f W, `f t_N`:
//! the full tube can be wider than Omega itself (at xi = 1 fitted at 45 m/s its
//! alpha radius is 0.0133 rad against Omega's 0.0129), which made the condition
//! infeasible at every sample, and Omega promises nothing beyond f W anyway.
//! The state and input tightening keep the full W. The cost is the MPC cost on the nominal trajectory with the DARE
//! terminal weight.

use sim::lpv::LpvModel;

use super::boxes::{max_volume_rci, RciProblem, StateBox, TerminalSet, INVARIANT_AXES};
use super::common::Core;
use super::mpc::{Regulator, Robust};
use super::{ControlContext, ControlError, ControlOutput, ControllerSettings};

/// Omega on a coarse xi grid (11 points, like the paper's LPV grid), interpolated.
///
/// At each point Omega is the maximum-volume box that is robust control
/// invariant on the axes V, alpha, theta, q against the largest fraction
/// `w_fraction` of the disturbance box W for which such a box exists (found by
/// bisection; 1 when the full W is feasible). See CONTROLLERS.md for why the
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
                x_hi: (l.x_max - xe).inf(&t),
                invariant: INVARIANT_AXES,
            };
            let (p, set, f) = largest_rci(&p).map_err(|e| ControlError::TerminalSet(format!("at xi = {xi:.1}: {e}")))?;
            problems.push(p);
            sets.push(set);
            w_fraction.push(f);
        }
        Ok(Self { problems, sets, w_fraction })
    }

    /// The fraction of W Omega is invariant against at `xi`: the smaller of the
    /// two grid points around it (the interpolated box is not checked between them).
    pub fn w_fraction_at(&self, xi: f64) -> f64 {
        let n = self.w_fraction.len();
        let x = xi.clamp(0.0, 1.0) * (n - 1) as f64;
        let i = (x.floor() as usize).min(n - 2);
        self.w_fraction[i].min(self.w_fraction[i + 1])
    }

    pub fn at(&self, xi: f64) -> StateBox {
        let n = self.sets.len();
        let x = xi.clamp(0.0, 1.0) * (n - 1) as f64;
        let i = (x.floor() as usize).min(n - 2);
        self.sets[i].omega.lerp(&self.sets[i + 1].omega, x - i as f64)
    }
}

#[derive(Debug)]
pub struct TubeMpc {
    pub(crate) core: Core,
    pub(crate) omega: TerminalTable,
    qps: Regulator,
}

impl TubeMpc {
    pub fn new(settings: &ControllerSettings, model: &LpvModel) -> Result<Self, ControlError> {
        let mut core = Core::new(settings, model)?;
        let omega = TerminalTable::new(&core)?;
        let robust = Robust { terminal: omega.at(0.0), terminal_w_fraction: omega.w_fraction_at(0.0) };
        let qps = Regulator::new(&mut core, Some(&robust), true)?;
        Ok(Self { core, omega, qps })
    }

    pub fn set_model(&mut self, model: &LpvModel) -> Result<(), ControlError> {
        let mut core = self.core.clone();
        core.set_model(model)?;
        let omega = TerminalTable::new(&core)?;
        self.core = core;
        self.omega = omega;
        Ok(())
    }

    /// The terminal sets on the xi grid.
    pub fn terminal_table(&self) -> &TerminalTable {
        &self.omega
    }

    pub fn step(&mut self, ctx: &ControlContext) -> ControlOutput {
        if !ctx.is_finite() {
            return self.core.fall_back(ctx, 0);
        }
        let n = self.core.settings.horizon;
        self.qps.predict(&mut self.core, ctx, true, true);
        let xi_n = self.core.pred.xi[n];
        let robust = Robust { terminal: self.omega.at(xi_n), terminal_w_fraction: self.omega.w_fraction_at(xi_n) };
        self.qps.solve_chain(&mut self.core, ctx, Some(&robust))
    }
}
