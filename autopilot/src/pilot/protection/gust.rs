//! Turbulence: sensed from the air data and answered by a gust margin on the
//! airspeed.
//!
//! - **Sensing**: at each controller sample, the exponentially weighted variance
//!   (time constant [`GUST_WINDOW_S`]) of the measured angle of attack about the
//!   reference trim's. In turbulence the aircraft weathervanes into the local air
//!   within about a short period, so the angle it flies at relative to the air mass
//!   swings with the gust's angle: its standard deviation sigma_a estimates the
//!   gust's, and sigma_w = sigma_a V the vertical gust's intensity. Turbulence is
//!   sensed above [`GUST_SENSED_DEG`] and over below [`GUST_CLEAR_DEG`]; a calm
//!   flight's manoeuvres (the morph, the paper's 100 N disturbances) stay below.
//! - **The margin**: while turbulence is sensed (and `STALL_PREVENTION` is on), the
//!   airspeed target is the turbulence penetration speed of the measured gust
//!   ([`sim::gust_margin`]: the level trim's angle plus [`GUST_SIGMAS`] gust angles
//!   sigma_w / V, the expected peak, within the stall angle less `CTRL_STALL_MRG`,
//!   the controllers' alpha bound), and at least the target plus half the gust
//!   factor, the FAA's practice in gusty air (Airplane Flying Handbook,
//!   FAA-H-8083-3C, ch. 9: "add one-half the gust factor"), the gust factor taken
//!   as two standard deviations of the measured airspeed about the reference's.
//!   The reference accelerates to it at [`GUST_ACCELERATION_MPS2`] at least (a
//!   pilot adds the margin at once, not at `ARSPD_RATE_MAX`). One STATUSTEXT says so
//!   ("Turbulence: airspeed raised to N m/s for margin"); the operator's target
//!   is kept and returns when the turbulence is over. Not in the climb-out, the
//!   landing or an engine-out glide: those fly their own speeds.
//!
//! The wing's angle is the measured one plus the gust's, which the controllers'
//! alpha constraint (on the measured angle, `CTRL_STALL_MRG` below the stall) cannot
//! see; the margin keeps both clear.

use super::*;

/// Time constant of the gust variance estimate, s.
pub const GUST_WINDOW_S: f64 = 5.0;
/// Standard deviation of the measured angle of attack above which turbulence is sensed, deg.
pub const GUST_SENSED_DEG: f64 = 1.0;
/// Below this standard deviation the turbulence is over, deg.
pub const GUST_CLEAR_DEG: f64 = 0.6;
/// Gust angles, in standard deviations, the airspeed margin keeps below the alpha bound.
pub const GUST_SIGMAS: f64 = 2.0;
/// Airspeed target changes smaller than this keep the target, m/s.
pub const GUST_RETARGET_MPS: f64 = 1.0;
/// Least rate at which the reference airspeed moves to the margin's, m/s^2.
pub const GUST_ACCELERATION_MPS2: f64 = 1.0;

/// What the turbulence watch keeps between samples.
#[derive(Clone, Debug, Default)]
pub(in crate::pilot) struct GustWatch {
    /// Exponentially weighted variances about the reference: angle of attack, rad^2; airspeed, m^2/s^2.
    alpha_var_rad2: f64,
    airspeed_var_m2ps2: f64,
    /// Turbulence is sensed.
    sensed: bool,
    /// While the margin holds: the operator's airspeed target and the one flown.
    operator_mps: Option<f64>,
    raised_mps: f64,
}

impl GustWatch {
    /// The measured angle of attack's standard deviation, rad.
    pub(in crate::pilot) fn sigma_alpha_rad(&self) -> f64 {
        self.alpha_var_rad2.sqrt()
    }

    /// Adds one sample of the deviations from the reference.
    fn observe(&mut self, alpha_dev_rad: f64, airspeed_dev_mps: f64, dt_s: f64) {
        if !(alpha_dev_rad.is_finite() && airspeed_dev_mps.is_finite()) {
            return;
        }
        let a = (dt_s / GUST_WINDOW_S).clamp(0.0, 1.0);
        self.alpha_var_rad2 += a * (alpha_dev_rad * alpha_dev_rad - self.alpha_var_rad2);
        self.airspeed_var_m2ps2 += a * (airspeed_dev_mps * airspeed_dev_mps - self.airspeed_var_m2ps2);
        let sigma_deg = self.sigma_alpha_rad().to_degrees();
        if sigma_deg >= GUST_SENSED_DEG {
            self.sensed = true;
        } else if sigma_deg < GUST_CLEAR_DEG {
            self.sensed = false;
        }
    }
}

impl Autopilot {
    /// Whether the autopilot senses turbulence now.
    pub fn turbulence_sensed(&self) -> bool {
        self.protection.gust.sensed
    }

    /// Senses turbulence and keeps the gust margin (see the module docs); at each
    /// controller sample outside the climb-out, the landing and the glide.
    pub(in crate::pilot) fn watch_turbulence(&mut self, obs: &Observation) {
        let dt = self.controller.sample_time_s();
        let alpha_dev = obs.state.alpha - self.reference.state.alpha;
        let airspeed_dev = obs.state.airspeed - self.reference.state.airspeed;
        self.protection.gust.observe(alpha_dev, airspeed_dev, dt);
        let protect = self.stall_prevention() && self.protection.gust.sensed;
        let target = self.setpoints.target_airspeed();
        let Some(operator) = self.protection.gust.operator_mps else {
            if protect {
                self.raise_for_gusts(obs, target, true);
            }
            return;
        };
        // An airspeed command while the margin holds replaces the operator's target.
        let operator = if (target - self.protection.gust.raised_mps).abs() > 1e-9 { target } else { operator };
        if protect {
            self.protection.gust.operator_mps = Some(operator);
            self.raise_for_gusts(obs, operator, false);
        } else {
            self.protection.gust.operator_mps = None;
            if let Ok(settings) = setpoint_settings(&self.params, self.altitude_range_m()) {
                let _ = self.setpoints.set_settings(settings);
            }
            if self.setpoints.set_airspeed(&self.aircraft, operator, obs.xi, self.xi_command).is_ok() {
                self.notify(Severity::Notice, format!("Turbulence over: airspeed back to {operator:.0} m/s"));
            }
        }
    }

    /// Sets the airspeed target to the gust margin's over the operator's `operator_mps`.
    fn raise_for_gusts(&mut self, obs: &Observation, operator_mps: f64, first: bool) {
        let g = &self.protection.gust;
        let sigma_w = g.sigma_alpha_rad() * obs.state.airspeed.max(1.0);
        let half_gust_factor = g.airspeed_var_m2ps2.sqrt();
        let xi = obs.xi.min(self.xi_command);
        let bound = sim::stall::stall_alpha(&self.aircraft, xi) - self.settings.stall_margin_deg.to_radians();
        let v_max = self.setpoints.settings().airspeed_max_mps;
        let altitude = self.setpoints.target_altitude();
        let v_lo = operator_mps + half_gust_factor;
        let wanted = sim::gust_margin::gust_penetration_airspeed(
            &self.aircraft,
            altitude,
            xi,
            bound,
            (sigma_w, GUST_SIGMAS),
            v_lo.min(v_max)..=v_max,
        )
        .unwrap_or(v_max);
        let current = self.setpoints.target_airspeed();
        if !first && (wanted - current).abs() < GUST_RETARGET_MPS && (current - self.protection.gust.raised_mps).abs() < 1e-9 {
            return;
        }
        if first && wanted - operator_mps < GUST_RETARGET_MPS {
            return;
        }
        // A speed the envelope refuses at the target altitude leaves the target as it is.
        if self.setpoints.set_airspeed(&self.aircraft, wanted, obs.xi, self.xi_command).is_err() {
            return;
        }
        let mut settings = self.setpoints.settings().clone();
        settings.acceleration_max_mps2 = settings.acceleration_max_mps2.max(GUST_ACCELERATION_MPS2);
        let _ = self.setpoints.set_settings(settings);
        let g = &mut self.protection.gust;
        g.raised_mps = wanted;
        g.operator_mps = Some(operator_mps);
        if first {
            self.notify(Severity::Warning, format!("Turbulence: airspeed raised to {wanted:.0} m/s for margin"));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_watch_senses_turbulence_and_its_end_with_hysteresis() {
        let mut g = GustWatch::default();
        let dt = 0.1;
        for _ in 0..600 {
            g.observe(0.2f64.to_radians(), 0.1, dt);
        }
        assert!(!g.sensed, "calm: sigma {} deg", g.sigma_alpha_rad().to_degrees());
        for i in 0..300 {
            let s = if i % 2 == 0 { 3.0f64 } else { -3.0 };
            g.observe(s.to_radians(), 1.0, dt);
        }
        assert!(g.sensed && (g.sigma_alpha_rad().to_degrees() - 3.0).abs() < 0.2);
        for _ in 0..100 {
            g.observe(0.0, 0.0, dt);
        }
        assert!(g.sensed, "still above the clear level: {}", g.sigma_alpha_rad().to_degrees());
        for _ in 0..600 {
            g.observe(0.0, 0.0, dt);
        }
        assert!(!g.sensed);
        g.observe(f64::NAN, 0.0, dt);
        assert!(g.sigma_alpha_rad().is_finite());
    }
}
