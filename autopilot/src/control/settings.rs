//! Settings of every controller, in the paper's units at the boundary
//! (m/s, deg, deg, deg/s, m for states; deg, % for inputs), converted once to
//! SI by [`ControllerSettings::weights`] and [`Limits::to_si`].

use serde::{Deserialize, Serialize};

use sim::dynamics::{InputVector, LonVector};
use sim::envelope::AltitudeEnvelope;
use sim::Aircraft;

use super::disturbance::OffsetFreeSettings;
use super::ControlError;

/// Margin of the controllers' altitude state limits beyond the setpoint envelope, m:
/// room for the transient of a reference that sits at an envelope edge.
pub const ALTITUDE_LIMIT_MARGIN_M: f64 = 200.0;

/// The controllers' altitude state limits for an altitude envelope, m AMSL: the
/// envelope widened by [`ALTITUDE_LIMIT_MARGIN_M`].
pub fn altitude_limits_m(envelope: &AltitudeEnvelope) -> [f64; 2] {
    [envelope.floor_m - ALTITUDE_LIMIT_MARGIN_M, envelope.ceiling_m + ALTITUDE_LIMIT_MARGIN_M]
}
/// Points of the xi grid on which the stall angle is tabulated for the alpha limit.
pub const ALPHA_TABLE_POINTS: usize = 21;

/// Scale from SI deviation to the paper's units: [m/s, deg, deg, deg/s, m].
pub(crate) fn state_scale() -> LonVector {
    let d = 180.0 / std::f64::consts::PI;
    LonVector::new(1.0, d, d, d, 1.0)
}

/// Scale from SI input to the paper's units: [deg, %].
pub(crate) fn input_scale() -> InputVector {
    InputVector::new(180.0 / std::f64::consts::PI, 100.0)
}

/// The terminal weight of the finite-horizon cost.
pub use interface::defaults::DEFAULT_STALL_MARGIN_DEG;

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum TerminalWeight {
    /// P of the discrete algebraic Riccati equation at the predicted terminal xi:
    /// the unconstrained MPC then equals the LQR, which makes the short horizon
    /// (1 s at the default 0.1 s sample time) stabilising.
    #[default]
    Dare,
    /// The paper's S = diag(`terminal_weight`) (section 4.2: S = 5 I).
    Paper,
}

/// How the MPC and tube MPC hand their QP to Clarabel. Both give the same
/// optimum (tested); they differ only in speed.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum QpForm {
    /// Inputs and states are variables, the dynamics equalities: a banded KKT
    /// system of small blocks, and every state limit is a single entry.
    #[default]
    Sparse,
    /// States eliminated (`X = Phi dx0 + Gamma V + c`): 2N variables and dense
    /// state rows. The reference formulation; the paper's RMPC always uses it.
    Condensed,
}

/// Where the alpha upper bound and the altitude box of the state limits come from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum StateLimits {
    /// From the aircraft: alpha at most `sim::stall::stall_alpha` at the predicted
    /// xi minus `stall_margin_deg` (and at most `limits.alpha_deg[1]`, the fit's
    /// validity), altitude in `limits.altitude_m` (default: the atmosphere model's
    /// range widened by [`ALTITUDE_LIMIT_MARGIN_M`]; the autopilot narrows it to the
    /// aircraft's envelope).
    #[default]
    Aircraft,
    /// The paper's box (section 4.2, `sim::paper::state_limits`): alpha <= 12 deg
    /// (above this aircraft's stall angle), h in 0..5005 m (one trim point at 5000 m),
    /// whatever `limits.alpha_deg[1]` and `limits.altitude_m` say. For the paper's scenarios.
    Paper,
    /// As `Aircraft` without the stall-derived bound: alpha up to `limits.alpha_deg[1]`
    /// (12 deg, the fits' range, past the stall). What flies with the stall
    /// protection turned off (`STALL_PREVENTION` 0), to show what it prevents.
    Unprotected,
}

/// Absolute limits on inputs and states (paper section 4.2), `[min, max]`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Limits {
    pub elevator_deg: [f64; 2],
    pub throttle_pct: [f64; 2],
    pub airspeed_mps: [f64; 2],
    pub alpha_deg: [f64; 2],
    pub theta_deg: [f64; 2],
    pub pitch_rate_dps: [f64; 2],
    pub altitude_m: [f64; 2],
}

impl Default for Limits {
    fn default() -> Self {
        Self {
            elevator_deg: [-40.0, 40.0],
            throttle_pct: [0.0, 100.0],
            airspeed_mps: [0.0, 60.0],
            alpha_deg: [-4.0, 12.0],
            theta_deg: [-10.0, 15.0],
            pitch_rate_dps: [-10.0, 10.0],
            altitude_m: altitude_limits_m(&AltitudeEnvelope::atmosphere()),
        }
    }
}

/// Limits in SI: absolute boxes for x and u.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LimitsSi {
    pub x_min: LonVector,
    pub x_max: LonVector,
    pub u_min: InputVector,
    pub u_max: InputVector,
    /// Upper bound on alpha (rad) on an even xi grid over [0, 1], at most `x_max[1]`.
    pub alpha_max: [f64; ALPHA_TABLE_POINTS],
}

impl LimitsSi {
    /// The upper alpha bound at shape xi (linear between the grid points).
    pub fn alpha_max_at(&self, xi: f64) -> f64 {
        let n = ALPHA_TABLE_POINTS;
        let x = if xi.is_finite() { xi.clamp(0.0, 1.0) } else { 0.0 } * (n - 1) as f64;
        let i = (x.floor() as usize).min(n - 2);
        let s = x - i as f64;
        self.alpha_max[i] + s * (self.alpha_max[i + 1] - self.alpha_max[i])
    }

    /// The upper state bound at shape xi.
    pub fn x_max_at(&self, xi: f64) -> LonVector {
        let mut x = self.x_max;
        x[1] = self.alpha_max_at(xi);
        x
    }

    /// Clamps an absolute input into the box.
    pub fn clamp_input(&self, u: &InputVector) -> InputVector {
        InputVector::from_fn(|i, _| u[i].clamp(self.u_min[i], self.u_max[i]))
    }
}

impl Limits {
    pub fn to_si(&self) -> LimitsSi {
        let xs = state_scale();
        let us = input_scale();
        let x = [self.airspeed_mps, self.alpha_deg, self.theta_deg, self.pitch_rate_dps, self.altitude_m];
        let u = [self.elevator_deg, self.throttle_pct];
        let x_max = LonVector::from_fn(|i, _| x[i][1] / xs[i]);
        LimitsSi {
            x_min: LonVector::from_fn(|i, _| x[i][0] / xs[i]),
            x_max,
            u_min: InputVector::from_fn(|i, _| u[i][0] / us[i]),
            u_max: InputVector::from_fn(|i, _| u[i][1] / us[i]),
            alpha_max: [x_max[1]; ALPHA_TABLE_POINTS],
        }
    }

    fn pairs(&self) -> [(&'static str, [f64; 2]); 7] {
        [
            ("limits.elevator_deg", self.elevator_deg),
            ("limits.throttle_pct", self.throttle_pct),
            ("limits.airspeed_mps", self.airspeed_mps),
            ("limits.alpha_deg", self.alpha_deg),
            ("limits.theta_deg", self.theta_deg),
            ("limits.pitch_rate_dps", self.pitch_rate_dps),
            ("limits.altitude_m", self.altitude_m),
        ]
    }
}

/// Peak disturbance the robust controllers are designed for (paper section 4:
/// 100 N on lift and drag, 100 N m on the pitching moment).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DisturbanceBound {
    /// Peak added lift, N.
    pub lift_n: f64,
    /// Peak added drag, N.
    pub drag_n: f64,
    /// Peak added pitching moment, N m.
    pub moment_nm: f64,
}

impl Default for DisturbanceBound {
    fn default() -> Self {
        Self { lift_n: 100.0, drag_n: 100.0, moment_nm: 100.0 }
    }
}

/// Half-widths of the box, around trim, that the terminal set Omega must
/// stay inside (paper units). Omega is the maximum-volume robust control
/// invariant box inside this box and the state limits; without it the
/// volume objective would stretch Omega over hundreds of metres of altitude.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TerminalBox {
    pub airspeed_mps: f64,
    pub alpha_deg: f64,
    pub theta_deg: f64,
    pub pitch_rate_dps: f64,
    pub altitude_m: f64,
}

impl Default for TerminalBox {
    fn default() -> Self {
        Self { airspeed_mps: 2.0, alpha_deg: 2.0, theta_deg: 2.0, pitch_rate_dps: 5.0, altitude_m: 5.0 }
    }
}

impl TerminalBox {
    pub(crate) fn to_si(self) -> LonVector {
        let s = state_scale();
        let v = [self.airspeed_mps, self.alpha_deg, self.theta_deg, self.pitch_rate_dps, self.altitude_m];
        LonVector::from_fn(|i, _| v[i] / s[i])
    }
}

/// Clarabel settings that matter for a real-time QP.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SolverSettings {
    /// Absolute and relative duality-gap tolerance, Clarabel's default 1e-8.
    /// On hard random states the sparse QP at 1e-6 leaves inputs up to
    /// 2e-3 deg / 0.14 % off the exact optimum (the condensed one 5e-4 deg /
    /// 6e-3 %); at 1e-8 it is within 2e-5 deg / 1.3e-3 %, for about one more iteration.
    pub tol_gap: f64,
    /// Primal and dual feasibility tolerance.
    pub tol_feas: f64,
    /// Iteration cap. These QPs converge in 5..30 iterations; the cap bounds the
    /// worst-case step time and a hit is treated as a failed solve.
    pub max_iter: u32,
}

impl Default for SolverSettings {
    fn default() -> Self {
        Self { tol_gap: 1e-8, tol_feas: 1e-8, max_iter: 50 }
    }
}

/// One settings struct for every controller kind; fields a kind does not use are ignored.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ControllerSettings {
    /// Control period, s. Default 0.1 s: ten samples per short-period
    /// oscillation (about 2.6 rad/s, period 2.4 s) and about 60 per period of the
    /// paper's 1 rad/s disturbance, so the loop can react to both; the paper's
    /// 1 s ([`ControllerSettings::paper_preset`]) samples the disturbance
    /// barely six times a period and the short period less than three times.
    pub sample_time_s: f64,
    /// Prediction horizon N (steps). The paper's RMPC uses N = 10.
    pub horizon: usize,
    /// Diagonal of Q on (V m/s, alpha deg, theta deg, q deg/s, h m). Paper: 10 I5.
    pub state_weight: [f64; 5],
    /// Diagonal of R on (elevator deg, throttle %). Paper: diag(1, 0.01).
    pub input_weight: [f64; 2],
    /// Which terminal weight to use.
    pub terminal: TerminalWeight,
    /// Diagonal of S (used with `terminal = "paper"`). Paper: 5 I5.
    pub terminal_weight: [f64; 5],
    /// Weight of the terminal inclusion degree in the paper's RMPC cost. Paper: 3.
    pub delta: f64,
    /// Weight of the nominal Q/R cost in the paper's RMPC, relative to the
    /// inclusion degree: the paper's cost is zero anywhere inside Omega, so a
    /// small regulating term picks one input out of the many optimal ones.
    pub rmpc_regulation_weight: f64,
    /// Where the alpha upper bound and the altitude box come from ([`StateLimits`]).
    /// Default "aircraft"; the paper's scenarios ask for "paper".
    pub state_limits: StateLimits,
    /// With `state_limits = "aircraft"`: how far below the stall angle the alpha
    /// limit lies, deg (default [`DEFAULT_STALL_MARGIN_DEG`]).
    pub stall_margin_deg: f64,
    pub limits: Limits,
    pub disturbance: DisturbanceBound,
    pub terminal_box: TerminalBox,
    /// Linear penalty on a state-limit slack (per unit of the paper's units) in
    /// the first fallback level. Large enough to be exact: the slack is used
    /// only when the hard problem has no solution.
    pub slack_weight: f64,
    /// Condensed MPC and the paper's RMPC: condense on the pre-stabilised
    /// prediction u_i = K_i dx_i + v_i (Rossiter's closed-loop paradigm) instead
    /// of on u_i directly. The change of variables is a bijection, so the optimum
    /// is the paper's; the predictions it condenses are those of a stable loop (no
    /// growth of Ad^k over the horizon). Measured: no change in solve time (about
    /// 17 iterations either way). The sparse form has no condensation to stabilise.
    pub prestabilised_prediction: bool,
    /// QP formulation of the MPC and tube MPC.
    pub qp_form: QpForm,
    /// Leave out (as void rows) the state-limit rows that the input box alone
    /// already satisfies over the horizon (exact box hull of the prediction):
    /// the optimum is unchanged, and the solver no longer carries slacks of
    /// thousands (h near 0 m, V near 0 m/s) that cost it iterations. MPC and tube MPC.
    pub screen_rows: bool,
    /// MPC and tube MPC: first take the optimum without the inequality rows
    /// (one Riccati sweep over the horizon) and use it when it satisfies every
    /// row; only otherwise run the interior-point solver. Exact: such a point is
    /// the QP's optimum (zero multipliers). Off only to measure the solver alone.
    pub unconstrained_fast_path: bool,
    /// With the fast path on, when its optimum violates a row: solve the
    /// slacked condensed QP (exact penalty: its optimum is the hard QP's whenever
    /// that has one) by the dense dual active-set method (`active_set.rs`), which
    /// starts from that optimum and adds the rows it violates, and run Clarabel's
    /// hard-then-slacked chain only when the active-set answer fails its check.
    /// MPC, tube MPC and the paper's RMPC. Off to measure the fast path with Clarabel.
    pub active_set: bool,
    /// Number of points of the xi grid over which models and gains are
    /// precomputed (linearly interpolated between them).
    pub schedule_points: usize,
    pub solver: SolverSettings,
    /// MPC and tube MPC: estimate the disturbance and regulate to the steady
    /// state that cancels it (`disturbance.rs`); off, the paper's controllers.
    pub offset_free: OffsetFreeSettings,
}

impl Default for ControllerSettings {
    fn default() -> Self {
        Self {
            sample_time_s: 0.1,
            horizon: 10,
            state_weight: [10.0; 5],
            input_weight: [1.0, 0.01],
            terminal: TerminalWeight::Dare,
            terminal_weight: [5.0; 5],
            delta: 3.0,
            rmpc_regulation_weight: 1e-3,
            state_limits: StateLimits::Aircraft,
            stall_margin_deg: DEFAULT_STALL_MARGIN_DEG,
            limits: Limits::default(),
            disturbance: DisturbanceBound::default(),
            terminal_box: TerminalBox::default(),
            slack_weight: 1e4,
            prestabilised_prediction: true,
            qp_form: QpForm::Sparse,
            screen_rows: true,
            unconstrained_fast_path: true,
            active_set: true,
            schedule_points: 101,
            solver: SolverSettings::default(),
            offset_free: OffsetFreeSettings::default(),
        }
    }
}

/// Weights converted to SI deviation variables (rad, rad/s, fraction).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WeightsSi {
    pub q: LonVector,
    pub r: InputVector,
    pub s: LonVector,
}

impl ControllerSettings {
    /// The paper's tuning (section 4.2): Ts = 1 s, N = 10, Q = 10 I, R = diag(1, 0.01), S = 5 I,
    /// delta = 3, and its state box (alpha <= 12 deg, h 0..5005 m).
    pub fn paper_preset() -> Self {
        Self {
            sample_time_s: 1.0,
            horizon: 10,
            terminal: TerminalWeight::Paper,
            state_limits: StateLimits::Paper,
            ..Self::default()
        }
    }

    /// The limits in SI that the controllers apply: `limits` with the alpha
    /// upper bound and the altitude box that `state_limits` selects. With
    /// "aircraft" the alpha bound is tabulated over xi from the stall angle.
    pub fn limits_si(&self, aircraft: &Aircraft) -> LimitsSi {
        match self.state_limits {
            StateLimits::Paper => {
                let paper = sim::paper::state_limits();
                let mut si = self.limits.to_si();
                si.x_max[1] = paper[1].1;
                si.alpha_max = [paper[1].1; ALPHA_TABLE_POINTS];
                (si.x_min[4], si.x_max[4]) = paper[4];
                si
            }
            StateLimits::Unprotected => self.limits.to_si(),
            StateLimits::Aircraft => {
                let mut si = self.limits.to_si();
                let margin = self.stall_margin_deg.to_radians();
                for (i, a) in si.alpha_max.iter_mut().enumerate() {
                    let xi = i as f64 / (ALPHA_TABLE_POINTS - 1) as f64;
                    *a = (sim::stall::stall_alpha(aircraft, xi) - margin).min(si.x_max[1]);
                }
                si
            }
        }
    }

    /// The default tuning with the paper's state box (`state_limits = "paper"`):
    /// what the paper's scenarios fly at Ts = 0.1 s, so that they fly the limits the
    /// paper states (alpha <= 12 deg lies past this aircraft's 10.8 deg stall angle
    /// at xi = 0; the paper's point trims at 9.48 deg).
    pub fn paper_box() -> Self {
        Self { state_limits: StateLimits::Paper, ..Self::default() }
    }

    /// Q, R, S in SI: a weight w on a deviation in degrees is w (180/pi)^2 on radians.
    pub fn weights(&self) -> WeightsSi {
        let xs = state_scale();
        let us = input_scale();
        WeightsSi {
            q: LonVector::from_fn(|i, _| self.state_weight[i] * xs[i] * xs[i]),
            r: InputVector::from_fn(|i, _| self.input_weight[i] * us[i] * us[i]),
            s: LonVector::from_fn(|i, _| self.terminal_weight[i] * xs[i] * xs[i]),
        }
    }

    pub fn validate(&self) -> Result<(), ControlError> {
        let bad = |field: &'static str, reason: &str| Err(ControlError::InvalidSettings { field, reason: reason.into() });
        if !(self.sample_time_s.is_finite() && self.sample_time_s > 0.0 && self.sample_time_s <= 5.0) {
            return bad("sample_time_s", "must be in (0, 5] s");
        }
        if !(1..=60).contains(&self.horizon) {
            return bad("horizon", "must be in 1..=60");
        }
        if self.state_weight.iter().any(|w| !(w.is_finite() && *w >= 0.0)) {
            return bad("state_weight", "entries must be finite and >= 0");
        }
        if self.input_weight.iter().any(|w| !(w.is_finite() && *w > 0.0)) {
            return bad("input_weight", "entries must be finite and > 0");
        }
        if self.terminal_weight.iter().any(|w| !(w.is_finite() && *w >= 0.0)) {
            return bad("terminal_weight", "entries must be finite and >= 0");
        }
        if !(self.delta.is_finite() && self.delta >= 0.0) {
            return bad("delta", "must be finite and >= 0");
        }
        if !(self.rmpc_regulation_weight.is_finite() && self.rmpc_regulation_weight > 0.0) {
            return bad("rmpc_regulation_weight", "must be finite and > 0");
        }
        if !(self.stall_margin_deg.is_finite() && (0.0..=10.0).contains(&self.stall_margin_deg)) {
            return bad("stall_margin_deg", "must be in 0..=10 deg");
        }
        for (field, [lo, hi]) in self.limits.pairs() {
            if !(lo.is_finite() && hi.is_finite() && lo < hi) {
                return bad(field, "must be finite with min < max");
            }
        }
        let d = &self.disturbance;
        if [d.lift_n, d.drag_n, d.moment_nm].iter().any(|v| !(v.is_finite() && *v >= 0.0)) {
            return bad("disturbance", "bounds must be finite and >= 0");
        }
        let t = &self.terminal_box;
        if [t.airspeed_mps, t.alpha_deg, t.theta_deg, t.pitch_rate_dps, t.altitude_m].iter().any(|v| !(v.is_finite() && *v > 0.0))
        {
            return bad("terminal_box", "half-widths must be finite and > 0");
        }
        if !(self.slack_weight.is_finite() && self.slack_weight > 0.0) {
            return bad("slack_weight", "must be finite and > 0");
        }
        if !(2..=1001).contains(&self.schedule_points) {
            return bad("schedule_points", "must be in 2..=1001");
        }
        let s = &self.solver;
        if !(s.tol_gap > 0.0 && s.tol_gap < 1e-2 && s.tol_feas > 0.0 && s.tol_feas < 1e-2) {
            return bad("solver", "tolerances must be in (0, 1e-2)");
        }
        if s.max_iter == 0 {
            return bad("solver.max_iter", "must be >= 1");
        }
        self.offset_free.validate()
    }

    /// Clarabel settings: quiet, no presolve (so data updates keep the pattern),
    /// the tolerances and iteration cap above.
    pub(crate) fn clarabel(&self) -> clarabel::solver::DefaultSettings<f64> {
        let s = &self.solver;
        clarabel::solver::DefaultSettings {
            verbose: false,
            presolve_enable: false,
            input_sparse_dropzeros: false,
            max_iter: s.max_iter,
            tol_gap_abs: s.tol_gap,
            tol_gap_rel: s.tol_gap,
            tol_feas: s.tol_feas,
            // Refinement to 1e-10 rather than 1e-13: each refinement pass is a
            // KKT multiply and solve, a third of the solve time at these sizes.
            iterative_refinement_reltol: 1e-10,
            iterative_refinement_abstol: 1e-10,
            ..Default::default()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_validate_and_convert() {
        let s = ControllerSettings::default();
        s.validate().unwrap();
        ControllerSettings::paper_preset().validate().unwrap();
        let w = s.weights();
        let d = 180.0 / std::f64::consts::PI;
        assert!((w.q[1] - 10.0 * d * d).abs() < 1e-9 && w.q[0] == 10.0);
        assert!((w.r[1] - 0.01 * 1e4).abs() < 1e-9);
        let l = s.limits.to_si();
        assert!((l.x_max[1] - 12f64.to_radians()).abs() < 1e-15 && l.u_max[1] == 1.0);
        let bad = ControllerSettings { horizon: 0, ..ControllerSettings::default() };
        assert!(matches!(bad.validate(), Err(ControlError::InvalidSettings { field: "horizon", .. })));
    }

    #[test]
    fn settings_parse_with_defaults() {
        let s: ControllerSettings = serde_json::from_str(r#"{"horizon": 12, "terminal": "paper"}"#).unwrap();
        assert_eq!(s.horizon, 12);
        assert_eq!(s.terminal, TerminalWeight::Paper);
        assert_eq!(s.sample_time_s, 0.1);
    }
}
