//! Fixed-step classical Runge-Kutta (RK4) on fixed-size vectors: no
//! allocation per step.

use nalgebra::SVector;

/// One RK4 step of x' = f(x) over `dt`; inputs are held over the step (zero-order hold).
pub fn rk4_step<const N: usize>(
    f: impl Fn(&SVector<f64, N>) -> SVector<f64, N>,
    x: &SVector<f64, N>,
    dt: f64,
) -> SVector<f64, N> {
    let k1 = f(x);
    let k2 = f(&(x + k1 * (0.5 * dt)));
    let k3 = f(&(x + k2 * (0.5 * dt)));
    let k4 = f(&(x + k3 * dt));
    x + (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (dt / 6.0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector2;

    #[test]
    fn fourth_order_on_harmonic_oscillator() {
        // x'' = -x from (1, 0): after 2 pi the state returns to (1, 0).
        let run = |dt: f64| {
            let n = (2.0 * std::f64::consts::PI / dt).round() as usize;
            let mut x = Vector2::new(1.0, 0.0);
            for _ in 0..n {
                x = rk4_step(|s| Vector2::new(s[1], -s[0]), &x, 2.0 * std::f64::consts::PI / n as f64);
            }
            (x - Vector2::new(1.0, 0.0)).norm()
        };
        let (e1, e2) = (run(0.1), run(0.05));
        assert!(e1 < 1e-4);
        assert!((e1 / e2) > 14.0 && (e1 / e2) < 18.0, "halving dt cuts the error ~16x: {}", e1 / e2);
    }
}
