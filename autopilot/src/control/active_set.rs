//! A dense dual active-set QP solver (Goldfarb, Idnani 1983, "A numerically
//! stable dual method for solving strictly convex quadratic programs", the
//! method of quadprog) for `min 1/2 z'Pz + q'z  s.t.  A z <= b` with P
//! positive definite.
//!
//! It starts at the unconstrained optimum `-P^{-1} q` (for the regulator QPs
//! the fast path's optimum) and adds, one at a time, the row that point
//! violates most (by distance, `(a_i z - b_i) / |a_i|`), dropping a row whose
//! multiplier would turn negative. Every iterate is the optimum over the rows
//! in its active set, so the rows it visits are those the fast path's optimum
//! violates and the few they lead to: about as many iterations as rows bind.
//! The factorisation is kept as `J = L^{-T} Q` and the upper triangle `R`
//! with `J' N = [R; 0]` (N the normals of the active rows), updated by Givens
//! rotations. Buffers are sized at construction; nothing is allocated per solve.
//!
//! Rows can be added to a solved problem ([`DualActiveSet::resume`]): the
//! optimum is dual feasible for the larger row set, so the method continues
//! from it with its factorisation instead of starting again. The hard QP of a
//! controller is its slacked QP with every slack held at zero, solved so.
//! The factor of P is kept while P is unchanged (xi at rest: the same
//! prediction matrices from step to step).
//!
//! A solution is checked before it is reported: every row within
//! [`FEAS_TOL`], every multiplier non-negative, and the stationarity residual
//! `P z + q + A' u` small against the gradient's scale. Anything else
//! (P not positive definite, a non-finite number, the iteration cap) is
//! `Failed`, and the caller hands the QP to Clarabel.

use nalgebra::DMatrix;

mod warm;

pub(crate) use warm::Kept;

/// A row holds when `a_i z <= b_i + FEAS_TOL (1 + |b_i|)` (row units, SI).
pub(crate) const FEAS_TOL: f64 = 1e-9;
/// Relative stationarity residual a checked solution stays under.
const KKT_TOL: f64 = 1e-7;
/// The new row's normal lies in the span of the active ones when the part of
/// it outside that span is below this fraction of its length.
const DEPENDENT_TOL: f64 = 1e-12;

/// Outcome of one solve.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum ActiveSetOutcome {
    /// The checked optimum is in [`DualActiveSet::x`].
    Solved,
    /// A violated row that no step can satisfy: the rows have no common point.
    Infeasible,
    /// No usable answer (not positive definite, not finite, iteration cap, check failed).
    Failed,
}

#[derive(Clone, Debug)]
pub(crate) struct DualActiveSet {
    n: usize,
    m: usize,
    /// Cholesky factor of P (lower), then scratch.
    l: DMatrix<f64>,
    j: DMatrix<f64>,
    r: DMatrix<f64>,
    x: Vec<f64>,
    d: Vec<f64>,
    z: Vec<f64>,
    rv: Vec<f64>,
    /// Multipliers of the active rows, in the order of `active`.
    u: Vec<f64>,
    active: Vec<usize>,
    q: usize,
    is_active: Vec<bool>,
    /// The rows taken in, row-major (a row's products run over contiguous memory).
    ar: Vec<f64>,
    /// b - A x per row, each row's length, and the columns of its first and
    /// last nonzero (causality makes the condensed rows short: a row of step i
    /// holds the inputs before i only) but for a last one set apart by zeros
    /// (a slack variable's column after the inputs), held as (column, value).
    s: Vec<f64>,
    norm: Vec<f64>,
    span: Vec<(usize, usize)>,
    tail: Vec<(usize, f64)>,
    /// Rows that are not void (a nonzero coefficient), among the first `rows`.
    live: Vec<usize>,
    rows: usize,
    /// The upper triangle of the P whose `J = L^{-T}` is `j0`, if it is
    /// (`j` is rotated during a solve).
    p_factored: DMatrix<f64>,
    j0: DMatrix<f64>,
    factored: bool,
    /// Counts the factorisations: a kept factorisation ([`warm::Kept`]) is of this P while it is unchanged.
    generation: u64,
    grad: Vec<f64>,
    max_iter: u32,
    /// Rows added and dropped in the last solve.
    pub iterations: u32,
    /// The last `Infeasible` outcome's certificate ([`DualActiveSet::proof`]).
    proof: Vec<(usize, f64)>,
}

impl DualActiveSet {
    /// Buffers for n variables and m rows.
    pub fn new(n: usize, m: usize) -> Self {
        Self {
            n,
            m,
            l: DMatrix::zeros(n, n),
            j: DMatrix::zeros(n, n),
            r: DMatrix::zeros(n, n),
            x: vec![0.0; n],
            d: vec![0.0; n],
            z: vec![0.0; n],
            rv: vec![0.0; n],
            u: vec![0.0; n],
            active: vec![0; n],
            q: 0,
            is_active: vec![false; m],
            ar: vec![0.0; m * n],
            s: vec![0.0; m],
            norm: vec![0.0; m],
            span: vec![(0, 0); m],
            tail: vec![(0, 0.0); m],
            live: Vec::with_capacity(m),
            rows: 0,
            p_factored: DMatrix::zeros(n, n),
            j0: DMatrix::zeros(n, n),
            factored: false,
            generation: 0,
            grad: vec![0.0; n],
            // Each row enters at most a few times on these problems; the cap bounds a cycling solve.
            max_iter: (3 * (n + m)) as u32,
            iterations: 0,
            proof: Vec::with_capacity(n + 1),
        }
    }

    /// The solution of the last `Solved` solve.
    pub fn x(&self) -> &[f64] {
        &self.x
    }

    /// The Farkas certificate of the last `Infeasible` outcome (empty after
    /// any other): rows and weights y >= 0 whose combination y'A z <= y'b
    /// has y'A = 0 and y'b < 0, so no z satisfies those rows.
    pub fn proof(&self) -> &[(usize, f64)] {
        &self.proof
    }

    /// Row i as taken in (its n coefficients; i below the rows taken in).
    pub fn row(&self, i: usize) -> &[f64] {
        &self.ar[i * self.n..(i + 1) * self.n]
    }

    /// The multiplier of every row in the last solve (zero for inactive rows), into `out`.
    #[cfg(test)]
    pub fn multipliers(&self, out: &mut [f64]) {
        out.iter_mut().for_each(|v| *v = 0.0);
        for k in 0..self.q {
            out[self.active[k]] = self.u[k];
        }
    }

    /// Solves the QP whose P is read from its upper triangle (`p` is n x n or
    /// larger: the leading block is used) over the first `rows` rows of `a`
    /// (m x n or more columns, ignored) and `b`.
    #[cfg(test)]
    pub fn solve(&mut self, p: &DMatrix<f64>, q: &[f64], a: &DMatrix<f64>, b: &[f64], rows: usize) -> ActiveSetOutcome {
        self.solve_warm(p, q, a, b, rows, &[])
    }

    /// Whether the factor of `p` is usable and `q` finite; then x is the
    /// unconstrained optimum `-P^{-1} q = -J J' q` and no row is taken in.
    fn start(&mut self, p: &DMatrix<f64>, q: &[f64]) -> bool {
        self.iterations = 0;
        self.proof.clear();
        self.q = 0;
        self.rows = 0;
        self.live.clear();
        self.is_active.iter_mut().for_each(|v| *v = false);
        let n = self.n;
        if !self.factor_unless_known(p) || q[..n].iter().any(|v| !v.is_finite()) {
            return false;
        }
        for k in 0..n {
            self.d[k] = (0..n).map(|i| self.j[(i, k)] * q[i]).sum();
        }
        self.x.iter_mut().for_each(|v| *v = 0.0);
        for k in 0..n {
            let (col, dk) = (&self.j.as_slice()[k * n..(k + 1) * n], self.d[k]);
            self.x.iter_mut().zip(col).for_each(|(x, j)| *x -= j * dk);
        }
        true
    }

    /// After a `Solved` solve of the same P, q and first rows, adds rows up to
    /// `rows` (written in `a` and `b` since) and solves the larger problem from
    /// the last optimum.
    pub fn resume(&mut self, p: &DMatrix<f64>, q: &[f64], a: &DMatrix<f64>, b: &[f64], rows: usize) -> ActiveSetOutcome {
        self.extend(p, q, a, b, rows)
    }

    /// Takes rows `self.rows..rows` in and iterates to the optimum over all of them.
    fn extend(&mut self, p: &DMatrix<f64>, q: &[f64], a: &DMatrix<f64>, b: &[f64], rows: usize) -> ActiveSetOutcome {
        if let Err(out) = self.take_rows(a, b, rows) {
            return out;
        }
        self.iterate(p, q, a, b)
    }

    /// Copies rows `self.rows..rows` in.
    fn take_rows(&mut self, a: &DMatrix<f64>, b: &[f64], rows: usize) -> Result<(), ActiveSetOutcome> {
        let n = self.n;
        debug_assert!(self.rows <= rows && rows <= self.m);
        for i in self.rows..rows {
            let row = &mut self.ar[i * n..(i + 1) * n];
            for (c, v) in row.iter_mut().enumerate() {
                *v = a[(i, c)];
            }
            let norm = row.iter().map(|v| v * v).sum::<f64>().sqrt();
            if !(norm.is_finite() && b[i].is_finite()) {
                return Err(ActiveSetOutcome::Failed);
            }
            self.norm[i] = norm;
            let first = row.iter().position(|&v| v != 0.0).unwrap_or(0);
            let last = row.iter().rposition(|&v| v != 0.0).unwrap_or(0);
            let before = row[first..last].iter().rposition(|&v| v != 0.0).map(|k| first + k);
            (self.span[i], self.tail[i]) = match before {
                Some(k) if k + 1 < last => ((first, k), (last, row[last])),
                _ => ((first, last), (0, 0.0)),
            };
            if norm > 0.0 {
                self.live.push(i);
            } else if b[i] < -FEAS_TOL {
                self.proof.clear();
                self.proof.push((i, 1.0));
                return Err(ActiveSetOutcome::Infeasible);
            }
        }
        self.rows = rows;
        Ok(())
    }

    /// Adds the most violated row until none is, then checks the optimum.
    fn iterate(&mut self, p: &DMatrix<f64>, q: &[f64], a: &DMatrix<f64>, b: &[f64]) -> ActiveSetOutcome {
        loop {
            self.slacks(b);
            let Some(p_row) = self.most_violated(b) else {
                return self.check(p, q, a, b);
            };
            match self.add_row(b, p_row) {
                Ok(()) => {}
                Err(out) => return out,
            }
        }
    }

    /// [`Self::factor`] unless the last factored P had the same upper triangle
    /// (its J is then the same, bit for bit).
    fn factor_unless_known(&mut self, p: &DMatrix<f64>) -> bool {
        let n = self.n;
        let same = self.factored && (0..n).all(|c| (0..=c).all(|r| p[(r, c)].to_bits() == self.p_factored[(r, c)].to_bits()));
        if same {
            self.j.copy_from(&self.j0);
            return true;
        }
        self.factored = self.factor(p);
        self.generation += 1;
        if self.factored {
            self.j0.copy_from(&self.j);
            for c in 0..n {
                for r in 0..=c {
                    self.p_factored[(r, c)] = p[(r, c)];
                }
            }
        }
        self.factored
    }

    /// L L' = P and J = L^{-T}; false if P is not positive definite or not finite.
    fn factor(&mut self, p: &DMatrix<f64>) -> bool {
        let n = self.n;
        let l = &mut self.l;
        l.fill(0.0);
        for c in 0..n {
            for r in c..n {
                // P(r, c) from the upper triangle.
                let mut s = p[(c, r)];
                for k in 0..c {
                    s -= l[(r, k)] * l[(c, k)];
                }
                if r == c {
                    if !(s > 0.0 && s.is_finite()) {
                        return false;
                    }
                    l[(c, c)] = s.sqrt();
                } else {
                    l[(r, c)] = s / l[(c, c)];
                }
            }
        }
        // J = L^{-T}: upper triangular, column k solves L' J_k = e_k.
        self.j.fill(0.0);
        for k in 0..n {
            for i in (0..=k).rev() {
                let mut s = if i == k { 1.0 } else { 0.0 };
                for t in (i + 1)..=k {
                    s -= l[(t, i)] * self.j[(t, k)];
                }
                self.j[(i, k)] = s / l[(i, i)];
            }
        }
        true
    }

    /// s = b - A x over the live rows.
    fn slacks(&mut self, b: &[f64]) {
        for &i in &self.live {
            self.s[i] = b[i] - self.row_dot(i, &self.x, 0);
        }
    }

    /// a_i . v[at..at + n] (a vector: at 0; column k of the column-major J: at k n).
    fn row_dot(&self, i: usize, v: &[f64], at: usize) -> f64 {
        let n = self.n;
        let (first, last) = self.span[i];
        let (tc, tv) = self.tail[i];
        dot(&self.ar[i * n + first..=i * n + last], &v[at + first..=at + last]) + tv * v[at + tc]
    }

    /// The inactive live row violated by the largest distance, if any is violated.
    fn most_violated(&self, b: &[f64]) -> Option<usize> {
        let mut best = None;
        let mut worst = 0.0;
        for &i in &self.live {
            if self.is_active[i] || self.s[i] >= -FEAS_TOL * (1.0 + b[i].abs()) {
                continue;
            }
            let dist = self.s[i] / self.norm[i];
            if dist < worst {
                worst = dist;
                best = Some(i);
            }
        }
        best
    }

    /// Steps 2 of Goldfarb-Idnani for the violated row `p`: partial steps drop
    /// rows until the full step makes `p` active.
    fn add_row(&mut self, b: &[f64], p: usize) -> Result<(), ActiveSetOutcome> {
        let n = self.n;
        let mut u_plus = 0.0;
        loop {
            self.iterations += 1;
            if self.iterations > self.max_iter {
                return Err(ActiveSetOutcome::Failed);
            }
            let q = self.q;
            // Normal of the row in >= form: -a_p. d = J' n, z = J_2 d_2 (J column-major).
            for k in 0..n {
                self.d[k] = -self.row_dot(p, self.j.as_slice(), k * n);
            }
            let j = self.j.as_slice();
            self.z.fill(0.0);
            for k in q..n {
                let dk = self.d[k];
                self.z.iter_mut().zip(&j[k * n..(k + 1) * n]).for_each(|(z, j)| *z += j * dk);
            }
            for k in (0..q).rev() {
                let s: f64 = ((k + 1)..q).map(|t| self.r[(k, t)] * self.rv[t]).sum();
                self.rv[k] = (self.d[k] - s) / self.r[(k, k)];
            }
            let (mut t1, mut drop) = (f64::INFINITY, 0);
            for k in 0..q {
                if self.rv[k] > 0.0 {
                    let t = self.u[k] / self.rv[k];
                    if t < t1 {
                        t1 = t;
                        drop = k;
                    }
                }
            }
            let outside: f64 = (q..n).map(|k| self.d[k] * self.d[k]).sum();
            let whole: f64 = self.d.iter().map(|v| v * v).sum();
            let zn = -self.row_dot(p, &self.z, 0);
            let dependent = !(outside > DEPENDENT_TOL * whole && zn > 0.0);
            // The row's value in >= form, n'x - c = b_p - a_p x.
            let sp = b[p] - self.row_dot(p, &self.x, 0);
            let t2 = if dependent { f64::INFINITY } else { (-sp / zn).max(0.0) };
            if !(t1.is_finite() || t2.is_finite()) {
                // The row's normal is a combination of the active ones with no
                // positive weight, a_p = sum rv_k a_k: y = (1, -rv) >= 0 has
                // y'A = 0 and y'b = b_p - rv'b_A < 0 (p violated, the others tight).
                self.proof.clear();
                self.proof.push((p, 1.0));
                self.proof.extend((0..q).map(|k| (self.active[k], (-self.rv[k]).max(0.0))));
                return Err(ActiveSetOutcome::Infeasible);
            }
            let t = t1.min(t2);
            if t2.is_finite() {
                for i in 0..n {
                    self.x[i] += t * self.z[i];
                }
            }
            for k in 0..q {
                self.u[k] -= t * self.rv[k];
            }
            u_plus += t;
            if t2 <= t1 {
                self.push(p, u_plus);
                return Ok(());
            }
            self.drop_at(drop);
        }
    }

    /// Adds row p (its d = J' n computed for the current J) with multiplier u.
    fn push(&mut self, p: usize, u: f64) {
        let (n, q) = (self.n, self.q);
        for i in ((q + 1)..n).rev() {
            let (c, s, h) = givens(self.d[i - 1], self.d[i]);
            if s == 0.0 {
                continue;
            }
            self.d[i - 1] = h;
            self.d[i] = 0.0;
            rotate_columns(&mut self.j, i - 1, i, c, s);
        }
        for k in 0..=q {
            self.r[(k, q)] = self.d[k];
        }
        self.active[q] = p;
        self.u[q] = u;
        self.is_active[p] = true;
        self.q += 1;
    }

    /// Removes the active row at position k and restores R to triangular.
    fn drop_at(&mut self, k: usize) {
        let q = self.q;
        self.is_active[self.active[k]] = false;
        for t in k..q - 1 {
            self.active[t] = self.active[t + 1];
            self.u[t] = self.u[t + 1];
            for row in 0..q {
                self.r[(row, t)] = self.r[(row, t + 1)];
            }
        }
        for row in 0..q {
            self.r[(row, q - 1)] = 0.0;
        }
        for t in k..q - 1 {
            let (c, s, h) = givens(self.r[(t, t)], self.r[(t + 1, t)]);
            self.r[(t, t)] = h;
            self.r[(t + 1, t)] = 0.0;
            if s != 0.0 {
                for col in (t + 1)..(q - 1) {
                    let (x, y) = (self.r[(t, col)], self.r[(t + 1, col)]);
                    self.r[(t, col)] = c * x + s * y;
                    self.r[(t + 1, col)] = -s * x + c * y;
                }
                rotate_columns(&mut self.j, t, t + 1, c, s);
            }
        }
        self.q -= 1;
    }

    /// The checks of a solution (module doc).
    fn check(&mut self, p: &DMatrix<f64>, q: &[f64], a: &DMatrix<f64>, b: &[f64]) -> ActiveSetOutcome {
        let n = self.n;
        if self.x.iter().any(|v| !v.is_finite()) || self.u[..self.q].iter().any(|&u| !(u >= 0.0 && u.is_finite())) {
            return ActiveSetOutcome::Failed;
        }
        if self.live.iter().any(|&i| self.s[i] < -FEAS_TOL * (1.0 + b[i].abs())) {
            return ActiveSetOutcome::Failed;
        }
        // P x + q + A_act' u, against |P x| + |q| as the scale.
        let mut scale: f64 = 0.0;
        for r in 0..n {
            let px: f64 = (0..n).map(|c| if r <= c { p[(r, c)] } else { p[(c, r)] } * self.x[c]).sum();
            self.grad[r] = px + q[r];
            scale = scale.max(px.abs()).max(q[r].abs());
        }
        for k in 0..self.q {
            let (row, u) = (self.active[k], self.u[k]);
            for c in 0..n {
                self.grad[c] += a[(row, c)] * u;
            }
        }
        let residual = self.grad.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        if residual <= KKT_TOL * (1.0 + scale) {
            ActiveSetOutcome::Solved
        } else {
            ActiveSetOutcome::Failed
        }
    }
}

/// x . y over the shorter length, in four interleaved partial sums (one
/// running sum waits on its own additions; four keep the multiplier busy).
fn dot(x: &[f64], y: &[f64]) -> f64 {
    let len = x.len().min(y.len());
    let (x, y) = (&x[..len], &y[..len]);
    let mut acc = [0.0; 4];
    for (xs, ys) in x.chunks_exact(4).zip(y.chunks_exact(4)) {
        for ((a, x), y) in acc.iter_mut().zip(xs).zip(ys) {
            *a += x * y;
        }
    }
    let tail = len - len % 4;
    let rest: f64 = x[tail..].iter().zip(&y[tail..]).map(|(a, b)| a * b).sum();
    (acc[0] + acc[1]) + (acc[2] + acc[3]) + rest
}

/// (c, s, h) with `[c s; -s c] [x; y] = [h; 0]`.
fn givens(x: f64, y: f64) -> (f64, f64, f64) {
    if y == 0.0 {
        return (1.0, 0.0, x);
    }
    let h = x.hypot(y);
    (x / h, y / h, h)
}

/// Columns (i, i + 1) of `m` become (c m_i + s m_k, -s m_i + c m_k), k = i + 1.
fn rotate_columns(m: &mut DMatrix<f64>, i: usize, k: usize, c: f64, s: f64) {
    debug_assert_eq!(k, i + 1);
    let rows = m.nrows();
    let (left, right) = m.as_mut_slice()[i * rows..(k + 1) * rows].split_at_mut(rows);
    for (x, y) in left.iter_mut().zip(right.iter_mut()) {
        (*x, *y) = (c * *x + s * *y, -s * *x + c * *y);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Small QPs with known optima: one active row, two, a degenerate pair, none, infeasible.
    #[test]
    fn known_optima() {
        // min 1/2 |z|^2 - z1 - z2  s.t. z1 + z2 <= 1  ->  (0.5, 0.5), multiplier 0.5
        let p = DMatrix::identity(2, 2);
        let mut qp = DualActiveSet::new(2, 3);
        let a = DMatrix::from_row_slice(3, 2, &[1.0, 1.0, 1.0, 0.0, 0.0, 0.0]);
        let out = qp.solve(&p, &[-1.0, -1.0], &a, &[1.0, 5.0, 1.0], 3);
        assert_eq!(out, ActiveSetOutcome::Solved);
        assert!((qp.x()[0] - 0.5).abs() < 1e-12 && (qp.x()[1] - 0.5).abs() < 1e-12);
        let mut u = [0.0; 3];
        qp.multipliers(&mut u);
        assert!((u[0] - 0.5).abs() < 1e-12 && u[1] == 0.0);
        // Adding z1 <= 0.2: (0.2, 0.8), both rows active.
        let out = qp.solve(&p, &[-1.0, -1.0], &a, &[1.0, 0.2, 1.0], 3);
        assert_eq!(out, ActiveSetOutcome::Solved);
        assert!((qp.x()[0] - 0.2).abs() < 1e-12 && (qp.x()[1] - 0.8).abs() < 1e-12);
        // The same row twice (linearly dependent): the same optimum.
        let a2 = DMatrix::from_row_slice(3, 2, &[1.0, 1.0, 2.0, 2.0, 0.0, 0.0]);
        assert_eq!(qp.solve(&p, &[-1.0, -1.0], &a2, &[1.0, 2.0, 1.0], 3), ActiveSetOutcome::Solved);
        assert!((qp.x()[0] - 0.5).abs() < 1e-12);
        // Loose rows: the unconstrained optimum (1, 1).
        assert_eq!(qp.solve(&p, &[-1.0, -1.0], &a, &[5.0, 5.0, 1.0], 3), ActiveSetOutcome::Solved);
        assert!((qp.x()[0] - 1.0).abs() < 1e-12 && qp.iterations == 0);
        // z1 + z2 <= -1 and -z1 - z2 <= -1: no common point.
        let a3 = DMatrix::from_row_slice(3, 2, &[1.0, 1.0, -1.0, -1.0, 0.0, 0.0]);
        assert_eq!(qp.solve(&p, &[-1.0, -1.0], &a3, &[-1.0, -1.0, 1.0], 3), ActiveSetOutcome::Infeasible);
        assert_certificate(&qp, &a3, &[-1.0, -1.0, 1.0]);
        // A void row 0 <= -1.
        assert_eq!(qp.solve(&p, &[-1.0, -1.0], &a, &[5.0, 5.0, -1.0], 3), ActiveSetOutcome::Infeasible);
        assert_eq!(qp.proof(), &[(2, 1.0)]);
        assert_eq!(qp.solve(&p, &[-1.0, -1.0], &a, &[1.0, 5.0, 1.0], 3), ActiveSetOutcome::Solved);
        assert!(qp.proof().is_empty());
        // Not positive definite.
        assert_eq!(qp.solve(&DMatrix::zeros(2, 2), &[-1.0, -1.0], &a, &[1.0, 5.0, 1.0], 3), ActiveSetOutcome::Failed);
    }

    /// Rows added to a solved problem: the optimum of the larger one, and its
    /// infeasibility; a slacked QP resumed with its slack held at zero is the
    /// hard QP.
    #[test]
    fn resumed_with_more_rows() {
        let p = DMatrix::identity(2, 2);
        let mut qp = DualActiveSet::new(2, 3);
        let mut a = DMatrix::from_row_slice(3, 2, &[1.0, 1.0, 0.0, 0.0, 0.0, 0.0]);
        let mut b = [1.0, 0.0, 0.0];
        assert_eq!(qp.solve(&p, &[-1.0, -1.0], &a, &b, 1), ActiveSetOutcome::Solved);
        assert!((qp.x()[0] - 0.5).abs() < 1e-12);
        // z1 <= 0.2 added: (0.2, 0.8).
        (a[(1, 0)], b[1]) = (1.0, 0.2);
        assert_eq!(qp.resume(&p, &[-1.0, -1.0], &a, &b, 2), ActiveSetOutcome::Solved);
        assert!((qp.x()[0] - 0.2).abs() < 1e-12 && (qp.x()[1] - 0.8).abs() < 1e-12);
        // z2 >= 0.9 added: (0.1, 0.9), z1 <= 0.2 dropped on the way.
        (a[(2, 1)], b[2]) = (-1.0, -0.9);
        assert_eq!(qp.resume(&p, &[-1.0, -1.0], &a, &b, 3), ActiveSetOutcome::Solved);
        assert!((qp.x()[0] - 0.1).abs() < 1e-12 && (qp.x()[1] - 0.9).abs() < 1e-12);
        // z1 >= 0 and z2 >= 1.5 against z1 + z2 <= 1: no common point.
        (a[(1, 0)], b[1], b[2]) = (-1.0, 0.0, -1.5);
        assert_eq!(qp.solve(&p, &[-1.0, -1.0], &a, &b, 1), ActiveSetOutcome::Solved);
        assert_eq!(qp.resume(&p, &[-1.0, -1.0], &a, &b, 3), ActiveSetOutcome::Infeasible);

        // z = (v, s): min 1/2 v^2 - 3 v + s + 1/2 s^2  s.t.  v - s <= 1, -s <= 0, then s <= 0.
        // The slacked optimum is (1.5, 0.5) (v <= 1's multiplier 2 exceeds the slack's
        // weight 1); held at s = 0 it is the hard QP's v = 1.
        let q = [-3.0, 1.0];
        let a = DMatrix::from_row_slice(3, 2, &[1.0, -1.0, 0.0, -1.0, 0.0, 1.0]);
        let b = [1.0, 0.0, 0.0];
        let mut soft = DualActiveSet::new(2, 3);
        assert_eq!(soft.solve(&p, &q, &a, &b, 2), ActiveSetOutcome::Solved);
        assert!((soft.x()[0] - 1.5).abs() < 1e-12 && (soft.x()[1] - 0.5).abs() < 1e-12, "{:?}", soft.x());
        assert_eq!(soft.resume(&p, &q, &a, &b, 3), ActiveSetOutcome::Solved);
        assert!((soft.x()[0] - 1.0).abs() < 1e-12 && soft.x()[1].abs() < 1e-12, "{:?}", soft.x());
        // With v >= 2 - s too, the hard rows v <= 1 and v >= 2 have no common point.
        let a = DMatrix::from_row_slice(4, 2, &[1.0, -1.0, -1.0, -1.0, 0.0, -1.0, 0.0, 1.0]);
        let b = [1.0, -2.0, 0.0, 0.0];
        let mut soft = DualActiveSet::new(2, 4);
        assert_eq!(soft.solve(&p, &q, &a, &b, 3), ActiveSetOutcome::Solved);
        assert!(soft.x()[1] > 0.1, "{:?}", soft.x());
        assert_eq!(soft.resume(&p, &q, &a, &b, 4), ActiveSetOutcome::Infeasible);
        assert_certificate(&soft, &a, &b);
    }

    /// The proof of an `Infeasible` outcome: weights >= 0, y'A = 0, y'b < 0.
    fn assert_certificate(qp: &DualActiveSet, a: &DMatrix<f64>, b: &[f64]) {
        let proof = qp.proof();
        assert!(!proof.is_empty() && proof.iter().all(|&(_, y)| y >= 0.0), "{proof:?}");
        for c in 0..a.ncols() {
            let ya: f64 = proof.iter().map(|&(i, y)| y * a[(i, c)]).sum();
            assert!(ya.abs() < 1e-12, "{proof:?}: column {c} sums to {ya}");
        }
        let yb: f64 = proof.iter().map(|&(i, y)| y * b[i]).sum();
        assert!(yb < -1e-9, "{proof:?}: y'b = {yb}");
    }

    /// The interleaved dot product is the plain one for every length and split.
    #[test]
    fn dot_of_every_length() {
        let x: Vec<f64> = (0..11).map(|k| 1.0 + k as f64).collect();
        let y: Vec<f64> = (0..11).map(|k| 0.5 - k as f64).collect();
        for len in 0..=11 {
            let plain: f64 = x[..len].iter().zip(&y[..len]).map(|(a, b)| a * b).sum();
            assert_eq!(dot(&x[..len], &y[..len]), plain, "{len}");
        }
        assert_eq!(dot(&x[..3], &y), dot(&x[..3], &y[..3]));
    }

    /// A new P after a solve is factored anew (a kept factor would give the old optimum).
    #[test]
    fn a_changed_p_is_factored() {
        let a = DMatrix::from_row_slice(1, 2, &[1.0, 1.0]);
        let mut qp = DualActiveSet::new(2, 1);
        assert_eq!(qp.solve(&DMatrix::identity(2, 2), &[-1.0, -1.0], &a, &[5.0], 1), ActiveSetOutcome::Solved);
        assert!((qp.x()[0] - 1.0).abs() < 1e-12);
        let p2 = DMatrix::from_row_slice(2, 2, &[2.0, 0.0, 0.0, 4.0]);
        assert_eq!(qp.solve(&p2, &[-1.0, -1.0], &a, &[5.0], 1), ActiveSetOutcome::Solved);
        assert!((qp.x()[0] - 0.5).abs() < 1e-12 && (qp.x()[1] - 0.25).abs() < 1e-12, "{:?}", qp.x());
    }
}
