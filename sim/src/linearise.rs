//! Jacobian linearisation of paper eq. (5) about a trim point by central
//! differences: dx' = A dx + B du + E w over the paper's five states
//! (position and heading affect nothing, so they are left out; the model is
//! the wings-level one, bank zero).

use nalgebra::{SMatrix, SVector};

use crate::aircraft::Aircraft;
use crate::dynamics::{self, DisturbanceVector, InputVector, LonVector, State, N_LON};
use crate::trim::Trim;

pub type MatrixA = SMatrix<f64, N_LON, N_LON>;
pub type MatrixB = SMatrix<f64, N_LON, 2>;
pub type MatrixE = SMatrix<f64, N_LON, 3>;

/// The linear model at one operating point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Linearisation {
    pub a: MatrixA,
    pub b: MatrixB,
    /// Disturbance input matrix for w = [lift N, drag N, moment N m].
    pub e: MatrixE,
}

fn lon_derivative(aircraft: &Aircraft, xi: f64, x: &LonVector, u: &InputVector, w: &DisturbanceVector) -> LonVector {
    let full = State::default().with_lon(x).to_vector();
    dynamics::derivative(aircraft, xi, &full, u, w).fixed_rows::<N_LON>(0).into_owned()
}

/// Central-difference Jacobian of `g` at `z`, with per-component steps `h`.
fn jacobian<const M: usize>(
    g: impl Fn(&SVector<f64, M>) -> LonVector,
    z: &SVector<f64, M>,
    h: &SVector<f64, M>,
) -> SMatrix<f64, N_LON, M> {
    let mut jac = SMatrix::<f64, N_LON, M>::zeros();
    for j in 0..M {
        let mut zp = *z;
        let mut zm = *z;
        zp[j] += h[j];
        zm[j] -= h[j];
        jac.set_column(j, &((g(&zp) - g(&zm)) / (2.0 * h[j])));
    }
    jac
}

/// Linearises about an arbitrary point (x, u, w = 0) at shape xi.
pub fn linearise_at(aircraft: &Aircraft, xi: f64, x: &LonVector, u: &InputVector) -> Linearisation {
    let w0 = DisturbanceVector::zeros();
    // Steps near the cube root of machine epsilon times each variable's scale.
    let hx = LonVector::new(1e-4 * x[0].abs().max(1.0), 1e-6, 1e-6, 1e-6, 1e-3);
    let hu = InputVector::new(1e-6, 1e-6);
    let hw = DisturbanceVector::new(1.0, 1.0, 1.0); // the model is affine in w
    Linearisation {
        a: jacobian(|z| lon_derivative(aircraft, xi, z, u, &w0), x, &hx),
        b: jacobian(|z| lon_derivative(aircraft, xi, x, z, &w0), u, &hu),
        e: jacobian(|z| lon_derivative(aircraft, xi, x, u, z), &w0, &hw),
    }
}

/// Linearises about a trim point.
pub fn linearise(aircraft: &Aircraft, trim: &Trim) -> Linearisation {
    linearise_at(aircraft, trim.xi, &trim.state.lon(), &trim.controls.to_vector())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::trim::trim;

    /// Hand-derived entries of A and B at trim, from differentiating eq. (5).
    #[test]
    fn matches_analytic_entries() {
        let a = Aircraft::default_aircraft();
        let t = trim(&a, 40.0, 5000.0, 0.3, 0.0).unwrap();
        let lin = linearise(&a, &t);
        let g = crate::atmosphere::G0;
        let m = a.mass_kg;
        // d(theta')/dq = 1, d(h')/d(theta) = V cos(gamma) = V, d(h')/d(alpha) = -V.
        assert!((lin.a[(2, 3)] - 1.0).abs() < 1e-9);
        assert!((lin.a[(4, 2)] - 40.0).abs() < 1e-6);
        assert!((lin.a[(4, 1)] + 40.0).abs() < 1e-6);
        // dV'/dtheta = -g cos(gamma) = -g.
        assert!((lin.a[(0, 2)] + g).abs() < 1e-6);
        // dV'/d(throttle) = T_max cos(alpha) / m.
        assert!((lin.b[(0, 1)] - a.max_thrust_n * t.state.alpha.cos() / m).abs() < 1e-6);
        // dq'/d(elevator) = qbar S c C_mde / I_y.
        let rho = crate::atmosphere::isa(5000.0).unwrap().density;
        let mde =
            0.5 * rho * 1600.0 * a.wing_area(0.3) * a.mean_chord_m * a.aero.cm_elevator_per_rad.eval(0.3) / a.pitch_inertia_kg_m2;
        assert!((lin.b[(3, 0)] - mde).abs() < 1e-6 * mde.abs());
        // E: lift enters alpha' as -1/(mV), drag enters V' as -1/m, moment enters q' as 1/I_y.
        assert!((lin.e[(1, 0)] + 1.0 / (m * 40.0)).abs() < 1e-12);
        assert!((lin.e[(0, 1)] + 1.0 / m).abs() < 1e-12);
        assert!((lin.e[(3, 2)] - 1.0 / a.pitch_inertia_kg_m2).abs() < 1e-12);
    }
}
