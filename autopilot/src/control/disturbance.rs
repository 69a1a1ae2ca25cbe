//! Offset-free MPC: a disturbance estimator and a steady-state target
//! (Pannocchia and Rawlings 2003; Maeder, Borrelli and Morari 2009), for the
//! MPC and the tube MPC.
//!
//! The prediction model is augmented with a constant disturbance on every state,
//! `dx_{k+1} = Ad dx_k + Bd du_k + d_k` (n_d = n_y = 5: the whole state is
//! measured), which takes up the paper's force and moment disturbances, the
//! nonlinearity the LPV fit leaves out and a reference that is not an exact
//! equilibrium of the model alike. With the state measured, the estimate is the
//! one-step prediction error filtered by a first-order lag of time constant tau:
//! `d_k = d_{k-1} + (1 - e^{-Ts/tau}) (x_k - x_pred_k - d_{k-1})`, where
//! `x_pred_k` is the model's prediction from the last sample without disturbance.
//!
//! Target: the steady state `(xs, us)` of the augmented model at which the
//! tracked outputs V and h sit on their references,
//! `[Ad - I, Bd; C, 0] [xs; us] = [-d; 0]`, C picking V and h. The controllers
//! regulate to the reference shifted by it, so the deviation dynamics about the
//! target are the nominal model again: the QP, its constraints (absolute limits,
//! moved with the reference) and its fast path stay as they are. At a steady
//! state of the closed loop the estimate equals the true prediction error, so V
//! and h have no offset whatever the constant disturbance.

use nalgebra::{SMatrix, SVector};
use serde::{Deserialize, Serialize};

use sim::dynamics::{idx, InputVector, LonVector, N_LON};

use super::common::Core;
use super::schedule::predicted_xi;
use super::{ControlContext, ControlError, ControlOutput, Reference};

/// Indices of the tracked outputs in the state: airspeed and altitude.
const TRACKED: [usize; 2] = [idx::AIRSPEED, idx::ALTITUDE];
/// How far below its upper bound the target keeps alpha, rad (1 deg): room for the
/// gusts the estimate has not seen yet, so that cancelling a lift loss does not
/// park the reference on the stall margin.
const TARGET_ALPHA_MARGIN_RAD: f64 = 1.0 * std::f64::consts::PI / 180.0;
/// Size of the target system: five states and two inputs.
const N_TARGET: usize = N_LON + 2;

/// The disturbance estimator's settings (`ControllerSettings::offset_free`).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct OffsetFreeSettings {
    /// Estimate the disturbance and regulate to the target it gives (MPC and tube MPC).
    pub enabled: bool,
    /// Time constant tau of the estimate's first-order filter, s. Short, the
    /// estimate follows the paper's 1 rad/s disturbance (phase lag atan(tau x 1 rad/s))
    /// but fights the short period where the model is least right, near the stall
    /// in turbulence; the default is the shortest measured to keep moderate
    /// turbulence at the paper's point free of fallbacks (docs/controllers.md).
    pub time_constant_s: f64,
}

impl Default for OffsetFreeSettings {
    fn default() -> Self {
        Self { enabled: false, time_constant_s: 0.5 }
    }
}

impl OffsetFreeSettings {
    pub fn validate(&self) -> Result<(), ControlError> {
        if !(self.time_constant_s.is_finite() && self.time_constant_s > 0.0 && self.time_constant_s <= 100.0) {
            return Err(ControlError::InvalidSettings {
                field: "offset_free.time_constant_s",
                reason: "must be in (0, 100] s".into(),
            });
        }
        Ok(())
    }
}

/// The estimator's state between samples. Allocation-free.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct DisturbanceObserver {
    /// Disturbance estimate d, per sample (m/s, rad, rad, rad/s, m).
    estimate: LonVector,
    /// The model's prediction of the next measured state without disturbance.
    predicted: Option<LonVector>,
}

impl DisturbanceObserver {
    /// Forgets the estimate (a new model or a state jump makes it meaningless).
    pub fn reset(&mut self) {
        *self = Self::default();
    }

    /// Updates the estimate from the measured state and returns the context with
    /// its reference moved to the target. Disabled, the context as it is.
    pub fn shift(&mut self, core: &Core, ctx: &ControlContext) -> ControlContext {
        let s = core.settings.offset_free;
        if !s.enabled {
            return *ctx;
        }
        if let Some(pred) = self.predicted {
            let gain = 1.0 - (-core.settings.sample_time_s / s.time_constant_s).exp();
            let next = self.estimate + gain * (ctx.state - pred - self.estimate);
            self.estimate = if next.iter().all(|v| v.is_finite()) { next } else { LonVector::zeros() };
        }
        let (xs, us) = target(core, ctx, &self.estimate).unwrap_or((LonVector::zeros(), InputVector::zeros()));
        let scale = scale_into_limits(core, ctx, &xs, &us);
        let mut out = *ctx;
        out.reference = Reference { state: ctx.reference.state + scale * xs, input: ctx.reference.input + scale * us };
        out
    }

    /// Records the model's prediction of the next state from this sample's state
    /// and the input sent (`ctx` is the unshifted context: the linearisation
    /// point is the reference, its trim drift with the morph included).
    pub fn record(&mut self, core: &Core, ctx: &ControlContext, out: &ControlOutput) {
        if !core.settings.offset_free.enabled {
            return;
        }
        let sched = &core.sched;
        let xi0 = predicted_xi(ctx, sched.ts, 0);
        let xi1 = predicted_xi(ctx, sched.ts, 1);
        let pt = sched.at(xi0);
        let mut drift = sched.trim.state_at(xi1) - sched.trim.state_at(xi0);
        // A climbing or descending reference moves along its own path meanwhile.
        let r = &ctx.reference.state;
        drift[idx::ALTITUDE] += sched.ts * r[idx::AIRSPEED] * (r[idx::THETA] - r[idx::ALPHA]).sin();
        let du = InputVector::new(out.elevator, out.throttle) - ctx.reference.input;
        let pred = ctx.reference.state + drift + pt.ad * (ctx.state - ctx.reference.state) + pt.bd * du;
        self.predicted = if pred.iter().all(|v| v.is_finite()) { Some(pred) } else { None };
    }
}

/// The largest fraction in [0, 1] of the target offset that keeps the shifted
/// reference inside the state and input limits: a disturbance beyond the
/// aircraft's authority (a gust that would ask for alpha past the stall margin)
/// is cancelled only as far as the limits allow, so the reference never asks
/// the QP for a state it must not reach.
fn scale_into_limits(core: &Core, ctx: &ControlContext, xs: &LonVector, us: &InputVector) -> f64 {
    let l = &core.limits;
    let x_hi = l.x_max_at(ctx.xi);
    let room = |r: f64, t: f64, lo: f64, hi: f64| {
        let free = if t > 0.0 { hi - r } else { r - lo };
        if t == 0.0 {
            1.0
        } else {
            (free / t.abs()).max(0.0)
        }
    };
    let mut scale: f64 = 1.0;
    for j in 0..N_LON {
        let hi = if j == 1 { x_hi[j] - TARGET_ALPHA_MARGIN_RAD } else { x_hi[j] };
        scale = scale.min(room(ctx.reference.state[j], xs[j], l.x_min[j], hi));
    }
    for j in 0..2 {
        scale = scale.min(room(ctx.reference.input[j], us[j], l.u_min[j], l.u_max[j]));
    }
    if scale.is_finite() {
        scale
    } else {
        0.0
    }
}

/// The steady state of `dx+ = Ad dx + Bd du + d` with V and h on the reference,
/// at the model of `ctx.xi`. Where it needs an input beyond its limit, that input
/// is held at the limit in place of the height's steady state: V stays on the
/// reference and the height may drift (airspeed before height, as TECS at full
/// or idle throttle). None if the system is singular or the result not finite.
fn target(core: &Core, ctx: &ControlContext, d: &LonVector) -> Option<(LonVector, InputVector)> {
    let pt = core.sched.at(ctx.xi);
    let mut m = SMatrix::<f64, N_TARGET, N_TARGET>::zeros();
    let mut rhs = SVector::<f64, N_TARGET>::zeros();
    for r in 0..N_LON {
        for c in 0..N_LON {
            m[(r, c)] = pt.ad[(r, c)] - if r == c { 1.0 } else { 0.0 };
        }
        for c in 0..2 {
            m[(r, N_LON + c)] = pt.bd[(r, c)];
        }
        rhs[r] = -d[r];
    }
    for (k, &j) in TRACKED.iter().enumerate() {
        m[(N_LON + k, j)] = 1.0;
    }
    let solve = |m: &SMatrix<f64, N_TARGET, N_TARGET>, rhs: &SVector<f64, N_TARGET>| {
        let z = m.lu().solve(rhs)?;
        let xs = LonVector::from_fn(|i, _| z[i]);
        let us = InputVector::new(z[N_LON], z[N_LON + 1]);
        xs.iter().chain(us.iter()).all(|v| v.is_finite()).then_some((xs, us))
    };
    let (xs, us) = solve(&m, &rhs)?;
    let l = &core.limits;
    let u = ctx.reference.input + us;
    let Some(j) = (0..2).find(|&j| u[j] < l.u_min[j] || u[j] > l.u_max[j]) else {
        return Some((xs, us));
    };
    // The height's steady-state row gives way to the saturated input at its
    // limit: the height may then drift (a climb or sink), the airspeed may not.
    let h_row = idx::ALTITUDE;
    for c in 0..N_TARGET {
        m[(h_row, c)] = 0.0;
    }
    m[(h_row, N_LON + j)] = 1.0;
    rhs[h_row] = u[j].clamp(l.u_min[j], l.u_max[j]) - ctx.reference.input[j];
    solve(&m, &rhs)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::{ControllerSettings, Mpc};
    use sim::lpv::LpvModel;
    use sim::Aircraft;

    /// The target cancels a constant disturbance in the model: with it, (xs, us)
    /// is a fixed point of the augmented model and V, h sit on the reference.
    #[test]
    fn target_is_a_steady_state_with_v_and_h_on_reference() {
        let ac = Aircraft::default_aircraft();
        let model = LpvModel::fit(&ac, 40.0, 5000.0, 1).unwrap().model;
        let settings = ControllerSettings::paper_box();
        let mpc = Mpc::new(&settings, &model, &ac).unwrap();
        let d = LonVector::new(0.02, -0.001, 0.0005, 0.003, 0.05);
        for xi in [0.0, 0.5, 1.0] {
            let ctx = mpc.core.nominal_context(xi);
            let (xs, us) = target(&mpc.core, &ctx, &d).expect("target exists");
            let pt = mpc.core.sched.at(xi);
            let next = pt.ad * xs + pt.bd * us + d;
            assert!((next - xs).abs().max() < 1e-9, "xi {xi}: not a fixed point");
            assert!(xs[0].abs() < 1e-12 && xs[4].abs() < 1e-12);
        }
    }

    /// A disturbance that needs more throttle than there is: the throttle stays at
    /// its limit, V on the reference, and every row but the height's is steady.
    #[test]
    fn a_saturated_target_keeps_the_airspeed_and_gives_up_height() {
        let ac = Aircraft::default_aircraft();
        let model = LpvModel::fit(&ac, 40.0, 5000.0, 1).unwrap().model;
        let mpc = Mpc::new(&ControllerSettings::paper_box(), &model, &ac).unwrap();
        let ctx = mpc.core.nominal_context(0.5);
        let (xs0, us0) = target(&mpc.core, &ctx, &LonVector::zeros()).unwrap();
        assert!(xs0.abs().max() < 1e-12 && us0.abs().max() < 1e-12, "no disturbance, no offset");
        // A drag the size of the whole throttle range: strong enough to saturate it.
        let pt = mpc.core.sched.at(0.5);
        let d = LonVector::new(-2.0 * pt.bd[(idx::AIRSPEED, 1)], 0.0, 0.0, 0.0, 0.0);
        let (xs, us) = target(&mpc.core, &ctx, &d).unwrap();
        let u = ctx.reference.input + us;
        let l = &mpc.core.limits;
        assert!((u[1] - l.u_min[1]).abs() < 1e-12 || (u[1] - l.u_max[1]).abs() < 1e-12, "throttle {u:?}");
        assert!(xs[idx::AIRSPEED].abs() < 1e-12);
        let step = pt.ad * xs + pt.bd * us + d - xs;
        for j in 0..N_LON {
            if j != idx::ALTITUDE {
                assert!(step[j].abs() < 1e-9, "row {j}: {step:?}");
            }
        }
    }

    #[test]
    fn rejects_a_bad_time_constant() {
        for tau in [0.0, -1.0, f64::NAN] {
            assert!(OffsetFreeSettings { enabled: true, time_constant_s: tau }.validate().is_err());
        }
    }
}
