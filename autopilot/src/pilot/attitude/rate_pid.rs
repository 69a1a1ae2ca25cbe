//! The rate loop ArduPlane's roll and pitch controllers share (AP_RollController /
//! AP_PitchController `_get_rate_out`): a PID on the rate error with the target and
//! derivative filtered, its P, I and D scaled by the speed scaler squared, and a
//! feed-forward of the rate demand scaled by the speed scaler over EAS2TAS; outputs
//! in ArduPlane's units (45 = full travel), rates in deg/s.

/// The rate loop's gains (the `*_RATE_*` parameters).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RateGains {
    pub p: f64,
    pub i: f64,
    pub d: f64,
    pub ff: f64,
    /// Integrator limit in ArduPlane's units of the PID (radians of the scaled rate).
    pub imax: f64,
    pub fltt_hz: f64,
    pub fltd_hz: f64,
}

impl RateGains {
    /// The gains from `params` under the names `[P, I, D, FF, IMAX, FLTT, FLTD]`.
    pub fn read(params: &interface::params::ParamTable, names: [&str; 7]) -> Self {
        let r = |n: &str| params.get(n).unwrap_or_else(|| interface::params::ParamTable::default_of(n));
        let [p, i, d, ff, imax, fltt, fltd] = names.map(r);
        Self { p, i, d, ff, imax, fltt_hz: fltt, fltd_hz: fltd }
    }
}

/// Full travel in ArduPlane's units.
pub const FULL_TRAVEL: f64 = 45.0;

/// First-order low-pass of cut-off `hz` over `dt` (0 Hz: no filter).
pub fn low_pass(last: f64, input: f64, hz: f64, dt: f64) -> f64 {
    if hz <= 0.0 {
        return input;
    }
    let rc = 1.0 / (std::f64::consts::TAU * hz);
    last + (input - last) * dt / (dt + rc)
}

/// The rate loop's memory.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct RatePid {
    target_dps: f64,
    error_dps: f64,
    derivative: f64,
    integrator: f64,
    out: f64,
    started: bool,
}

impl RatePid {
    /// The output for `desired_dps` with the measured rate `measured_dps`, the
    /// speed scaler `scaler`, `eas2tas` and the gains scaled by `k` (the span's
    /// schedule); `hold_i`: the integrator may not grow (underspeed).
    pub fn step(
        &mut self,
        g: &RateGains,
        desired_dps: f64,
        measured_dps: f64,
        (scaler, eas2tas, k): (f64, f64, f64),
        hold_i: bool,
        dt: f64,
    ) -> f64 {
        let target = if self.started { low_pass(self.target_dps, desired_dps, g.fltt_hz, dt) } else { desired_dps };
        let error = target - measured_dps;
        let raw_derivative = if self.started { (error - self.error_dps) / dt } else { 0.0 };
        self.derivative = low_pass(self.derivative, raw_derivative, g.fltd_hz, dt);
        let s2 = scaler * scaler;
        let limit_i = self.out.abs() >= FULL_TRAVEL || hold_i;
        let imax_deg = g.imax.to_degrees();
        if !limit_i || self.integrator * error < 0.0 {
            self.integrator = (self.integrator + g.i * error * s2 * dt).clamp(-imax_deg, imax_deg);
        }
        let ff = g.ff * k * target * scaler / eas2tas;
        let out = ff + k * (g.p * error * s2 + self.integrator + g.d * self.derivative * s2);
        (self.target_dps, self.error_dps, self.out, self.started) = (target, error, out, true);
        out.clamp(-FULL_TRAVEL, FULL_TRAVEL)
    }
}
