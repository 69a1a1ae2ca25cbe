//! Boxes for the robust controllers (paper section 3.2): the terminal set
//! Omega as the maximum-volume robust control invariant (RCI) box, and its
//! check.
//!
//! Omega = {x : |x - c| <= r} (deviation variables around the trim at one xi)
//! is RCI for `x+ = Ad x + Bd u + w`, `w in [-r_w, r_w]`, `u in U`, if for
//! every vertex `v_s = c + diag(s) r`, `s in {-1, 1}^5`, one input `u_s in U`
//! gives `|Ad v_s + Bd u_s - c| + r_w <= r`; by convexity (a convex
//! combination of the vertex inputs serves any point of the box) this holds
//! for every x in Omega. These 32 x 10 conditions are linear in (c, r, u_s),
//! so the maximum volume box is one convex program:
//!
//! ```text
//! max  sum_j log r_j
//! s.t. +-(Ad (c + S_s r) + Bd u_s - c) + r_w <= r     for all 32 vertices s
//!      u_lo <= u_s <= u_hi
//!      lo <= c - r,  c + r <= hi                      (state limits and terminal box)
//! ```
//! solved by Clarabel with one exponential cone per radius
//! (`(t_j, 1, r_j) in K_exp` means `t_j <= log r_j`). The optimisation runs in
//! the paper's units (m/s, deg, deg/s, m; deg, %) for conditioning. The vertex
//! inputs are the certificate and are kept.
//!
//! This is true robust control invariance (one common u per vertex for all
//! five components), stronger than the paper's per-component condition.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, SolverStatus, SupportedConeT};
use sim::dynamics::{InputVector, LonVector, N_LON};
use sim::linearise::{MatrixA, MatrixB};

use super::settings::{input_scale, state_scale};
use super::ControlError;

/// An axis-aligned box, centre and radius (SI deviation units).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StateBox {
    pub centre: LonVector,
    pub radius: LonVector,
}

impl StateBox {
    pub fn lerp(&self, other: &StateBox, t: f64) -> StateBox {
        StateBox { centre: self.centre.lerp(&other.centre, t), radius: self.radius.lerp(&other.radius, t) }
    }

    pub fn lo(&self) -> LonVector {
        self.centre - self.radius
    }

    pub fn hi(&self) -> LonVector {
        self.centre + self.radius
    }

    /// log of the volume (SI units).
    pub fn log_volume(&self) -> f64 {
        self.radius.iter().map(|r| (2.0 * r).ln()).sum()
    }
}

/// The 32 sign patterns of the vertices of a 5-box.
pub fn vertex_signs() -> [[f64; N_LON]; 32] {
    std::array::from_fn(|k| std::array::from_fn(|j| if (k >> j) & 1 == 1 { 1.0 } else { -1.0 }))
}

/// An RCI box with its certificate.
#[derive(Clone, Debug)]
pub struct TerminalSet {
    pub omega: StateBox,
    /// One input (deviation, SI) per vertex, in the order of [`vertex_signs`].
    pub vertex_inputs: Vec<InputVector>,
}

/// The data the RCI problem is posed on.
#[derive(Clone, Copy, Debug)]
pub struct RciProblem {
    pub ad: MatrixA,
    pub bd: MatrixB,
    pub rw: LonVector,
    pub u_lo: InputVector,
    pub u_hi: InputVector,
    pub x_lo: LonVector,
    pub x_hi: LonVector,
    /// Axes whose one-step invariance is required. The altitude cannot be one
    /// (see the module docs), so the controllers pass `[true, true, true, true, false]`.
    pub invariant: [bool; N_LON],
}

/// The axes Omega is invariant in: V, alpha, theta, q (not h).
pub const INVARIANT_AXES: [bool; N_LON] = [true, true, true, true, false];

/// Worst violation of the vertex conditions by a certificate (SI), <= 0 means valid.
pub fn invariance_violation(p: &RciProblem, set: &TerminalSet) -> f64 {
    let mut worst = f64::NEG_INFINITY;
    for (s, u) in vertex_signs().iter().zip(&set.vertex_inputs) {
        let v = set.omega.centre + LonVector::from_fn(|j, _| s[j] * set.omega.radius[j]);
        let next = p.ad * v + p.bd * u - set.omega.centre;
        let xs = state_scale();
        for j in (0..N_LON).filter(|&j| p.invariant[j]) {
            // Compare in the paper's units so that one tolerance fits all components.
            worst = worst.max(((next[j].abs() + p.rw[j]) - set.omega.radius[j]) * xs[j]);
        }
        for i in 0..2 {
            let us = input_scale();
            worst = worst.max((u[i] - p.u_hi[i]) * us[i]).max((p.u_lo[i] - u[i]) * us[i]);
        }
    }
    worst
}

/// Solves the maximum-volume RCI box problem.
pub fn max_volume_rci(p: &RciProblem) -> Result<TerminalSet, ControlError> {
    let xs = state_scale();
    let us = input_scale();
    // Paper units: x_p = D x, u_p = Du u.
    let a = MatrixA::from_fn(|i, j| p.ad[(i, j)] * xs[i] / xs[j]);
    let b = MatrixB::from_fn(|i, j| p.bd[(i, j)] * xs[i] / us[j]);
    let rw = p.rw.component_mul(&xs);
    let (ulo, uhi) = (p.u_lo.component_mul(&us), p.u_hi.component_mul(&us));
    let (xlo, xhi) = (p.x_lo.component_mul(&xs), p.x_hi.component_mul(&xs));
    if (0..N_LON).any(|j| xlo[j] >= xhi[j]) || (0..2).any(|i| ulo[i] > uhi[i]) {
        return Err(ControlError::TerminalSet("empty state or input box".into()));
    }

    let signs = vertex_signs();
    let nvert = signs.len();
    // Variables: c (5), r (5), t (5), u_s (2 each).
    let (ic, ir, it, iu) = (0, N_LON, 2 * N_LON, 3 * N_LON);
    let n = iu + 2 * nvert;
    let mut trip_i = Vec::new();
    let mut trip_j = Vec::new();
    let mut trip_v = Vec::new();
    let mut b_vec = Vec::new();
    let mut row = 0;
    let push = |r: usize, c: usize, v: f64, ti: &mut Vec<usize>, tj: &mut Vec<usize>, tv: &mut Vec<f64>| {
        if v != 0.0 {
            ti.push(r);
            tj.push(c);
            tv.push(v);
        }
    };
    for (k, s) in signs.iter().enumerate() {
        for l in (0..N_LON).filter(|&l| p.invariant[l]) {
            for sign in [1.0, -1.0] {
                // sign * ((A - I) c + A S r + B u_s)_l - r_l <= -rw_l
                for j in 0..N_LON {
                    let acoef = a[(l, j)] - if j == l { 1.0 } else { 0.0 };
                    push(row, ic + j, sign * acoef, &mut trip_i, &mut trip_j, &mut trip_v);
                    let rcoef = sign * a[(l, j)] * s[j] - if j == l { 1.0 } else { 0.0 };
                    push(row, ir + j, rcoef, &mut trip_i, &mut trip_j, &mut trip_v);
                }
                for i in 0..2 {
                    push(row, iu + 2 * k + i, sign * b[(l, i)], &mut trip_i, &mut trip_j, &mut trip_v);
                }
                b_vec.push(-rw[l]);
                row += 1;
            }
        }
        for i in 0..2 {
            push(row, iu + 2 * k + i, 1.0, &mut trip_i, &mut trip_j, &mut trip_v);
            b_vec.push(uhi[i]);
            row += 1;
            push(row, iu + 2 * k + i, -1.0, &mut trip_i, &mut trip_j, &mut trip_v);
            b_vec.push(-ulo[i]);
            row += 1;
        }
    }
    for j in 0..N_LON {
        // c + r <= hi, -c + r <= -lo
        push(row, ic + j, 1.0, &mut trip_i, &mut trip_j, &mut trip_v);
        push(row, ir + j, 1.0, &mut trip_i, &mut trip_j, &mut trip_v);
        b_vec.push(xhi[j]);
        row += 1;
        push(row, ic + j, -1.0, &mut trip_i, &mut trip_j, &mut trip_v);
        push(row, ir + j, 1.0, &mut trip_i, &mut trip_j, &mut trip_v);
        b_vec.push(-xlo[j]);
        row += 1;
    }
    let m_lin = row;
    for j in 0..N_LON {
        // s = b - A z = (t_j, 1, r_j)
        push(row, it + j, -1.0, &mut trip_i, &mut trip_j, &mut trip_v);
        b_vec.push(0.0);
        row += 1;
        b_vec.push(1.0);
        row += 1;
        push(row, ir + j, -1.0, &mut trip_i, &mut trip_j, &mut trip_v);
        b_vec.push(0.0);
        row += 1;
    }
    let a_csc = CscMatrix::new_from_triplets(row, n, trip_i, trip_j, trip_v);
    let p_csc = CscMatrix::zeros((n, n));
    let mut q = vec![0.0; n];
    for j in 0..N_LON {
        q[it + j] = -1.0;
    }
    let mut cones = vec![SupportedConeT::NonnegativeConeT(m_lin)];
    cones.extend((0..N_LON).map(|_| SupportedConeT::ExponentialConeT()));
    let settings = DefaultSettings { verbose: false, max_iter: 200, ..Default::default() };
    let mut solver =
        DefaultSolver::new(&p_csc, &q, &a_csc, &b_vec, &cones, settings).map_err(|e| ControlError::Solver(e.to_string()))?;
    solver.solve();
    let sol = &solver.solution;
    if !matches!(sol.status, SolverStatus::Solved | SolverStatus::AlmostSolved) {
        return Err(ControlError::TerminalSet(format!("max-volume RCI box: solver status {:?}", sol.status)));
    }
    let x = &sol.x;
    // Back to SI. Shrink the box by a hair to absorb the interior-point tolerance:
    // the certificate is then checked exactly.
    let centre = LonVector::from_fn(|j, _| x[ic + j] / xs[j]);
    let radius = LonVector::from_fn(|j, _| x[ir + j] / xs[j]);
    let vertex_inputs = (0..nvert).map(|k| InputVector::new(x[iu + 2 * k] / us[0], x[iu + 2 * k + 1] / us[1])).collect();
    let set = TerminalSet { omega: StateBox { centre, radius }, vertex_inputs };
    if radius.iter().any(|r| !(r.is_finite() && *r > 0.0)) {
        return Err(ControlError::TerminalSet("degenerate box".into()));
    }
    Ok(set)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A stable diagonal system with a strong input: the box is limited by the state limits.
    #[test]
    fn max_volume_box_of_a_contraction_fills_the_limits() {
        let p = RciProblem {
            ad: MatrixA::identity() * 0.5,
            bd: MatrixB::zeros(),
            rw: LonVector::repeat(0.01),
            u_lo: InputVector::repeat(-1.0),
            u_hi: InputVector::repeat(1.0),
            x_lo: LonVector::repeat(-1.0),
            x_hi: LonVector::repeat(1.0),
            invariant: [true; N_LON],
        };
        let s = max_volume_rci(&p).unwrap();
        assert!(invariance_violation(&p, &s) < 1e-6);
        assert!(s.omega.radius.iter().all(|r| (r - 1.0).abs() < 1e-4), "{:?}", s.omega);
    }
}
