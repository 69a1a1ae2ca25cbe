//! The discrete algebraic Riccati equation
//! `P = A'PA - A'PB (R + B'PB)^-1 B'PA + Q` by the structured doubling
//! algorithm (Chu, Fan, Lin 2005), which converges quadratically, and the LQR
//! gain `K = -(R + B'PB)^-1 B'PA` for `u = K x`.

use nalgebra::{Matrix2, SMatrix};
use sim::dynamics::{InputVector, LonVector, N_LON};
use sim::linearise::{MatrixA, MatrixB};

/// LQR gain, u = K x.
pub type Gain = SMatrix<f64, 2, N_LON>;

/// P and K of the infinite-horizon LQR, or `None` if the iteration fails
/// (not stabilisable, or numerically broken).
pub fn dare(a: &MatrixA, b: &MatrixB, q: &LonVector, r: &InputVector) -> Option<(MatrixA, Gain)> {
    let r_inv = Matrix2::from_diagonal(&r.map(|v| 1.0 / v));
    let mut ak = *a;
    let mut gk = b * r_inv * b.transpose();
    let mut hk = MatrixA::from_diagonal(q);
    let eye = MatrixA::identity();
    for _ in 0..100 {
        let w_inv = (eye + gk * hk).try_inverse()?;
        let a_next = ak * w_inv * ak;
        let g_next = gk + ak * w_inv * gk * ak.transpose();
        let h_next = hk + ak.transpose() * hk * w_inv * ak;
        let change = (h_next - hk).norm() / h_next.norm().max(1e-300);
        ak = a_next;
        gk = 0.5 * (g_next + g_next.transpose());
        hk = 0.5 * (h_next + h_next.transpose());
        if !hk.iter().all(|v| v.is_finite()) {
            return None;
        }
        if change < 1e-13 {
            break;
        }
    }
    let p = hk;
    let rbpb = Matrix2::from_diagonal(r) + b.transpose() * p * b;
    let k = -(rbpb.try_inverse()? * b.transpose() * p * a);
    // Residual check: P must satisfy the equation it claims to solve.
    let residual = a.transpose() * p * a + a.transpose() * p * b * k + MatrixA::from_diagonal(q) - p;
    // Written so that a NaN residual is refused too.
    if residual.norm().partial_cmp(&(1e-6 * p.norm().max(1.0))).is_none_or(|o| o.is_gt()) {
        return None;
    }
    Some((p, k))
}

/// Spectral radius of a square matrix.
pub fn spectral_radius(m: &MatrixA) -> f64 {
    m.complex_eigenvalues().iter().map(|l| l.norm()).fold(0.0, f64::max)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dare_stabilises_the_lpv_model_everywhere() {
        let ac = sim::Aircraft::default_aircraft();
        let m = sim::lpv::LpvModel::fit(&ac, 40.0, 5000.0, 1).unwrap().model;
        let w = crate::control::ControllerSettings::default().weights();
        for i in 0..=10 {
            let d = m.discretise(i as f64 / 10.0, 0.1);
            let (p, k) = dare(&d.ad, &d.bd, &w.q, &w.r).expect("DARE");
            assert!(spectral_radius(&(d.ad + d.bd * k)) < 0.999);
            assert!(p.symmetric_eigenvalues().min() > 0.0);
        }
    }
}
