//! A dense QP `min 1/2 z'Pz + q'z  s.t.  A z <= b` held in one Clarabel
//! solver for the life of the controller. The sparsity patterns are dense
//! (upper triangle of P, all of A) and fixed at construction, so every step
//! only overwrites values through Clarabel's data-updating API
//! (`update_P`, `update_q`, `update_A`, `update_b`); nothing is allocated.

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
    solver: DefaultSolver<f64>,
    pub iterations: u32,
}

fn dense_upper_pattern(n: usize) -> (Vec<usize>, Vec<usize>) {
    let mut colptr = Vec::with_capacity(n + 1);
    let mut rowval = Vec::with_capacity(n * (n + 1) / 2);
    colptr.push(0);
    for j in 0..n {
        rowval.extend(0..=j);
        colptr.push(rowval.len());
    }
    (colptr, rowval)
}

fn dense_pattern(m: usize, n: usize) -> (Vec<usize>, Vec<usize>) {
    let colptr = (0..=n).map(|j| j * m).collect();
    let rowval = (0..n).flat_map(|_| 0..m).collect();
    (colptr, rowval)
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
            p_nz: vec![0.0; n * (n + 1) / 2],
            a_nz: vec![0.0; m * n],
            p: DMatrix::zeros(n, n),
            q: vec![0.0; n],
            a: DMatrix::zeros(m, n),
            b: vec![0.0; m],
            solver: placeholder_solver()?,
            iterations: 0,
        })
    }

    /// Builds the solver from the current (representative) data: Clarabel
    /// equilibrates on these values once and reapplies that scaling to every update.
    pub fn init(&mut self, settings: DefaultSettings<f64>) -> Result<(), ControlError> {
        self.pack();
        let (n, m) = (self.n, self.m);
        let (pc, pr) = dense_upper_pattern(n);
        let (ac, ar) = dense_pattern(m, n);
        let p_csc = CscMatrix::new(n, n, pc, pr, self.p_nz.clone());
        let a_csc = CscMatrix::new(m, n, ac, ar, self.a_nz.clone());
        let cones = [SupportedConeT::NonnegativeConeT(m)];
        self.solver = DefaultSolver::new(&p_csc, &self.q, &a_csc, &self.b, &cones, settings)
            .map_err(|e| ControlError::Solver(e.to_string()))?;
        Ok(())
    }

    fn pack(&mut self) {
        let mut k = 0;
        for j in 0..self.n {
            for i in 0..=j {
                self.p_nz[k] = self.p[(i, j)];
                k += 1;
            }
        }
        for j in 0..self.n {
            for i in 0..self.m {
                self.a_nz[j * self.m + i] = self.a[(i, j)];
            }
        }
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
        self.pack();
        let finite = self.p_nz.iter().chain(&self.a_nz).chain(&self.q).chain(&self.b).all(|v| v.is_finite());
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
