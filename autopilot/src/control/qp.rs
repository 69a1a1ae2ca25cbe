//! A QP `min 1/2 z'Pz + q'z  s.t.  A z <= b` held in one Clarabel solver for
//! the life of the controller. The caller fills dense buffers; the sparsity
//! pattern handed to Clarabel is dense for P and structural for A (the
//! nonzeros of two representative fills at construction: causality makes the condensed
//! matrices block lower triangular, and input bounds of the plain MPC are
//! single entries), which keeps the KKT factorisation small. Every step only
//! overwrites values through Clarabel's data-updating API (`update_P`,
//! `update_q`, `update_A`, `update_b`); nothing is allocated. A value that
//! appears outside the pattern makes the solve fail (and the fallback chain
//! take over) rather than be dropped.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, SolverStatus, SupportedConeT};
use nalgebra::DMatrix;

use super::ControlError;

/// Outcome of one solve.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum QpOutcome {
    Solved,
    AlmostSolved,
    Failed,
}

pub struct DenseQp {
    pub n: usize,
    pub m: usize,
    /// Upper triangle is read; the caller zeroes and refills it each step.
    pub p: DMatrix<f64>,
    pub q: Vec<f64>,
    pub a: DMatrix<f64>,
    pub b: Vec<f64>,
    p_nz: Vec<f64>,
    a_nz: Vec<f64>,
    /// Structural entries (row, col), in CSC order.
    p_idx: Vec<(usize, usize)>,
    a_idx: Vec<(usize, usize)>,
    /// Number of structural entries in each column, for the outside-pattern check.
    p_mask: DMatrix<bool>,
    a_mask: DMatrix<bool>,
    solver: DefaultSolver<f64>,
    pub iterations: u32,
}

impl std::fmt::Debug for DenseQp {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("DenseQp").field("n", &self.n).field("m", &self.m).finish_non_exhaustive()
    }
}

impl DenseQp {
    /// Allocates zeroed data of n variables and m rows; [`DenseQp::init`]
    /// then builds the solver from the data filled in meanwhile.
    pub fn new(n: usize, m: usize) -> Result<Self, ControlError> {
        Ok(Self {
            n,
            m,
            p_nz: Vec::new(),
            a_nz: Vec::new(),
            p_idx: Vec::new(),
            a_idx: Vec::new(),
            p_mask: DMatrix::from_element(n, n, false),
            a_mask: DMatrix::from_element(m, n, false),
            p: DMatrix::zeros(n, n),
            q: vec![0.0; n],
            a: DMatrix::zeros(m, n),
            b: vec![0.0; m],
            solver: placeholder_solver()?,
            iterations: 0,
        })
    }

    /// Adds the nonzeros of the current data to the pattern of A. Called on
    /// two different representative fills, so that an entry that happens to
    /// cancel to zero in one of them is still structural.
    pub fn mark_pattern(&mut self) {
        for j in 0..self.n {
            for i in 0..self.m {
                if self.a[(i, j)] != 0.0 {
                    self.a_mask[(i, j)] = true;
                }
            }
        }
    }

    /// Builds the solver from the current (representative) data: Clarabel
    /// equilibrates on these values once and reapplies that scaling to every update.
    pub fn init(&mut self, settings: DefaultSettings<f64>) -> Result<(), ControlError> {
        let (n, m) = (self.n, self.m);
        let (mut pc, mut pr, mut ac, mut ar) = (vec![0], Vec::new(), vec![0], Vec::new());
        self.p_idx.clear();
        self.a_idx.clear();
        for j in 0..n {
            for i in 0..=j {
                // P is dense (H = Gamma' Q Gamma + R has no structural zeros).
                self.p_idx.push((i, j));
                self.p_mask[(i, j)] = true;
                pr.push(i);
            }
            pc.push(pr.len());
            for i in 0..m {
                if self.a_mask[(i, j)] || self.a[(i, j)] != 0.0 {
                    self.a_idx.push((i, j));
                    self.a_mask[(i, j)] = true;
                    ar.push(i);
                }
            }
            ac.push(ar.len());
        }
        self.p_nz = vec![0.0; self.p_idx.len()];
        self.a_nz = vec![0.0; self.a_idx.len()];
        self.pack();
        let p_csc = CscMatrix::new(n, n, pc, pr, self.p_nz.clone());
        let a_csc = CscMatrix::new(m, n, ac, ar, self.a_nz.clone());
        let cones = [SupportedConeT::NonnegativeConeT(m)];
        self.solver = DefaultSolver::new(&p_csc, &self.q, &a_csc, &self.b, &cones, settings)
            .map_err(|e| ControlError::Solver(e.to_string()))?;
        Ok(())
    }

    /// Copies the structural entries into the CSC value buffers; false if a
    /// nonzero lies outside the pattern.
    fn pack(&mut self) -> bool {
        for (v, &(i, j)) in self.p_nz.iter_mut().zip(&self.p_idx) {
            *v = self.p[(i, j)];
        }
        for (v, &(i, j)) in self.a_nz.iter_mut().zip(&self.a_idx) {
            *v = self.a[(i, j)];
        }
        let p_out = (0..self.n).any(|j| (0..=j).any(|i| self.p[(i, j)] != 0.0 && !self.p_mask[(i, j)]));
        let a_out = (0..self.n).any(|j| (0..self.m).any(|i| self.a[(i, j)] != 0.0 && !self.a_mask[(i, j)]));
        !(p_out || a_out)
    }

    /// Zeroes P, q, A, b before a refill.
    pub fn clear(&mut self) {
        self.p.fill(0.0);
        self.a.fill(0.0);
        self.q.iter_mut().for_each(|v| *v = 0.0);
        self.b.iter_mut().for_each(|v| *v = 0.0);
    }

    /// Pushes the current data into the solver and solves.
    pub fn solve(&mut self) -> QpOutcome {
        let in_pattern = self.pack();
        let finite = in_pattern && self.p_nz.iter().chain(&self.a_nz).chain(&self.q).chain(&self.b).all(|v| v.is_finite());
        if !finite {
            self.iterations = 0;
            return QpOutcome::Failed;
        }
        let updated = self
            .solver
            .update_P(&self.p_nz)
            .and_then(|_| self.solver.update_A(&self.a_nz))
            .and_then(|_| self.solver.update_q(&self.q))
            .and_then(|_| self.solver.update_b(&self.b));
        if updated.is_err() {
            return QpOutcome::Failed;
        }
        self.solver.solve();
        let sol = &self.solver.solution;
        self.iterations = sol.iterations;
        let usable = sol.x.iter().all(|v| v.is_finite());
        match sol.status {
            SolverStatus::Solved if usable => QpOutcome::Solved,
            SolverStatus::AlmostSolved if usable => QpOutcome::AlmostSolved,
            _ => QpOutcome::Failed,
        }
    }

    /// The primal solution of the last solve.
    pub fn x(&self) -> &[f64] {
        &self.solver.solution.x
    }
}

/// A 1x1 solver used only while the real one is being built.
fn placeholder_solver() -> Result<DefaultSolver<f64>, ControlError> {
    let p = CscMatrix::new(1, 1, vec![0, 1], vec![0], vec![1.0]);
    let a = CscMatrix::new(1, 1, vec![0, 1], vec![0], vec![1.0]);
    let settings = DefaultSettings { verbose: false, presolve_enable: false, ..Default::default() };
    DefaultSolver::new(&p, &[0.0], &a, &[1.0], &[SupportedConeT::NonnegativeConeT(1)], settings)
        .map_err(|e| ControlError::Solver(e.to_string()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn solves_and_resolves_with_new_data() {
        // min 1/2 (z1^2 + z2^2) - z1 - z2  s.t. z1 + z2 <= 1
        let p = DMatrix::identity(2, 2);
        let a = DMatrix::from_row_slice(1, 2, &[1.0, 1.0]);
        let settings = DefaultSettings { verbose: false, presolve_enable: false, ..Default::default() };
        let mut qp = DenseQp::new(2, 1).unwrap();
        qp.p = p;
        qp.a = a;
        qp.q = vec![-1.0, -1.0];
        qp.b = vec![1.0];
        qp.init(settings).unwrap();
        assert_eq!(qp.solve(), QpOutcome::Solved);
        assert!((qp.x()[0] - 0.5).abs() < 1e-6);
        qp.b[0] = 3.0;
        assert_eq!(qp.solve(), QpOutcome::Solved);
        assert!((qp.x()[0] - 1.0).abs() < 1e-6, "unconstrained optimum");
        // 0 z <= -1 is infeasible.
        qp.a[(0, 0)] = 0.0;
        qp.a[(0, 1)] = 0.0;
        qp.b[0] = -1.0;
        assert_eq!(qp.solve(), QpOutcome::Failed);
    }
}
