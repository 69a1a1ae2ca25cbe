//! Warm starts of the dual active-set method.
//!
//! Any violated row may be the next one taken in (Goldfarb, Idnani 1983:
//! every iterate is the optimum over its active rows whichever violated row
//! enters, and a violated row no step can satisfy proves the rows have no
//! common point), so rows expected to bind can go first without the scan
//! over every row that picks the most violated one. A guess that is wrong
//! costs its drops; the optimum is the same.

use nalgebra::DMatrix;

use super::{dot, ActiveSetOutcome, DualActiveSet, FEAS_TOL};

impl DualActiveSet {
    /// As [`DualActiveSet::solve`], taking in first the rows of `guess`, in
    /// order, that the iterate violates when their turn comes (rows out of
    /// range, void or active are passed over).
    pub fn solve_warm(
        &mut self,
        p: &DMatrix<f64>,
        q: &[f64],
        a: &DMatrix<f64>,
        b: &[f64],
        rows: usize,
        guess: &[usize],
    ) -> ActiveSetOutcome {
        if !self.start(p, q) {
            return ActiveSetOutcome::Failed;
        }
        if let Err(out) = self.take_rows(a, b, rows) {
            return out;
        }
        for &g in guess {
            if g >= rows || self.is_active[g] || self.norm[g] == 0.0 {
                continue;
            }
            let s = b[g] - self.row_dot(g, &self.x, 0);
            if s < -FEAS_TOL * (1.0 + b[g].abs()) {
                if let Err(out) = self.add_row(b, g) {
                    return out;
                }
            }
        }
        self.iterate(p, q, a, b)
    }

    /// The rows active at the last iterate, in the order they entered.
    pub fn active_rows(&self) -> &[usize] {
        &self.active[..self.q]
    }

    /// Keeps the factorisation of the last iterate's active rows (call after a `Solved` solve).
    pub fn keep(&self, kept: &mut Kept) {
        let (n, q) = (self.n, self.q);
        kept.j.copy_from(&self.j);
        kept.r.copy_from(&self.r);
        kept.active.clear();
        kept.active.extend_from_slice(&self.active[..q]);
        kept.normals.clear();
        for &i in &self.active[..q] {
            kept.normals.extend_from_slice(&self.ar[i * n..(i + 1) * n]);
        }
        kept.generation = Some(self.generation);
    }

    /// As [`DualActiveSet::solve_warm`], but if P and the kept rows are those
    /// of `kept` (bit for bit: the morph at rest keeps the condensed matrices,
    /// only q and b move), the solve starts from the kept active set: its
    /// factorisation is reused, the optimum over those rows as equalities and
    /// its multipliers are two triangular solves, and rows with a negative
    /// multiplier are dropped until the point is the optimum over its rows
    /// (dual feasible); the method continues from there. Otherwise `guess`.
    #[allow(clippy::too_many_arguments)]
    pub fn solve_kept(
        &mut self,
        p: &DMatrix<f64>,
        q: &[f64],
        a: &DMatrix<f64>,
        b: &[f64],
        rows: usize,
        kept: &Kept,
        guess: &[usize],
    ) -> ActiveSetOutcome {
        let n = self.n;
        let same_rows = kept
            .active
            .iter()
            .enumerate()
            .all(|(k, &i)| i < rows && (0..n).all(|c| a[(i, c)].to_bits() == kept.normals[k * n + c].to_bits()));
        let started = self.start(p, q);
        if !same_rows || !started || kept.generation != Some(self.generation) {
            return self.solve_warm(p, q, a, b, rows, guess);
        }
        if let Err(out) = self.take_rows(a, b, rows) {
            return out;
        }
        self.j.copy_from(&kept.j);
        self.r.copy_from(&kept.r);
        self.q = kept.active.len();
        self.active[..self.q].copy_from_slice(&kept.active);
        for &i in &kept.active {
            if self.norm[i] == 0.0 {
                return self.solve_warm(p, q, a, b, rows, guess);
            }
            self.is_active[i] = true;
        }
        loop {
            self.equality_optimum(q, b);
            if self.x.iter().chain(&self.u[..self.q]).any(|v| !v.is_finite()) {
                return ActiveSetOutcome::Failed;
            }
            let negative = (0..self.q).filter(|&k| self.u[k] < 0.0).min_by(|&k, &t| self.u[k].total_cmp(&self.u[t]));
            match negative {
                Some(k) => {
                    self.iterations += 1;
                    self.drop_at(k);
                }
                None => break,
            }
        }
        self.iterate(p, q, a, b)
    }

    /// x and u of the optimum with the active rows as equalities, from
    /// `J = L^{-T} Q` and `J' N = [R; 0]` (N the normals -a_i in >= form,
    /// right-hand sides -b_i): with x = J y the cost is `1/2 |y|^2 + (J'q)' y`,
    /// so `R' y_1 = -b_A`, `y_2 = -(J'q)_2`, and `P x + q = N u` gives
    /// `R u = y_1 + (J'q)_1`.
    fn equality_optimum(&mut self, q_vec: &[f64], b: &[f64]) {
        let (n, q) = (self.n, self.q);
        let j = self.j.as_slice();
        for k in 0..n {
            self.d[k] = dot(&j[k * n..(k + 1) * n], &q_vec[..n]);
        }
        for k in 0..q {
            let s: f64 = (0..k).map(|t| self.r[(t, k)] * self.z[t]).sum();
            self.z[k] = (-b[self.active[k]] - s) / self.r[(k, k)];
        }
        for k in q..n {
            self.z[k] = -self.d[k];
        }
        self.x.fill(0.0);
        for k in 0..n {
            let (col, yk) = (&j[k * n..(k + 1) * n], self.z[k]);
            self.x.iter_mut().zip(col).for_each(|(x, j)| *x += j * yk);
        }
        for k in (0..q).rev() {
            let s: f64 = ((k + 1)..q).map(|t| self.r[(k, t)] * self.u[t]).sum();
            self.u[k] = (self.z[k] + self.d[k] - s) / self.r[(k, k)];
        }
    }
}

/// The factorisation of a solved problem's active rows ([`DualActiveSet::keep`]).
#[derive(Clone, Debug)]
pub(crate) struct Kept {
    j: DMatrix<f64>,
    r: DMatrix<f64>,
    active: Vec<usize>,
    /// The active rows' coefficients, row after row.
    normals: Vec<f64>,
    /// The factorisation of P it belongs to; None: nothing kept.
    generation: Option<u64>,
}

impl Kept {
    /// Room for n variables.
    pub fn new(n: usize) -> Self {
        Self {
            j: DMatrix::zeros(n, n),
            r: DMatrix::zeros(n, n),
            active: Vec::with_capacity(n),
            normals: Vec::with_capacity(n * n),
            generation: None,
        }
    }

    /// Forgets the kept rows (the next solve starts from its guess).
    pub fn clear(&mut self) {
        self.generation = None;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A cold and a warm solve (with right, wrong and out-of-range guesses)
    /// reach the same optimum; a right guess replaces the scans, not the
    /// iterations, and an infeasible problem is found infeasible either way.
    #[test]
    fn warm_starts_reach_the_cold_optimum() {
        // min 1/2 |z|^2 - 3 z1 - 3 z2 - z3  s.t.  z1 + z2 <= 1, z1 <= 0.2, z3 <= 5, -z1 <= 10.
        let p = DMatrix::identity(3, 3);
        let q = [-3.0, -3.0, -1.0];
        let a = DMatrix::from_row_slice(4, 3, &[1.0, 1.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, -1.0, 0.0, 0.0]);
        let b = [1.0, 0.2, 5.0, 10.0];
        let mut cold = DualActiveSet::new(3, 4);
        assert_eq!(cold.solve(&p, &q, &a, &b, 4), ActiveSetOutcome::Solved);
        let expect = cold.x().to_vec();
        assert!((expect[0] - 0.2).abs() < 1e-12 && (expect[1] - 0.8).abs() < 1e-12 && (expect[2] - 1.0).abs() < 1e-12);
        for guess in [&[1, 0][..], &[0, 1], &[2, 3, 1], &[7, 1, 1], &[]] {
            let mut warm = DualActiveSet::new(3, 4);
            assert_eq!(warm.solve_warm(&p, &q, &a, &b, 4, guess), ActiveSetOutcome::Solved, "{guess:?}");
            for (w, c) in warm.x().iter().zip(&expect) {
                assert!((w - c).abs() < 1e-12, "{guess:?}: {:?}", warm.x());
            }
            let mut rows = warm.active_rows().to_vec();
            rows.sort();
            assert_eq!(rows, [0, 1], "{guess:?}");
        }
        // Kept after the solve, started from with new b and q (the same P and rows):
        // the cold optimum, whether the kept rows stay active, must be dropped, or more enter.
        let mut kept = Kept::new(3);
        cold.keep(&mut kept);
        let mut warm = DualActiveSet::new(3, 4);
        warm.solve(&p, &q, &a, &b, 4);
        for (q2, b2) in [
            ([-3.0, -2.5, -1.0], [1.0, 0.3, 5.0, 10.0]),
            ([-0.1, -0.1, -1.0], [1.0, 0.2, 5.0, 10.0]),
            ([-3.0, -3.0, -9.0], [1.0, 0.2, 5.0, 10.0]),
            ([3.0, -3.0, -1.0], [1.0, 0.2, 5.0, -0.1]),
        ] {
            assert_eq!(cold.solve(&p, &q2, &a, &b2, 4), ActiveSetOutcome::Solved);
            assert_eq!(warm.solve_kept(&p, &q2, &a, &b2, 4, &kept, &[]), ActiveSetOutcome::Solved, "{q2:?} {b2:?}");
            for (w, c) in warm.x().iter().zip(cold.x()) {
                assert!((w - c).abs() < 1e-12, "{q2:?} {b2:?}: {:?} against {:?}", warm.x(), cold.x());
            }
            warm.keep(&mut kept);
        }
        // Another row in place of a kept one: started from the guess instead, the same optimum.
        let mut a2 = a.clone();
        a2[(1, 0)] = 2.0;
        assert_eq!(cold.solve(&p, &q, &a2, &b, 4), ActiveSetOutcome::Solved);
        assert_eq!(warm.solve_kept(&p, &q, &a2, &b, 4, &kept, &[1]), ActiveSetOutcome::Solved);
        assert!(warm.x().iter().zip(cold.x()).all(|(w, c)| (w - c).abs() < 1e-12));
        // z1 + z2 <= -1 and -z1 - z2 <= -1.
        let a = DMatrix::from_row_slice(2, 3, &[1.0, 1.0, 0.0, -1.0, -1.0, 0.0]);
        let mut warm = DualActiveSet::new(3, 2);
        assert_eq!(warm.solve_warm(&p, &q, &a, &[-1.0, -1.0], 2, &[1, 0]), ActiveSetOutcome::Infeasible);
    }
}
