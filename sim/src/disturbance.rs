//! Disturbances on lift, drag and pitching moment (the paper's w channel).
//!
//! - `periodic`: `F(t) = F_peak sin(2 pi (t - start) / period)` on each channel
//!   for start <= t < end. The paper's experiments use period 6.28 s (sin t);
//!   the phase is taken from the start time so the force starts at zero
//!   rather than with a step.
//! - `step`: constant forces for start <= t < end.
//! - `gust`: seeded random gusts, a first-order Gauss-Markov process per
//!   channel (the force form of a first-order Dryden filter): exactly
//!   discretised, `g[k+1] = phi g[k] + sigma sqrt(1 - phi^2) n[k]` with
//!   `phi = exp(-dt / tau)` and `n[k]` standard normal from a ChaCha8 stream
//!   seeded by the scenario (and the gust's index), so a run replays bit for
//!   bit from its seed. Stationary standard deviation `sigma`, correlation
//!   time `tau`.
//!
//! - `turbulence`: not a force but moving air: Dryden turbulence of a
//!   MIL-F-8785C severity at the aircraft's height ([`crate::air`]), its
//!   intensities times `scale`, seeded like the gusts; it enters the
//!   aerodynamic velocity ([`DisturbanceField::sample_air`]).
//!
//! Disturbances are sampled once per integration step and held over it.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use thiserror::Error;

use crate::air::{AirMotion, Dryden, DrydenScales, Severity};
use crate::dynamics::Disturbance;

fn forever() -> f64 {
    f64::INFINITY
}

fn one() -> f64 {
    1.0
}

/// One disturbance source as written in a scenario file.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum DisturbanceSpec {
    Periodic {
        period_s: f64,
        #[serde(default)]
        lift_n: f64,
        #[serde(default)]
        drag_n: f64,
        #[serde(default)]
        moment_nm: f64,
        #[serde(default)]
        start_s: f64,
        #[serde(default = "forever")]
        end_s: f64,
    },
    Step {
        #[serde(default)]
        lift_n: f64,
        #[serde(default)]
        drag_n: f64,
        #[serde(default)]
        moment_nm: f64,
        #[serde(default)]
        start_s: f64,
        #[serde(default = "forever")]
        end_s: f64,
    },
    Gust {
        /// Standard deviation of the lift gust, N.
        #[serde(default)]
        lift_sigma_n: f64,
        #[serde(default)]
        drag_sigma_n: f64,
        #[serde(default)]
        moment_sigma_nm: f64,
        /// Correlation time, s.
        correlation_time_s: f64,
        #[serde(default)]
        start_s: f64,
        #[serde(default = "forever")]
        end_s: f64,
    },
    Turbulence {
        #[serde(default)]
        severity: Severity,
        /// Multiplies the severity's intensities (1: as MIL-F-8785C gives them).
        #[serde(default = "one")]
        scale: f64,
        #[serde(default)]
        start_s: f64,
        #[serde(default = "forever")]
        end_s: f64,
    },
}

#[derive(Debug, Error, Clone, PartialEq)]
#[error("disturbance {index} ({kind}): `{field}` {reason}")]
pub struct DisturbanceError {
    pub index: usize,
    pub kind: &'static str,
    pub field: &'static str,
    pub reason: String,
}

impl DisturbanceSpec {
    fn kind(&self) -> &'static str {
        match self {
            Self::Periodic { .. } => "periodic",
            Self::Step { .. } => "step",
            Self::Gust { .. } => "gust",
            Self::Turbulence { .. } => "turbulence",
        }
    }

    fn window(&self) -> (f64, f64) {
        match *self {
            Self::Periodic { start_s, end_s, .. }
            | Self::Step { start_s, end_s, .. }
            | Self::Gust { start_s, end_s, .. }
            | Self::Turbulence { start_s, end_s, .. } => (start_s, end_s),
        }
    }

    /// Checks the spec; `index` is its position in the scenario's list.
    pub fn validate(&self, index: usize) -> Result<(), DisturbanceError> {
        let err = |field, reason: &str| DisturbanceError { index, kind: self.kind(), field, reason: reason.into() };
        let (start, end) = self.window();
        if !start.is_finite() || start < 0.0 {
            return Err(err("start_s", "must be finite and >= 0"));
        }
        if end.is_nan() || end <= start {
            return Err(err("end_s", "must be after start_s"));
        }
        let finite = |field, v: f64| {
            if v.is_finite() {
                Ok(())
            } else {
                Err(err(field, "must be finite"))
            }
        };
        match *self {
            Self::Periodic { period_s, lift_n, drag_n, moment_nm, .. } => {
                if !(period_s.is_finite() && period_s > 0.0) {
                    return Err(err("period_s", "must be finite and > 0"));
                }
                finite("lift_n", lift_n)?;
                finite("drag_n", drag_n)?;
                finite("moment_nm", moment_nm)
            }
            Self::Step { lift_n, drag_n, moment_nm, .. } => {
                finite("lift_n", lift_n)?;
                finite("drag_n", drag_n)?;
                finite("moment_nm", moment_nm)
            }
            Self::Gust { lift_sigma_n, drag_sigma_n, moment_sigma_nm, correlation_time_s, .. } => {
                if !(correlation_time_s.is_finite() && correlation_time_s > 0.0) {
                    return Err(err("correlation_time_s", "must be finite and > 0"));
                }
                for (field, v) in
                    [("lift_sigma_n", lift_sigma_n), ("drag_sigma_n", drag_sigma_n), ("moment_sigma_nm", moment_sigma_nm)]
                {
                    if !(v.is_finite() && v >= 0.0) {
                        return Err(err(field, "must be finite and >= 0"));
                    }
                }
                Ok(())
            }
            Self::Turbulence { scale, .. } => {
                if scale.is_finite() && scale >= 0.0 {
                    Ok(())
                } else {
                    Err(err("scale", "must be finite and >= 0"))
                }
            }
        }
    }

    /// Peak absolute force on (lift, drag, moment) this source can produce;
    /// for gusts, 3 sigma; turbulence is no force.
    pub fn peak(&self) -> Disturbance {
        match *self {
            Self::Periodic { lift_n, drag_n, moment_nm, .. } | Self::Step { lift_n, drag_n, moment_nm, .. } => {
                Disturbance { lift: lift_n.abs(), drag: drag_n.abs(), pitch_moment: moment_nm.abs() }
            }
            Self::Gust { lift_sigma_n, drag_sigma_n, moment_sigma_nm, .. } => {
                Disturbance { lift: 3.0 * lift_sigma_n, drag: 3.0 * drag_sigma_n, pitch_moment: 3.0 * moment_sigma_nm }
            }
            Self::Turbulence { .. } => Disturbance::default(),
        }
    }
}

/// Standard normal from two uniforms (Box-Muller); deterministic given the stream.
pub(crate) fn standard_normal(rng: &mut ChaCha8Rng) -> f64 {
    let u1: f64 = 1.0 - rng.gen::<f64>(); // (0, 1]: ln is finite
    let u2: f64 = rng.gen();
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

#[derive(Clone, Debug)]
struct GustState {
    rng: ChaCha8Rng,
    value: [f64; 3],
}

#[derive(Clone, Debug)]
enum Random {
    Gust(GustState),
    Turbulence(Dryden),
}

/// All of a scenario's disturbance sources, sampled on the integration grid.
#[derive(Clone, Debug)]
pub struct DisturbanceField {
    specs: Vec<DisturbanceSpec>,
    gusts: Vec<Option<Random>>,
}

impl DisturbanceField {
    /// Builds the field; gust `i` draws from the stream `(seed, i)`.
    pub fn new(specs: &[DisturbanceSpec], seed: u64) -> Result<Self, DisturbanceError> {
        for (i, s) in specs.iter().enumerate() {
            s.validate(i)?;
        }
        let gusts = specs
            .iter()
            .enumerate()
            .map(|(i, s)| match s {
                DisturbanceSpec::Gust { .. } => {
                    let mut rng = ChaCha8Rng::seed_from_u64(seed);
                    rng.set_stream(i as u64);
                    Some(Random::Gust(GustState { rng, value: [0.0; 3] }))
                }
                DisturbanceSpec::Turbulence { .. } => Some(Random::Turbulence(Dryden::new(seed, i as u64))),
                _ => None,
            })
            .collect();
        Ok(Self { specs: specs.to_vec(), gusts })
    }

    pub fn specs(&self) -> &[DisturbanceSpec] {
        &self.specs
    }

    /// The disturbance to hold over the step starting at `t` (s), of length `dt` (s).
    /// Call once per step, in order: gusts advance their state.
    pub fn sample(&mut self, t: f64, dt: f64) -> Disturbance {
        let mut w = Disturbance::default();
        for (spec, gust) in self.specs.iter().zip(self.gusts.iter_mut()) {
            let (start, end) = spec.window();
            let active = t >= start && t < end;
            match (*spec, gust) {
                (DisturbanceSpec::Periodic { period_s, lift_n, drag_n, moment_nm, .. }, _) if active => {
                    let s = (std::f64::consts::TAU * (t - start) / period_s).sin();
                    w.lift += lift_n * s;
                    w.drag += drag_n * s;
                    w.pitch_moment += moment_nm * s;
                }
                (DisturbanceSpec::Step { lift_n, drag_n, moment_nm, .. }, _) if active => {
                    w.lift += lift_n;
                    w.drag += drag_n;
                    w.pitch_moment += moment_nm;
                }
                (
                    DisturbanceSpec::Gust { lift_sigma_n, drag_sigma_n, moment_sigma_nm, correlation_time_s, .. },
                    Some(Random::Gust(g)),
                ) => {
                    // The process runs at all times so that its value at `start` is stationary.
                    let phi = (-dt / correlation_time_s).exp();
                    let gain = (1.0 - phi * phi).sqrt();
                    for (v, sigma) in g.value.iter_mut().zip([lift_sigma_n, drag_sigma_n, moment_sigma_nm]) {
                        *v = phi * *v + sigma * gain * standard_normal(&mut g.rng);
                    }
                    if active {
                        w.lift += g.value[0];
                        w.drag += g.value[1];
                        w.pitch_moment += g.value[2];
                    }
                }
                _ => {}
            }
        }
        w
    }

    /// The turbulence to hold over the step starting at `t` (s), of length `dt`
    /// (s), at `airspeed_mps` and `height_agl_m`. Call once per step, in order,
    /// beside [`DisturbanceField::sample`].
    pub fn sample_air(&mut self, t: f64, dt: f64, airspeed_mps: f64, height_agl_m: f64) -> AirMotion {
        let mut air = AirMotion::default();
        for (spec, state) in self.specs.iter().zip(self.gusts.iter_mut()) {
            if let (DisturbanceSpec::Turbulence { severity, scale, start_s, end_s }, Some(Random::Turbulence(d))) = (*spec, state)
            {
                // The filters run at all times so that their output at `start` is stationary.
                let a = d.step(&DrydenScales::at(height_agl_m, severity).scaled(scale), airspeed_mps, dt);
                if t >= start_s && t < end_s {
                    air.along_mps += a.along_mps;
                    air.side_mps += a.side_mps;
                    air.up_mps += a.up_mps;
                }
            }
        }
        air
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn gust() -> DisturbanceSpec {
        DisturbanceSpec::Gust {
            lift_sigma_n: 30.0,
            drag_sigma_n: 10.0,
            moment_sigma_nm: 20.0,
            correlation_time_s: 1.0,
            start_s: 0.0,
            end_s: f64::INFINITY,
        }
    }

    #[test]
    fn periodic_matches_the_paper_form() {
        let spec = DisturbanceSpec::Periodic {
            period_s: std::f64::consts::TAU,
            lift_n: 50.0,
            drag_n: 50.0,
            moment_nm: 50.0,
            start_s: 30.0,
            end_s: f64::INFINITY,
        };
        let mut f = DisturbanceField::new(&[spec], 0).unwrap();
        assert_eq!(f.sample(29.99, 0.01), Disturbance::default());
        let w = f.sample(30.0 + std::f64::consts::FRAC_PI_2, 0.01);
        assert!((w.lift - 50.0).abs() < 1e-9 && (w.pitch_moment - 50.0).abs() < 1e-9);
    }

    #[test]
    fn gusts_replay_bit_for_bit_and_have_the_stated_sigma() {
        let run = |seed| {
            let mut f = DisturbanceField::new(&[gust()], seed).unwrap();
            (0..200_000).map(|k| f.sample(k as f64 * 0.01, 0.01)).collect::<Vec<_>>()
        };
        let (a, b, c) = (run(7), run(7), run(8));
        assert!(a.iter().zip(&b).all(|(x, y)| x.lift.to_bits() == y.lift.to_bits()));
        assert!(a.iter().zip(&c).any(|(x, y)| x.lift != y.lift));
        let var = a.iter().map(|w| w.lift * w.lift).sum::<f64>() / a.len() as f64;
        assert!((var.sqrt() - 30.0).abs() < 3.0, "sigma {}", var.sqrt());
    }

    #[test]
    fn bad_specs_name_the_field() {
        let spec =
            DisturbanceSpec::Periodic { period_s: 0.0, lift_n: 1.0, drag_n: 0.0, moment_nm: 0.0, start_s: 0.0, end_s: 1.0 };
        let e = DisturbanceField::new(&[spec], 0).err().unwrap();
        assert_eq!(e.field, "period_s");
    }
}
