//! The condensed prediction of paper section 3.1, generalised to a
//! time-varying model and an optional pre-stabilising feedback:
//! `u_i = K_i dx_i + v_i`, `dx_{i+1} = (Ad_i + Bd_i K_i) dx_i + Bd_i v_i + d_i`.
//! Stacked: `X = Phi dx0 + Gamma V + c` (here `sx0 = Phi dx0 + c`, `sx = Gamma`)
//! and `U = su0 + su V`. With K = 0 this is the paper's `X = Phi x0 + Gamma U`,
//! and the cost `J = sum dx_i' Q dx_i + du_i' R du_i + dx_N' S dx_N` becomes
//! `1/2 V' H V + V' f` with `H = 2 (Gamma' Qbar Gamma + Su' Rbar Su)`.
//! All buffers are sized for the longest horizon at construction.

use nalgebra::{DMatrix, DVector};
use sim::dynamics::{InputVector, LonVector, N_LON};
use sim::linearise::MatrixA;

use super::schedule::Prediction;

#[derive(Clone, Debug)]
pub struct Condensed {
    pub len: usize,
    /// Rows 5i..5i+5: dx_i's dependence on V (i = 0..=len).
    pub sx: DMatrix<f64>,
    pub sx0: DVector<f64>,
    /// Rows 2i..2i+2: du_i's dependence on V (i = 0..len).
    pub su: DMatrix<f64>,
    pub su0: DVector<f64>,
    /// Box hull of the error reachable set of the pre-stabilised loop,
    /// t_i = sum_{j<i} |Phi_cl(i, j+1)| r_w (i = 0..=len).
    pub tube_x: Vec<LonVector>,
    /// The same for the input error K_i e_i.
    pub tube_u: Vec<sim::dynamics::InputVector>,
    /// Open-loop box radii of the paper's RMPC, r_{i+1} = |Ad_i| r_i + r_w.
    pub open_x: Vec<LonVector>,
    /// Box hull of the predicted dx_i over every input sequence in the
    /// (possibly tightened) input box, from [`Condensed::reach`] (i = 0..=len);
    /// Empty (`reach_valid` false) when the input box is.
    pub reach_lo: Vec<LonVector>,
    pub reach_hi: Vec<LonVector>,
    pub reach_valid: bool,
    acl: Vec<MatrixA>,
}

impl Condensed {
    pub fn new(n: usize) -> Self {
        Self {
            len: n,
            sx: DMatrix::zeros(N_LON * (n + 1), 2 * n),
            sx0: DVector::zeros(N_LON * (n + 1)),
            su: DMatrix::zeros(2 * n, 2 * n),
            su0: DVector::zeros(2 * n),
            tube_x: vec![LonVector::zeros(); n + 1],
            tube_u: vec![sim::dynamics::InputVector::zeros(); n + 1],
            open_x: vec![LonVector::zeros(); n + 1],
            reach_lo: vec![LonVector::zeros(); n + 1],
            reach_hi: vec![LonVector::zeros(); n + 1],
            reach_valid: false,
            acl: vec![MatrixA::zeros(); n + 1],
        }
    }

    /// Condenses the first `p.len` steps; columns beyond 2 len are left zero.
    pub fn condense(&mut self, p: &Prediction) {
        let len = p.len;
        self.len = len;
        let nv = 2 * len;
        self.sx.fill(0.0);
        self.su.fill(0.0);
        for r in 0..N_LON {
            self.sx0[r] = p.dx0[r];
        }
        for i in 0..len {
            let pt = &p.point[i];
            let k = &p.k[i];
            let acl = pt.ad + pt.bd * k;
            // du_i = K_i dx_i + v_i
            for c in 0..nv {
                for r in 0..2 {
                    let mut s = if c == 2 * i + r { 1.0 } else { 0.0 };
                    for j in 0..N_LON {
                        s += k[(r, j)] * self.sx[(N_LON * i + j, c)];
                    }
                    self.su[(2 * i + r, c)] = s;
                }
            }
            for r in 0..2 {
                let mut s = 0.0;
                for j in 0..N_LON {
                    s += k[(r, j)] * self.sx0[N_LON * i + j];
                }
                self.su0[2 * i + r] = s;
            }
            // dx_{i+1} = Acl dx_i + Bd v_i + d_i
            for c in 0..nv {
                for r in 0..N_LON {
                    let mut s = 0.0;
                    for j in 0..N_LON {
                        s += acl[(r, j)] * self.sx[(N_LON * i + j, c)];
                    }
                    if c / 2 == i {
                        s += pt.bd[(r, c % 2)];
                    }
                    self.sx[(N_LON * (i + 1) + r, c)] = s;
                }
            }
            for r in 0..N_LON {
                let mut s = p.drift[i][r];
                for j in 0..N_LON {
                    s += acl[(r, j)] * self.sx0[N_LON * i + j];
                }
                self.sx0[N_LON * (i + 1) + r] = s;
            }
        }
        self.tubes(p);
    }

    /// Error tubes of the first `p.len` steps, closed loop (tube MPC) and open
    /// loop (paper's RMPC); all that the sparse formulation needs from here.
    pub fn tubes(&mut self, p: &Prediction) {
        let len = p.len;
        self.len = len;
        for i in 0..len {
            self.acl[i] = p.point[i].ad + p.point[i].bd * p.k[i];
        }
        for t in self.tube_x.iter_mut().take(len + 1) {
            *t = LonVector::zeros();
        }
        for t in self.tube_u.iter_mut().take(len + 1) {
            *t = sim::dynamics::InputVector::zeros();
        }
        for j in 0..len {
            // Disturbance entering over step j reaches step i > j through Phi_cl(i, j+1).
            let rw = p.point[j].rw;
            let mut phi = MatrixA::identity();
            for i in (j + 1)..=len {
                self.tube_x[i] += phi.abs() * rw;
                if i < len {
                    self.tube_u[i] += (p.k[i] * phi).abs() * rw;
                    phi = self.acl[i] * phi;
                }
            }
        }
        self.open_x[0] = LonVector::zeros();
        for i in 0..len {
            self.open_x[i + 1] = p.point[i].ad.abs() * self.open_x[i] + p.point[i].rw;
        }
    }

    /// Fills `reach_lo/hi`: the exact box hull of the open-loop prediction
    /// `dx_{i+1} = Ad_i dx_i + Bd_i du_i + d_i` over every du with
    /// `lo_i + t_i <= du_i <= hi_i - t_i` (t = `tube_u` if `tighten`, else 0).
    /// The same physical prediction whatever the feedback K of the
    /// parametrisation, so a state row that these bounds already satisfy is
    /// implied by the input rows and can be left out without moving the optimum.
    pub fn reach(&mut self, p: &Prediction, tighten: bool) {
        let len = self.len;
        self.reach_valid = true;
        let mut centre = p.dx0;
        self.reach_lo[0] = centre;
        self.reach_hi[0] = centre;
        for t in self.reach_hi.iter_mut().take(len + 1).skip(1) {
            *t = LonVector::zeros(); // radii until the end of this function
        }
        for k in 0..len {
            let t = if tighten { self.tube_u[k] } else { InputVector::zeros() };
            let (lo, hi) = (p.u_lo[k] + t, p.u_hi[k] - t);
            // An empty (or NaN) box: nothing is implied, the solver reports infeasibility.
            if (0..2).any(|r| lo[r].partial_cmp(&hi[r]).is_none_or(|o| o.is_gt())) {
                self.reach_valid = false;
                return;
            }
            let (uc, rho) = (0.5 * (lo + hi), 0.5 * (hi - lo));
            let pt = &p.point[k];
            centre = pt.ad * centre + pt.bd * uc + p.drift[k];
            self.reach_lo[k + 1] = centre;
            // Input k reaches step i > k through Phi(i, k+1) Bd_k.
            let mut m = pt.bd;
            for i in (k + 1)..=len {
                self.reach_hi[i] += m.abs() * rho;
                if i < len {
                    m = p.point[i].ad * m;
                }
            }
        }
        for i in 1..=len {
            let (c, r) = (self.reach_lo[i], self.reach_hi[i]);
            self.reach_lo[i] = c - r;
            self.reach_hi[i] = c + r;
        }
    }

    /// Predicted deviation state dx_i for the decision vector v.
    pub fn state(&self, i: usize, v: &[f64]) -> LonVector {
        LonVector::from_fn(|r, _| {
            let row = N_LON * i + r;
            self.sx0[row] + (0..2 * self.len).map(|c| self.sx[(row, c)] * v[c]).sum::<f64>()
        })
    }

    /// Predicted deviation input du_i for the decision vector v.
    pub fn input(&self, i: usize, v: &[f64]) -> sim::dynamics::InputVector {
        sim::dynamics::InputVector::from_fn(|r, _| {
            let row = 2 * i + r;
            self.su0[row] + (0..2 * self.len).map(|c| self.su[(row, c)] * v[c]).sum::<f64>()
        })
    }

    /// Adds `scale` times the quadratic cost to (P, q) over the first 2 len
    /// variables: stage weights q_w, r_w (diagonal), terminal matrix `term`.
    /// P here is the full symmetric Hessian of `1/2 z' P z + q' z`.
    pub fn add_cost(
        &self,
        p_mat: &mut DMatrix<f64>,
        q_vec: &mut [f64],
        q_w: &LonVector,
        r_w: &sim::dynamics::InputVector,
        term: &MatrixA,
        scale: f64,
    ) {
        let len = self.len;
        let nv = 2 * len;
        // States 1..len (dx_0 is fixed). Only the columns up to a step's last
        // nonzero one add (by causality, the inputs before the step): the sum is the same.
        let last_nonzero = |m: &DMatrix<f64>, rows: std::ops::Range<usize>| {
            (0..nv).rev().find(|&c| rows.clone().any(|r| m[(r, c)] != 0.0)).map_or(0, |c| c + 1)
        };
        for i in 1..=len {
            let base = N_LON * i;
            let cols = last_nonzero(&self.sx, base..base + N_LON);
            for a in 0..cols {
                // w_a = W * sx[:, a] (W = Q or the terminal matrix)
                let mut wa = [0.0; N_LON];
                for (r, w) in wa.iter_mut().enumerate() {
                    *w = if i < len {
                        q_w[r] * self.sx[(base + r, a)]
                    } else {
                        (0..N_LON).map(|j| term[(r, j)] * self.sx[(base + j, a)]).sum()
                    };
                }
                for b in a..cols {
                    let s: f64 = (0..N_LON).map(|r| wa[r] * self.sx[(base + r, b)]).sum();
                    p_mat[(a, b)] += 2.0 * scale * s;
                }
                q_vec[a] += 2.0 * scale * (0..N_LON).map(|r| wa[r] * self.sx0[base + r]).sum::<f64>();
            }
        }
        // Inputs 0..len.
        for i in 0..len {
            let cols = last_nonzero(&self.su, 2 * i..2 * i + 2);
            for a in 0..cols {
                let wa = [r_w[0] * self.su[(2 * i, a)], r_w[1] * self.su[(2 * i + 1, a)]];
                if wa[0] == 0.0 && wa[1] == 0.0 {
                    continue;
                }
                for b in a..cols {
                    p_mat[(a, b)] += 2.0 * scale * (wa[0] * self.su[(2 * i, b)] + wa[1] * self.su[(2 * i + 1, b)]);
                }
                q_vec[a] += 2.0 * scale * (wa[0] * self.su0[2 * i] + wa[1] * self.su0[2 * i + 1]);
            }
        }
    }
}
