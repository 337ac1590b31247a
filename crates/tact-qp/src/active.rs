//! An exact fast path for a strictly convex level: the equality-constrained QP of a guessed active
//! set, solved in closed form and accepted only when the KKT conditions of the whole QP hold.
//!
//! The problem is the level's own Clarabel problem, read from its dense scratch:
//! minimise ½ xᵀP x + qᵀx subject to a_i x = b_i (the first `n_eq` rows) and a_i x ≤ b_i (the
//! rest). With P positive definite, x with multipliers λ (free on equalities, λ ≥ 0 on the active
//! inequalities) such that P x + q + A_Wᵀ λ = 0, A_W x = b_W and every other row a_i x ≤ b_i is the
//! unique optimum. The guess starts from the rows that were active in the same level's last solve
//! (a control cycle is 1 ms from the last one); a few primal-dual steps add the most violated row
//! or drop the most negative multiplier. Anything else (P not positive definite, dependent active
//! rows, no KKT point within the step budget) leaves the level to Clarabel.
use nalgebra::DMatrix;

use crate::dense::{cholesky, cholesky_solve};

/// Primal tolerance (row units; the rows are normalised and the box is [−1, 1]) and dual
/// tolerance (the objective is scaled to a largest diagonal of 1).
const TOL_PRIMAL: f64 = 1e-9;
const TOL_DUAL: f64 = 1e-9;
/// A row counts as active after a Clarabel solve when its slack is below this (relative).
const TOL_ACTIVE: f64 = 1e-6;

pub(crate) struct ActiveSet {
    nv: usize,
    m: usize,
    /// The guess: inequality rows active at the last optimum.
    active: Vec<bool>,
    /// A copy of the guess while a retry runs.
    saved: Vec<bool>,
    /// Cholesky factor of P.
    l: DMatrix<f64>,
    /// z = L⁻¹ q.
    z: Vec<f64>,
    /// Columns L⁻¹ a_iᵀ of the working rows.
    y: DMatrix<f64>,
    /// Gram matrix of the working rows (its factor in place).
    g: DMatrix<f64>,
    lam: Vec<f64>,
    work: Vec<usize>,
    /// The solution.
    pub x: Vec<f64>,
    tmp: Vec<f64>,
    /// Residuals and corrections of the refinement step.
    dz: Vec<f64>,
    dlam: Vec<f64>,
}

impl ActiveSet {
    pub fn new(nv: usize, m: usize) -> Self {
        Self {
            nv,
            m,
            active: vec![false; m],
            saved: vec![false; m],
            l: DMatrix::zeros(nv, nv),
            z: vec![0.0; nv],
            y: DMatrix::zeros(nv, m),
            g: DMatrix::zeros(m, m),
            lam: vec![0.0; m],
            work: vec![0; m],
            x: vec![0.0; nv],
            tmp: vec![0.0; nv],
            dz: vec![0.0; nv],
            dlam: vec![0.0; m],
        }
    }

    /// The guess: the inequality rows active at the last optimum (or record).
    pub fn guess(&self) -> &[bool] {
        &self.active
    }

    /// Forgets the guess (the next solve starts from the equality rows alone).
    pub fn clear_guess(&mut self) {
        self.active.iter_mut().for_each(|a| *a = false);
    }

    /// Marks the inequality rows (from `n_eq` on) active at `x` (after a Clarabel solve).
    pub fn record(&mut self, a: &DMatrix<f64>, b: &[f64], n_eq: usize, x: &[f64]) {
        for i in 0..self.m {
            if i < n_eq {
                self.active[i] = false;
                continue;
            }
            let mut v = 0.0;
            let mut norm = 0.0;
            for j in 0..self.nv {
                v += a[(i, j)] * x[j];
                norm += a[(i, j)].abs();
            }
            self.active[i] = norm > 0.0 && b[i] - v <= TOL_ACTIVE * (1.0 + b[i].abs());
        }
    }

    /// Tries to solve the QP (P: upper triangle used) exactly from the current guess, in at most
    /// `max_steps` working-set changes. On success `self.x` holds the optimum and the guess is
    /// updated.
    pub fn solve(
        &mut self,
        p: &DMatrix<f64>,
        q: &[f64],
        a: &DMatrix<f64>,
        b: &[f64],
        n_eq: usize,
        max_steps: usize,
    ) -> bool {
        if self.solve_from_guess(p, q, a, b, n_eq, max_steps) {
            return true;
        }
        if !self.active.iter().any(|&a| a) {
            return false;
        }
        // The last optimum's rows may have become dependent, or too many of them changed: once
        // more from the equality rows alone, keeping the guess should that fail too.
        self.saved.copy_from_slice(&self.active);
        self.clear_guess();
        if self.solve_from_guess(p, q, a, b, n_eq, max_steps) {
            return true;
        }
        self.active.copy_from_slice(&self.saved);
        false
    }

    fn solve_from_guess(
        &mut self,
        p: &DMatrix<f64>,
        q: &[f64],
        a: &DMatrix<f64>,
        b: &[f64],
        n_eq: usize,
        max_steps: usize,
    ) -> bool {
        let (nv, m) = (self.nv, self.m);
        for j in 0..nv {
            for i in 0..nv {
                self.l[(i, j)] = if i <= j { p[(i, j)] } else { p[(j, i)] };
            }
        }
        if !cholesky(&mut self.l, nv) {
            return false;
        }
        // z = L⁻¹ q.
        for i in 0..nv {
            let mut s = q[i];
            for k in 0..i {
                s -= self.l[(i, k)] * self.z[k];
            }
            self.z[i] = s / self.l[(i, i)];
        }
        let row_is_zero = |i: usize| (0..nv).all(|j| a[(i, j)] == 0.0);
        // Working set: every non-zero equality row, the guessed inequality rows.
        let mut k = 0;
        for i in 0..m {
            if (i < n_eq && !row_is_zero(i)) || (i >= n_eq && self.active[i]) {
                self.work[k] = i;
                k += 1;
            }
        }
        for _step in 0..=max_steps {
            // Y = L⁻¹ A_Wᵀ, G = YᵀY, λ = G⁻¹(−Yᵀz − b_W), x = −L⁻ᵀ(z + Yλ).
            for c in 0..k {
                let r = self.work[c];
                for i in 0..nv {
                    let mut s = a[(r, i)];
                    for t in 0..i {
                        s -= self.l[(i, t)] * self.y[(t, c)];
                    }
                    self.y[(i, c)] = s / self.l[(i, i)];
                }
            }
            for c in 0..k {
                for d in 0..=c {
                    let mut s = 0.0;
                    for i in 0..nv {
                        s += self.y[(i, c)] * self.y[(i, d)];
                    }
                    self.g[(c, d)] = s;
                    self.g[(d, c)] = s;
                }
                let mut s = -b[self.work[c]];
                for i in 0..nv {
                    s -= self.y[(i, c)] * self.z[i];
                }
                self.lam[c] = s;
            }
            if k > 0 {
                if !cholesky(&mut self.g, k) {
                    return false;
                }
                cholesky_solve(&self.g, k, &mut self.lam[..k]);
            }
            for i in 0..nv {
                let mut s = self.z[i];
                for c in 0..k {
                    s += self.y[(i, c)] * self.lam[c];
                }
                self.tmp[i] = s;
            }
            // x = −L⁻ᵀ tmp.
            for i in (0..nv).rev() {
                let mut s = self.tmp[i];
                for t in (i + 1)..nv {
                    s -= self.l[(t, i)] * self.x[t];
                }
                self.x[i] = s / self.l[(i, i)];
            }
            self.x.iter_mut().for_each(|v| *v = -*v);
            if !self.x.iter().all(|v| v.is_finite()) {
                return false;
            }
            // The working rows must hold: nearly dependent rows pass the factorisation with a
            // tiny pivot and give a point that does not meet them. One step of iterative
            // refinement with the same factors first recovers what round-off lost on a
            // merely ill-conditioned set (only then, so a point that passed is unchanged).
            if !self.working_rows_hold(a, b, k) {
                self.refine(p, q, a, b, k);
                if !self.x.iter().all(|v| v.is_finite()) || !self.working_rows_hold(a, b, k) {
                    return false;
                }
            }
            // Dual check on the working inequalities.
            let (mut worst_c, mut worst_l) = (usize::MAX, -TOL_DUAL);
            for c in 0..k {
                if self.work[c] >= n_eq && self.lam[c] < worst_l {
                    worst_l = self.lam[c];
                    worst_c = c;
                }
            }
            if worst_c != usize::MAX {
                self.work.copy_within(worst_c + 1..k, worst_c);
                k -= 1;
                continue;
            }
            // Primal check on the other inequalities.
            let (mut worst_r, mut worst_v) = (usize::MAX, 0.0);
            for i in n_eq..m {
                if self.work[..k].contains(&i) {
                    continue;
                }
                let mut v = -b[i];
                for j in 0..nv {
                    v += a[(i, j)] * self.x[j];
                }
                let v = v / (1.0 + b[i].abs());
                if v > TOL_PRIMAL && v > worst_v {
                    worst_v = v;
                    worst_r = i;
                }
            }
            if worst_r == usize::MAX {
                // KKT: the optimum.
                self.active.iter_mut().for_each(|a| *a = false);
                for c in 0..k {
                    self.active[self.work[c]] = self.work[c] >= n_eq;
                }
                return true;
            }
            if k == m {
                return false;
            }
            if k >= nv {
                // The working rows fix x, so the new row is a combination Σ cᵢ aᵢ of them (in
                // the metric of P: c = G⁻¹ Yᵀ L⁻¹ a_newᵀ); it takes the place of the inequality
                // row with the smallest ratio λᵢ/cᵢ over cᵢ > 0 (a dual ratio test, which keeps
                // the rows independent; the result is checked like any other guess).
                for i in 0..nv {
                    let mut s = a[(worst_r, i)];
                    for t in 0..i {
                        s -= self.l[(i, t)] * self.dz[t];
                    }
                    self.dz[i] = s / self.l[(i, i)];
                }
                let mut cmax: f64 = 0.0;
                for c in 0..k {
                    let mut s = 0.0;
                    for i in 0..nv {
                        s += self.y[(i, c)] * self.dz[i];
                    }
                    self.dlam[c] = s;
                }
                cholesky_solve(&self.g, k, &mut self.dlam[..k]);
                for c in 0..k {
                    cmax = cmax.max(self.dlam[c].abs());
                }
                let mut drop = usize::MAX;
                let mut best = f64::INFINITY;
                for c in 0..k {
                    let coef = self.dlam[c];
                    if self.work[c] >= n_eq && coef > 1e-12 * cmax {
                        let ratio = self.lam[c].max(0.0) / coef;
                        if ratio < best {
                            best = ratio;
                            drop = c;
                        }
                    }
                }
                if drop == usize::MAX {
                    return false;
                }
                self.work[drop] = worst_r;
                continue;
            }
            self.work[k] = worst_r;
            k += 1;
        }
        false
    }

    /// Whether the `k` working rows hold at `self.x` to [`TOL_PRIMAL`].
    fn working_rows_hold(&self, a: &DMatrix<f64>, b: &[f64], k: usize) -> bool {
        (0..k).all(|c| {
            let r = self.work[c];
            let mut v = -b[r];
            for j in 0..self.nv {
                v += a[(r, j)] * self.x[j];
            }
            v.abs() <= TOL_PRIMAL * (1.0 + b[r].abs())
        })
    }

    /// One step of iterative refinement of (x, λ) on the working set, with the factors of the
    /// last solve: the KKT residuals r₁ = P x + q + A_Wᵀλ and r₂ = A_W x − b_W, and the
    /// correction of [P A_Wᵀ; A_W 0](dx, dλ) = −(r₁, r₂) by the same elimination as the solve.
    fn refine(&mut self, p: &DMatrix<f64>, q: &[f64], a: &DMatrix<f64>, b: &[f64], k: usize) {
        let nv = self.nv;
        for j in 0..nv {
            let mut r = q[j];
            for i in 0..nv {
                r += p[(i.min(j), i.max(j))] * self.x[i];
            }
            for c in 0..k {
                r += a[(self.work[c], j)] * self.lam[c];
            }
            self.tmp[j] = r;
        }
        // dz = L⁻¹ r₁.
        for i in 0..nv {
            let mut s = self.tmp[i];
            for t in 0..i {
                s -= self.l[(i, t)] * self.dz[t];
            }
            self.dz[i] = s / self.l[(i, i)];
        }
        // dλ = G⁻¹(r₂ − Yᵀ dz).
        for c in 0..k {
            let r = self.work[c];
            let mut s = -b[r];
            for j in 0..nv {
                s += a[(r, j)] * self.x[j];
            }
            for i in 0..nv {
                s -= self.y[(i, c)] * self.dz[i];
            }
            self.dlam[c] = s;
        }
        if k > 0 {
            cholesky_solve(&self.g, k, &mut self.dlam[..k]);
        }
        // dx = −L⁻ᵀ(dz + Y dλ).
        for i in 0..nv {
            let mut s = self.dz[i];
            for c in 0..k {
                s += self.y[(i, c)] * self.dlam[c];
            }
            self.tmp[i] = s;
        }
        for i in (0..nv).rev() {
            let mut s = self.tmp[i];
            for t in (i + 1)..nv {
                s -= self.l[(t, i)] * self.dz[t];
            }
            self.dz[i] = s / self.l[(i, i)];
        }
        for i in 0..nv {
            self.x[i] -= self.dz[i];
        }
        for c in 0..k {
            self.lam[c] += self.dlam[c];
        }
    }
}
