//! Polynomials in the morphing ratio xi, the form every xi-dependent
//! coefficient takes in an aircraft file.

use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

/// `p(xi) = c[0] + c[1] xi + c[2] xi^2 + ...` (ascending powers).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(transparent)]
pub struct Poly(pub Vec<f64>);

impl Poly {
    pub fn constant(c: f64) -> Self {
        Self(vec![c])
    }

    /// Horner evaluation; allocation-free.
    pub fn eval(&self, xi: f64) -> f64 {
        self.0.iter().rev().fold(0.0, |acc, c| acc * xi + c)
    }

    /// Least-squares fit of the given degree to samples `(xi, value)`.
    /// Used at calibration time only.
    pub fn fit(samples: &[(f64, f64)], degree: usize) -> Self {
        let n = degree + 1;
        let vander = DMatrix::from_fn(samples.len(), n, |r, c| samples[r].0.powi(c as i32));
        let y = DVector::from_iterator(samples.len(), samples.iter().map(|s| s.1));
        let coeffs = vander.svd(true, true).solve(&y, 1e-14).expect("SVD with both U and V computed always solves");
        Self(coeffs.iter().copied().collect())
    }

    pub fn is_finite(&self) -> bool {
        !self.0.is_empty() && self.0.iter().all(|c| c.is_finite())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn eval_and_fit_roundtrip() {
        let p = Poly(vec![0.1655, -0.2282, 0.1626, -0.0546]);
        assert!((p.eval(0.0) - 0.1655).abs() < 1e-15);
        assert!((p.eval(1.0) - 0.0453).abs() < 1e-12);
        let samples: Vec<_> = (0..=10).map(|i| (i as f64 / 10.0, p.eval(i as f64 / 10.0))).collect();
        let q = Poly::fit(&samples, 3);
        for (a, b) in p.0.iter().zip(&q.0) {
            assert!((a - b).abs() < 1e-10);
        }
    }
}
