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
    /// Right-hand side of a void row `0 <= b` (see [`Rows::void`](super::common::Rows::void)):
    /// 1 after Clarabel's row equilibration, so its slack is of the size of the others.
    pub void_b: Vec<f64>,
    pub iterations: u32,
    /// Row values `A z` of [`DenseQp::holds`].
    row_acc: Vec<f64>,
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
            void_b: vec![1.0; m],
            iterations: 0,
            row_acc: vec![0.0; m],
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
        self.void_b.copy_from_slice(&self.solver.data.equilibration.einv);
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
        // Through the slices: a memset, where the matrices' element iterator is not.
        self.p.as_mut_slice().fill(0.0);
        self.a.as_mut_slice().fill(0.0);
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
        let (out, iterations) = update_and_solve(&mut self.solver, &self.p_nz, &self.a_nz, &self.q, &self.b);
        self.iterations = iterations;
        out
    }

    /// The primal solution of the last solve.
    pub fn x(&self) -> &[f64] {
        &self.solver.solution.x
    }

    /// The row multipliers of the last solve (Clarabel's dual z, SI row units).
    #[cfg(test)]
    pub fn multipliers(&self) -> &[f64] {
        &self.solver.solution.z
    }

    /// Whether `z` (the first `z.len()` variables, the rest zero) satisfies
    /// every row `A z <= b` of the current fill. Void rows `0 <= 1` always hold.
    pub fn holds(&mut self, z: &[f64]) -> bool {
        self.row_acc.iter_mut().for_each(|v| *v = 0.0);
        for (j, &zj) in z.iter().enumerate().take(self.n) {
            if zj != 0.0 {
                for (acc, &a) in self.row_acc.iter_mut().zip(self.a.column(j).iter()) {
                    *acc += a * zj;
                }
            }
        }
        self.row_acc.iter().zip(&self.b).all(|(az, b)| az <= b)
    }
}

/// Entries of one sparse matrix written in a fixed sequence. The first fill
/// records (row, col) of every entry: that sequence is the structural pattern.
/// Later fills write values in the same sequence; an entry at another place
/// marks the fill as broken (the solve then fails) rather than be misplaced.
#[derive(Debug, Default)]
struct Triplets {
    rows: Vec<usize>,
    cols: Vec<usize>,
    vals: Vec<f64>,
    /// CSC index of each entry (duplicates share one and are summed).
    csc: Vec<usize>,
    next: usize,
    recording: bool,
    broken: bool,
}

impl Triplets {
    fn push(&mut self, row: usize, col: usize, v: f64) {
        if self.recording {
            self.rows.push(row);
            self.cols.push(col);
            self.vals.push(v);
        } else if self.next < self.vals.len() && self.rows[self.next] == row && self.cols[self.next] == col {
            self.vals[self.next] = v;
        } else {
            self.broken = true;
        }
        self.next += 1;
    }

    /// Builds the CSC pattern (`nrows` x `ncols`) from the recorded entries.
    fn build_csc(&mut self, nrows: usize, ncols: usize) -> CscMatrix<f64> {
        let mut order: Vec<usize> = (0..self.rows.len()).collect();
        order.sort_by_key(|&k| (self.cols[k], self.rows[k]));
        let (mut colptr, mut rowval) = (vec![0usize; ncols + 1], Vec::with_capacity(order.len()));
        self.csc = vec![0; order.len()];
        let mut last = None;
        for &k in &order {
            let key = (self.cols[k], self.rows[k]);
            if last != Some(key) {
                rowval.push(self.rows[k]);
                colptr[self.cols[k] + 1] += 1;
                last = Some(key);
            }
            self.csc[k] = rowval.len() - 1;
        }
        for c in 0..ncols {
            colptr[c + 1] += colptr[c];
        }
        let mut nz = vec![0.0; rowval.len()];
        self.scatter(&mut nz);
        CscMatrix::new(nrows, ncols, colptr, rowval, nz)
    }

    /// Sums the values into CSC order.
    fn scatter(&self, nz: &mut [f64]) {
        nz.iter_mut().for_each(|v| *v = 0.0);
        for (&k, &v) in self.csc.iter().zip(&self.vals) {
            nz[k] += v;
        }
    }
}

/// A QP `min 1/2 z'Pz + q'z  s.t.  A z = b (first m_eq rows), A z <= b (the rest)`
/// with a sparse pattern fixed by its first fill (see `Triplets`): the sparse
/// (uncondensed) MPC, whose KKT system is banded. Built once; every step
/// writes values in the recorded sequence and updates Clarabel's data in place.
pub struct SparseQp {
    pub n: usize,
    pub m_eq: usize,
    pub m: usize,
    pub q: Vec<f64>,
    pub b: Vec<f64>,
    p: Triplets,
    a: Triplets,
    p_nz: Vec<f64>,
    a_nz: Vec<f64>,
    solver: DefaultSolver<f64>,
    /// Right-hand side of a void row `0 <= b`: 1 after Clarabel's row equilibration.
    pub void_b: Vec<f64>,
    pub iterations: u32,
}

impl std::fmt::Debug for SparseQp {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SparseQp").field("n", &self.n).field("m_eq", &self.m_eq).field("m", &self.m).finish_non_exhaustive()
    }
}

impl SparseQp {
    /// Empty data of n variables, m rows of which the first m_eq are equalities;
    /// the first fill after this records the pattern, [`SparseQp::init`] builds the solver.
    pub fn new(n: usize, m_eq: usize, m: usize) -> Result<Self, ControlError> {
        Ok(Self {
            n,
            m_eq,
            m,
            q: vec![0.0; n],
            b: vec![0.0; m],
            p: Triplets { recording: true, ..Default::default() },
            a: Triplets { recording: true, ..Default::default() },
            p_nz: Vec::new(),
            a_nz: Vec::new(),
            solver: placeholder_solver()?,
            void_b: vec![1.0; m],
            iterations: 0,
        })
    }

    /// Starts a fill: q and b zeroed, entries written from the start of the sequence.
    pub fn begin(&mut self) {
        self.q.iter_mut().for_each(|v| *v = 0.0);
        self.b.iter_mut().for_each(|v| *v = 0.0);
        for t in [&mut self.p, &mut self.a] {
            t.next = 0;
            t.broken = false;
        }
    }

    /// Adds v to P(i, j), i <= j (upper triangle).
    pub fn p(&mut self, i: usize, j: usize, v: f64) {
        debug_assert!(i <= j);
        self.p.push(i, j, v);
    }

    /// Adds v to A(row, col).
    pub fn a(&mut self, row: usize, col: usize, v: f64) {
        self.a.push(row, col, v);
    }

    /// Builds the solver on the pattern and values of the first fill (Clarabel
    /// equilibrates on these once).
    pub fn init(&mut self, settings: DefaultSettings<f64>) -> Result<(), ControlError> {
        let p_csc = self.p.build_csc(self.n, self.n);
        let a_csc = self.a.build_csc(self.m, self.n);
        self.p.recording = false;
        self.a.recording = false;
        self.p_nz = p_csc.nzval.clone();
        self.a_nz = a_csc.nzval.clone();
        let cones = [SupportedConeT::ZeroConeT(self.m_eq), SupportedConeT::NonnegativeConeT(self.m - self.m_eq)];
        self.solver = DefaultSolver::new(&p_csc, &self.q, &a_csc, &self.b, &cones, settings)
            .map_err(|e| ControlError::Solver(e.to_string()))?;
        self.void_b.copy_from_slice(&self.solver.data.equilibration.einv);
        Ok(())
    }

    /// Whether the current fill wrote every entry of the pattern, in sequence.
    fn complete(&self) -> bool {
        let complete = |t: &Triplets| !t.recording && !t.broken && t.next == t.vals.len();
        complete(&self.p) && complete(&self.a)
    }

    /// Pushes the current fill into the solver and solves.
    pub fn solve(&mut self) -> QpOutcome {
        if !self.complete() {
            self.iterations = 0;
            return QpOutcome::Failed;
        }
        self.p.scatter(&mut self.p_nz);
        self.a.scatter(&mut self.a_nz);
        if !self.p_nz.iter().chain(&self.a_nz).chain(&self.q).chain(&self.b).all(|v| v.is_finite()) {
            self.iterations = 0;
            return QpOutcome::Failed;
        }
        let (out, iterations) = update_and_solve(&mut self.solver, &self.p_nz, &self.a_nz, &self.q, &self.b);
        self.iterations = iterations;
        out
    }

    /// The primal solution of the last solve.
    pub fn x(&self) -> &[f64] {
        &self.solver.solution.x
    }

    /// The row multipliers of the last solve (Clarabel's dual z, SI row units).
    #[cfg(test)]
    pub fn multipliers(&self) -> &[f64] {
        &self.solver.solution.z
    }
}

/// Overwrites the solver's data (same pattern) and solves; the outcome and iterations.
#[allow(clippy::ptr_arg)] // Clarabel's update_* take sized data (Vec, not slices)
fn update_and_solve(solver: &mut DefaultSolver<f64>, p: &Vec<f64>, a: &Vec<f64>, q: &Vec<f64>, b: &Vec<f64>) -> (QpOutcome, u32) {
    let updated =
        solver.update_P(p).and_then(|_| solver.update_A(a)).and_then(|_| solver.update_q(q)).and_then(|_| solver.update_b(b));
    if updated.is_err() {
        return (QpOutcome::Failed, 0);
    }
    solver.solve();
    let sol = &solver.solution;
    let usable = sol.x.iter().all(|v| v.is_finite());
    let out = match sol.status {
        SolverStatus::Solved if usable => QpOutcome::Solved,
        SolverStatus::AlmostSolved if usable => QpOutcome::AlmostSolved,
        _ => QpOutcome::Failed,
    };
    (out, sol.iterations)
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
