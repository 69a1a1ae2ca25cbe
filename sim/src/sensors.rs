//! Sensors: what the autopilot is told of the plant's truth. A layer on top of
//! the plant (which stays exact): each longitudinal state is measured with
//! additive white Gaussian noise of its own standard deviation,
//!
//! ```text
//! y_k = x_k + sigma .* n_k,   n_k ~ N(0, I), one draw per measurement,
//! ```
//!
//! from a ChaCha8 stream seeded by the scenario, so a noisy run replays bit for
//! bit. Position, heading and bank are passed through (no GPS or compass model).
//! With every sigma zero the measurement is the truth and no number is drawn.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use thiserror::Error;

use crate::disturbance::standard_normal;
use crate::dynamics::State;

/// Standard deviation of each sensor's noise (0: exact).
#[derive(Clone, Copy, Debug, PartialEq, Default, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SensorNoise {
    /// Airspeed, m/s.
    pub airspeed_mps: f64,
    /// Angle of attack, rad.
    pub alpha_rad: f64,
    /// Pitch angle, rad.
    pub theta_rad: f64,
    /// Pitch rate, rad/s.
    pub pitch_rate_radps: f64,
    /// Altitude, m.
    pub altitude_m: f64,
}

/// A noise level that cannot be used.
#[derive(Debug, Error, Clone, Copy, PartialEq)]
pub enum SensorError {
    #[error("sensor noise `{field}` = {value}: must be finite and at least 0")]
    BadSigma { field: &'static str, value: f64 },
}

impl SensorNoise {
    fn fields(&self) -> [(&'static str, f64); 5] {
        [
            ("airspeed_mps", self.airspeed_mps),
            ("alpha_rad", self.alpha_rad),
            ("theta_rad", self.theta_rad),
            ("pitch_rate_radps", self.pitch_rate_radps),
            ("altitude_m", self.altitude_m),
        ]
    }

    pub fn validate(&self) -> Result<(), SensorError> {
        match self.fields().into_iter().find(|(_, v)| !(v.is_finite() && *v >= 0.0)) {
            Some((field, value)) => Err(SensorError::BadSigma { field, value }),
            None => Ok(()),
        }
    }

    /// True when every sensor is exact.
    pub fn is_zero(&self) -> bool {
        self.fields().iter().all(|(_, v)| *v == 0.0)
    }
}

/// The sensor layer: noise levels and the seeded stream they draw from.
#[derive(Clone, Debug)]
pub struct Sensors {
    noise: SensorNoise,
    rng: ChaCha8Rng,
}

impl Sensors {
    pub fn new(noise: SensorNoise, seed: u64) -> Result<Self, SensorError> {
        noise.validate()?;
        Ok(Self { noise, rng: ChaCha8Rng::seed_from_u64(seed) })
    }

    /// Exact sensors.
    pub fn exact() -> Self {
        Self { noise: SensorNoise::default(), rng: ChaCha8Rng::seed_from_u64(0) }
    }

    pub fn noise(&self) -> &SensorNoise {
        &self.noise
    }

    /// Changes the noise levels (the stream goes on where it was).
    pub fn set_noise(&mut self, noise: SensorNoise) -> Result<(), SensorError> {
        noise.validate()?;
        self.noise = noise;
        Ok(())
    }

    /// One measurement of `truth`.
    pub fn measure(&mut self, truth: &State) -> State {
        if self.noise.is_zero() {
            return *truth;
        }
        let n = self.noise;
        let mut y = *truth;
        y.airspeed += n.airspeed_mps * standard_normal(&mut self.rng);
        y.alpha += n.alpha_rad * standard_normal(&mut self.rng);
        y.theta += n.theta_rad * standard_normal(&mut self.rng);
        y.pitch_rate += n.pitch_rate_radps * standard_normal(&mut self.rng);
        y.altitude += n.altitude_m * standard_normal(&mut self.rng);
        y
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn truth() -> State {
        State { airspeed: 40.0, alpha: 0.05, theta: 0.05, pitch_rate: 0.0, altitude: 5000.0, ..State::default() }
    }

    #[test]
    fn exact_sensors_return_the_truth() {
        let mut s = Sensors::exact();
        assert_eq!(s.measure(&truth()), truth());
    }

    /// Sample mean and standard deviation over 20 000 draws: the mean within
    /// 4 sigma / sqrt(n) of the truth, the deviation within 3 % of the setting.
    #[test]
    fn noise_has_the_set_deviation_and_replays() {
        let noise = SensorNoise { airspeed_mps: 0.5, alpha_rad: 0.0, theta_rad: 0.01, pitch_rate_radps: 0.02, altitude_m: 3.0 };
        let mut s = Sensors::new(noise, 7).unwrap();
        let n = 20_000;
        let (mut sum, mut sum2) = ([0.0; 5], [0.0; 5]);
        for _ in 0..n {
            let y = s.measure(&truth());
            let t = truth();
            let e = [
                y.airspeed - t.airspeed,
                y.alpha - t.alpha,
                y.theta - t.theta,
                y.pitch_rate - t.pitch_rate,
                y.altitude - t.altitude,
            ];
            for i in 0..5 {
                sum[i] += e[i];
                sum2[i] += e[i] * e[i];
            }
            assert_eq!((y.north, y.heading), (t.north, t.heading));
        }
        let sigma = [0.5, 0.0, 0.01, 0.02, 3.0];
        for i in 0..5 {
            let mean = sum[i] / n as f64;
            let sd = (sum2[i] / n as f64 - mean * mean).max(0.0).sqrt();
            assert!(mean.abs() <= 4.0 * sigma[i] / (n as f64).sqrt() + 1e-15, "{i}: mean {mean}");
            assert!((sd - sigma[i]).abs() <= 0.03 * sigma[i] + 1e-15, "{i}: sd {sd}");
        }
        let (mut a, mut b) = (Sensors::new(noise, 7).unwrap(), Sensors::new(noise, 7).unwrap());
        assert_eq!(a.measure(&truth()), b.measure(&truth()), "seeded: replays");
    }

    #[test]
    fn bad_levels_are_refused() {
        let bad = SensorNoise { altitude_m: -1.0, ..SensorNoise::default() };
        assert!(matches!(Sensors::new(bad, 0), Err(SensorError::BadSigma { field: "altitude_m", .. })));
        let mut s = Sensors::exact();
        assert!(s.set_noise(SensorNoise { airspeed_mps: f64::NAN, ..SensorNoise::default() }).is_err());
        assert!(s.noise().is_zero());
    }
}
