//! An exact fast path for a strictly convex level: the equality-constrained QP of a guessed active
//! set, solved in closed form and accepted only when the KKT conditions of the whole QP hold.
//!
//! The problem is the level's own Clarabel problem, read from its dense scratch:
//! minimise ½ xᵀP x + qᵀx subject to a_i x = b_i (the first `n_eq` rows) and a_i x ≤ b_i (the
//! rest). With P positive definite, x with multipliers λ (free on equalities, λ ≥ 0 on the active
//! inequalities) such that P x + q + A_Wᵀ λ = 0, A_W x = b_W and every other row a_i x ≤ b_i is the
//! unique optimum. The guess starts from the rows that were active in the same level's last solve
//! (a control cycle is 1 ms from the last one); primal-dual steps add the most violated row or
//! drop the most negative multiplier. A violated row that depends on the working rows (a row pair
//! tight on both sides, more rows than the variables they involve) takes the place of the working
//! row a dual ratio test picks, as in Goldfarb-Idnani; a guessed row that has become dependent is
//! left out of the guess. The factors (Cholesky of P, and of the working rows' Gram matrix in the
//! metric of P) are updated by one row per step, not recomputed. Anything else (P not positive
//! definite, dependent equality rows, no KKT point within the step budget) leaves the level to
//! Clarabel.
use nalgebra::DMatrix;

use crate::dense::{cholesky, diagonal_cholesky};

/// A QP's data as the exact solvers read them: minimise ½ xᵀP x + qᵀx (P: upper triangle used)
/// subject to a_i x = b_i for the first `n_eq` rows of A and a_i x ≤ b_i for the others.
#[derive(Clone, Copy)]
pub(crate) struct QpData<'a> {
    pub p: &'a DMatrix<f64>,
    pub q: &'a [f64],
    pub a: &'a DMatrix<f64>,
    pub b: &'a [f64],
    pub n_eq: usize,
}

impl<'a> QpData<'a> {
    pub fn new(
        p: &'a DMatrix<f64>,
        q: &'a [f64],
        a: &'a DMatrix<f64>,
        b: &'a [f64],
        n_eq: usize,
    ) -> Self {
        Self { p, q, a, b, n_eq }
    }
}

/// Primal tolerance (row units; the rows are normalised and the box is [−1, 1]) and dual
/// tolerance (the objective is scaled to a largest diagonal of 1).
const TOL_PRIMAL: f64 = 1e-9;
const TOL_DUAL: f64 = 1e-9;
/// A row counts as active after a Clarabel solve when its slack is below this (relative).
const TOL_ACTIVE: f64 = 1e-6;
/// A row is dependent on the working rows when the part of L⁻¹aᵀ outside their span has a
/// squared norm below this fraction of its own (sine of the angle ≤ 1e-6): the Gram matrix's
/// pivot would be too small to give a point that meets the rows (see `working_rows_hold`).
const TOL_DEPENDENT: f64 = 1e-12;

/// What adding a row to the working set did.
#[derive(PartialEq)]
enum Added {
    Yes,
    /// The row is a combination of the working rows; `dlam[..k]` holds R⁻¹ Yᵀ L⁻¹ aᵀ.
    Dependent,
}

pub(crate) struct ActiveSet {
    nv: usize,
    m: usize,
    /// The guess: inequality rows active at the last optimum.
    active: Vec<bool>,
    /// A copy of the guess while a retry runs.
    saved: Vec<bool>,
    /// Cholesky factor of P, and whether P is diagonal (level 1 and the projections: the
    /// triangular solves are then scalings).
    l: DMatrix<f64>,
    diagonal: bool,
    /// 1/L_ii and 1/R_ii (multiplications on the triangular solves' dependency chains).
    l_inv: Vec<f64>,
    r_inv: Vec<f64>,
    /// 1/(1 + |b_i|): the rows' relative scale in the primal check.
    row_scale: Vec<f64>,
    /// The column of a row's only non-zero entry (box sides, sign rows), else usize::MAX.
    row_single: Vec<usize>,
    /// Aᵀ (column i: row i), so that the rows' dot products read contiguous memory.
    at: DMatrix<f64>,
    /// z = L⁻¹ q.
    z: Vec<f64>,
    /// Columns L⁻¹ a_iᵀ of the working rows (at most nv: they are kept independent).
    y: DMatrix<f64>,
    /// y_cᵀ z per working row.
    yz: Vec<f64>,
    /// Lower Cholesky factor R of the working rows' Gram matrix YᵀY.
    r: DMatrix<f64>,
    lam: Vec<f64>,
    /// The working rows, and which rows are in it.
    work: Vec<usize>,
    in_work: Vec<bool>,
    k: usize,
    /// The last attempt proved the QP infeasible.
    infeasible: bool,
    /// The solution.
    pub x: Vec<f64>,
    tmp: Vec<f64>,
    /// Residuals and corrections of the refinement step; the new row's column.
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
            diagonal: false,
            l_inv: vec![0.0; nv],
            r_inv: vec![0.0; nv],
            row_scale: vec![0.0; m],
            row_single: vec![usize::MAX; m],
            at: DMatrix::zeros(nv, m),
            z: vec![0.0; nv],
            y: DMatrix::zeros(nv, nv),
            yz: vec![0.0; nv],
            r: DMatrix::zeros(nv, nv),
            lam: vec![0.0; nv],
            work: vec![0; nv],
            in_work: vec![false; m],
            k: 0,
            infeasible: false,
            x: vec![0.0; nv],
            tmp: vec![0.0; nv],
            dz: vec![0.0; nv],
            dlam: vec![0.0; nv],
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

    /// Adds inequality row `row` to the guess.
    pub fn add_to_guess(&mut self, row: usize) {
        self.active[row] = true;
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
    pub fn solve(&mut self, qp: QpData, max_steps: usize) -> bool {
        if self.solve_from_guess(qp, max_steps) {
            return true;
        }
        if self.infeasible || !self.active.iter().any(|&a| a) {
            return false;
        }
        // Too many of the last optimum's rows may have changed: once more from the equality rows
        // alone, keeping the guess should that fail too.
        self.saved.copy_from_slice(&self.active);
        self.clear_guess();
        if self.solve_from_guess(qp, max_steps) {
            return true;
        }
        self.active.copy_from_slice(&self.saved);
        false
    }

    fn solve_from_guess(&mut self, qp: QpData, max_steps: usize) -> bool {
        let QpData { p, q, a, b, n_eq } = qp;
        let (nv, m) = (self.nv, self.m);
        self.infeasible = false;
        self.diagonal = true;
        for j in 0..nv {
            for i in 0..nv {
                let v = if i <= j { p[(i, j)] } else { p[(j, i)] };
                self.l[(i, j)] = v;
                self.diagonal &= i == j || v == 0.0;
            }
        }
        // Level 1 and the projections have a diagonal P.
        let factored = if self.diagonal {
            diagonal_cholesky(&mut self.l, nv)
        } else {
            cholesky(&mut self.l, nv)
        };
        if !factored {
            return false;
        }
        for i in 0..nv {
            self.l_inv[i] = 1.0 / self.l[(i, i)];
        }
        for i in 0..m {
            let mut single = usize::MAX;
            let mut count = 0;
            for j in 0..nv {
                let v = a[(i, j)];
                self.at[(j, i)] = v;
                if v != 0.0 {
                    single = j;
                    count += 1;
                }
            }
            self.row_single[i] = if count == 1 { single } else { usize::MAX };
            self.row_scale[i] = 1.0 / (1.0 + b[i].abs());
        }
        forward_solve(&self.l, &self.l_inv, self.diagonal, q, &mut self.z);

        // Working set: every non-zero equality row (they must be independent), the guessed
        // inequality rows that still are (a zero row, e.g. a limit disabled since, is vacuous).
        self.k = 0;
        self.in_work.iter_mut().for_each(|w| *w = false);
        for i in 0..m {
            let guessed = if i < n_eq { true } else { self.active[i] };
            let zero = self.at.column(i).iter().all(|&v| v == 0.0);
            if guessed && !zero && self.add(i) == Added::Dependent && i < n_eq {
                return false;
            }
        }
        for _ in 0..=max_steps {
            let k = self.k;
            // λ = G⁻¹(−Yᵀz − b_W), x = −L⁻ᵀ(z + Yλ).
            for c in 0..k {
                self.lam[c] = -self.yz[c] - b[self.work[c]];
            }
            gram_solve(&self.r, &self.r_inv[..k], &mut self.lam[..k]);
            self.tmp.copy_from_slice(&self.z);
            for c in 0..k {
                axpy(self.lam[c], self.y.column(c).as_slice(), &mut self.tmp);
            }
            lower_transpose_solve(&self.l, &self.l_inv, self.diagonal, &self.tmp, &mut self.x);
            self.x.iter_mut().for_each(|v| *v = -*v);
            if !self.x.iter().all(|v| v.is_finite()) {
                return false;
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
                self.remove(worst_c);
                continue;
            }
            // Primal check on the other inequalities.
            let (mut worst_r, mut worst_v) = (usize::MAX, 0.0);
            for i in n_eq..m {
                if self.in_work[i] {
                    continue;
                }
                let j = self.row_single[i];
                let ax = if j == usize::MAX {
                    dot(self.at.column(i).as_slice(), &self.x)
                } else {
                    self.at[(j, i)] * self.x[j]
                };
                let v = (ax - b[i]) * self.row_scale[i];
                if v > TOL_PRIMAL && v > worst_v {
                    worst_v = v;
                    worst_r = i;
                }
            }
            if worst_r == usize::MAX {
                // The working rows must hold too (checked here only: on the way they only steer
                // the path): nearly dependent rows give a point that does not meet them. One
                // step of iterative refinement with the same factors first recovers what
                // round-off lost on a merely ill-conditioned set (only then, so a point that
                // passed is unchanged); the refined point must pass every check again.
                if !self.working_rows_hold(b) {
                    self.refine(p, q, b);
                    if !self.x.iter().all(|v| v.is_finite()) || !self.working_rows_hold(b) {
                        return false;
                    }
                    if !self.refined_point_holds(b, n_eq) {
                        return false;
                    }
                }
                // KKT: the optimum.
                self.active.iter_mut().for_each(|a| *a = false);
                for c in 0..k {
                    self.active[self.work[c]] = self.work[c] >= n_eq;
                }
                return true;
            }
            if self.add(worst_r) == Added::Yes {
                continue;
            }
            // The new row is a combination Σ cᵢ aᵢ of the working rows (in the metric of P:
            // c = G⁻¹ Yᵀ L⁻¹ a_newᵀ), so with all of them it would fix a point off its bound; it
            // takes the place of the inequality row with the smallest ratio λᵢ/cᵢ over cᵢ > 0 (a
            // dual ratio test, which keeps the rows independent; the result is checked like any
            // other guess). No such row (cᵢ ≤ 0 on every inequality): every x that meets the
            // rows has a_new x = Σ cᵢ aᵢ x ≥ Σ cᵢ bᵢ = a_new x_W > b_new, so the QP is infeasible
            // and no other start can do better.
            lower_transpose_solve(&self.r, &self.r_inv[..k], false, &self.dlam, &mut self.tmp);
            let cmax = self.tmp[..k].iter().fold(0.0f64, |m, c| m.max(c.abs()));
            let mut drop = usize::MAX;
            let mut best = f64::INFINITY;
            for c in 0..k {
                let coef = self.tmp[c];
                if self.work[c] >= n_eq && coef > 1e-12 * cmax {
                    let ratio = self.lam[c].max(0.0) / coef;
                    if ratio < best {
                        best = ratio;
                        drop = c;
                    }
                }
            }
            if drop == usize::MAX {
                self.infeasible = true;
                return false;
            }
            self.remove(drop);
            if self.add(worst_r) == Added::Dependent {
                return false;
            }
        }
        false
    }

    /// Appends row `row` to the working set, updating Y, Yᵀz and R by one column, unless it
    /// depends on the working rows (then `dlam[..k]` = R⁻¹ Yᵀ L⁻¹ aᵀ).
    fn add(&mut self, row: usize) -> Added {
        let (nv, k) = (self.nv, self.k);
        // dz = L⁻¹ aᵀ.
        let row_t = self.at.column(row);
        forward_solve(
            &self.l,
            &self.l_inv,
            self.diagonal,
            row_t.as_slice(),
            &mut self.dz,
        );
        let norm2 = dot(&self.dz, &self.dz);
        // l = R⁻¹ Yᵀ dz, the new row of R; its diagonal d² = ‖dz‖² − ‖l‖².
        let mut d2 = norm2;
        for c in 0..k {
            let mut s = dot(self.y.column(c).as_slice(), &self.dz);
            for t in 0..c {
                s -= self.r[(c, t)] * self.dlam[t];
            }
            let v = s * self.r_inv[c];
            self.dlam[c] = v;
            d2 -= v * v;
        }
        if k == nv || !(d2 > TOL_DEPENDENT * norm2) {
            return Added::Dependent;
        }
        let mut yz = 0.0;
        for i in 0..nv {
            self.y[(i, k)] = self.dz[i];
            yz += self.dz[i] * self.z[i];
        }
        for c in 0..k {
            self.r[(k, c)] = self.dlam[c];
            self.r[(c, k)] = 0.0;
        }
        self.r[(k, k)] = d2.sqrt();
        self.r_inv[k] = 1.0 / self.r[(k, k)];
        self.yz[k] = yz;
        self.work[k] = row;
        self.in_work[row] = true;
        self.k = k + 1;
        Added::Yes
    }

    /// Removes working row `c`: the rows of R below it take the removed column by a rank-one
    /// update of their trailing block (R₃₃R₃₃ᵀ + r₃₂r₃₂ᵀ, stable: an update, not a downdate).
    fn remove(&mut self, c: usize) {
        let (nv, k) = (self.nv, self.k);
        let r = &mut self.r;
        // v = r₃₂, held in dz (free here).
        for i in (c + 1)..k {
            self.dz[i] = r[(i, c)];
        }
        for j in (c + 1)..k {
            let (rjj, vj) = (r[(j, j)], self.dz[j]);
            let h = rjj.hypot(vj);
            let (cs, sn) = (h / rjj, vj / rjj);
            r[(j, j)] = h;
            for i in (j + 1)..k {
                let rij = (r[(i, j)] + sn * self.dz[i]) / cs;
                self.dz[i] = cs * self.dz[i] - sn * rij;
                r[(i, j)] = rij;
            }
        }
        // Close the gap: row and column c out of R, column c out of Y.
        for i in c..(k - 1) {
            for j in 0..c {
                r[(i, j)] = r[(i + 1, j)];
            }
            for j in c..=i {
                r[(i, j)] = r[(i + 1, j + 1)];
            }
        }
        for j in 0..k {
            r[(k - 1, j)] = 0.0;
            r[(j, k - 1)] = 0.0;
        }
        for cc in c..(k - 1) {
            for i in 0..nv {
                self.y[(i, cc)] = self.y[(i, cc + 1)];
            }
            self.yz[cc] = self.yz[cc + 1];
        }
        for i in c..(k - 1) {
            self.r_inv[i] = 1.0 / self.r[(i, i)];
        }
        self.in_work[self.work[c]] = false;
        self.work.copy_within(c + 1..k, c);
        self.k = k - 1;
    }

    /// After a refinement: the multipliers of the working inequalities still ≥ −[`TOL_DUAL`] and
    /// every other inequality still met.
    fn refined_point_holds(&self, b: &[f64], n_eq: usize) -> bool {
        let k = self.k;
        let dual = (0..k).all(|c| self.work[c] < n_eq || self.lam[c] >= -TOL_DUAL);
        dual && (n_eq..self.m).all(|i| {
            self.in_work[i]
                || (dot(self.at.column(i).as_slice(), &self.x) - b[i]) * self.row_scale[i]
                    <= TOL_PRIMAL
        })
    }

    /// Whether the working rows hold at `self.x` to [`TOL_PRIMAL`].
    fn working_rows_hold(&self, b: &[f64]) -> bool {
        (0..self.k).all(|c| {
            let r = self.work[c];
            let v = dot(self.at.column(r).as_slice(), &self.x) - b[r];
            v.abs() <= TOL_PRIMAL * (1.0 + b[r].abs())
        })
    }

    /// One step of iterative refinement of (x, λ) on the working set, with the factors of the
    /// last solve: the KKT residuals r₁ = P x + q + A_Wᵀλ and r₂ = A_W x − b_W, and the
    /// correction of [P A_Wᵀ; A_W 0](dx, dλ) = −(r₁, r₂) by the same elimination as the solve.
    fn refine(&mut self, p: &DMatrix<f64>, q: &[f64], b: &[f64]) {
        let (nv, k) = (self.nv, self.k);
        for j in 0..nv {
            let mut r = q[j];
            for i in 0..nv {
                r += p[(i.min(j), i.max(j))] * self.x[i];
            }
            for c in 0..k {
                r += self.at[(j, self.work[c])] * self.lam[c];
            }
            self.tmp[j] = r;
        }
        // dz = L⁻¹ r₁.
        forward_solve(&self.l, &self.l_inv, self.diagonal, &self.tmp, &mut self.dz);
        // dλ = G⁻¹(r₂ − Yᵀ dz).
        for c in 0..k {
            let r = self.work[c];
            let s = dot(self.at.column(r).as_slice(), &self.x) - b[r];
            self.dlam[c] = s - dot(self.y.column(c).as_slice(), &self.dz);
        }
        gram_solve(&self.r, &self.r_inv[..k], &mut self.dlam[..k]);
        // dx = −L⁻ᵀ(dz + Y dλ).
        self.tmp.copy_from_slice(&self.dz);
        for c in 0..k {
            axpy(self.dlam[c], self.y.column(c).as_slice(), &mut self.tmp);
        }
        lower_transpose_solve(&self.l, &self.l_inv, self.diagonal, &self.tmp, &mut self.dz);
        for i in 0..nv {
            self.x[i] -= self.dz[i];
        }
        for c in 0..k {
            self.lam[c] += self.dlam[c];
        }
    }
}

/// v += α u.
fn axpy(alpha: f64, u: &[f64], v: &mut [f64]) {
    for (v, u) in v.iter_mut().zip(u) {
        *v += alpha * u;
    }
}

fn dot(u: &[f64], v: &[f64]) -> f64 {
    u.iter().zip(v).map(|(a, b)| a * b).sum()
}

/// out = L⁻¹ v for a lower triangular L with inverse diagonal `inv` (its size; only the diagonal
/// when `diagonal`).
fn forward_solve(l: &DMatrix<f64>, inv: &[f64], diagonal: bool, v: &[f64], out: &mut [f64]) {
    let n = inv.len();
    out[..n].copy_from_slice(&v[..n]);
    forward_in_place(l, inv, diagonal, &mut out[..n]);
}

/// out = L⁻ᵀ v for a lower triangular L with inverse diagonal `inv` (its size; only the
/// diagonal when `diagonal`).
fn lower_transpose_solve(
    l: &DMatrix<f64>,
    inv: &[f64],
    diagonal: bool,
    v: &[f64],
    out: &mut [f64],
) {
    let n = inv.len();
    out[..n].copy_from_slice(&v[..n]);
    transpose_in_place(l, inv, diagonal, &mut out[..n]);
}

/// Solves R Rᵀ x = v in place for a lower triangular R with inverse diagonal `inv` (its size).
fn gram_solve(r: &DMatrix<f64>, inv: &[f64], v: &mut [f64]) {
    forward_in_place(r, inv, false, v);
    transpose_in_place(r, inv, false, v);
}

/// v ← L⁻¹ v, by columns (the storage order).
fn forward_in_place(l: &DMatrix<f64>, inv: &[f64], diagonal: bool, v: &mut [f64]) {
    let n = inv.len();
    for i in 0..n {
        let vi = v[i] * inv[i];
        v[i] = vi;
        if !diagonal {
            let col = l.column(i);
            for (vt, &lt) in v[i + 1..n].iter_mut().zip(&col.as_slice()[i + 1..n]) {
                *vt -= lt * vi;
            }
        }
    }
}

/// v ← L⁻ᵀ v.
fn transpose_in_place(l: &DMatrix<f64>, inv: &[f64], diagonal: bool, v: &mut [f64]) {
    let n = inv.len();
    for i in (0..n).rev() {
        let mut s = v[i];
        if !diagonal {
            let col = l.column(i);
            s -= dot(&col.as_slice()[i + 1..n], &v[i + 1..n]);
        }
        v[i] = s * inv[i];
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// min ½‖x − (1, 1, 0)‖² s.t. x₁ ≤ 0, x₂ ≤ 0, x₁ + x₂ ≤ −1: the optimum (−½, −½, 0) with
    /// λ₃ = 3/2 on the third row alone.
    fn dependent_rows() -> (DMatrix<f64>, Vec<f64>, DMatrix<f64>, Vec<f64>) {
        let p = DMatrix::identity(3, 3);
        let q = vec![-1.0, -1.0, 0.0];
        let mut a = DMatrix::zeros(3, 3);
        a[(0, 0)] = 1.0;
        a[(1, 1)] = 1.0;
        a[(2, 0)] = 1.0;
        a[(2, 1)] = 1.0;
        (p, q, a, vec![0.0, 0.0, -1.0])
    }

    /// From the guess {x₁ ≤ 0, x₂ ≤ 0} the violated third row is their sum while two rows of
    /// three variables are working (a Gram matrix of the three would be singular): it replaces
    /// one of them (dual ratio test), and the other's multiplier then turns negative.
    #[test]
    fn a_violated_row_dependent_on_the_working_rows_replaces_one() {
        let (p, q, a, b) = dependent_rows();
        let mut s = ActiveSet::new(3, 3);
        s.add_to_guess(0);
        s.add_to_guess(1);
        // Replace, drop, done: three passes (two working-set changes), from the guess itself.
        assert!(s.solve_from_guess(QpData::new(&p, &q, &a, &b, 0), 2));
        let expected = [-0.5, -0.5, 0.0];
        for (x, e) in s.x.iter().zip(expected) {
            assert!((x - e).abs() < 1e-14, "{:?}", s.x);
        }
        assert_eq!(s.guess(), &[false, false, true]);
        assert!((s.lam[0] - 1.5).abs() < 1e-14);
    }

    /// A row pair tight on both sides (x₁ ≤ 1, −x₁ ≤ −1 + 1e-12, both active at the last
    /// optimum): the second guessed row depends on the first and is left out, so the guess
    /// itself gives the optimum (2, 1) of min ½‖x − (3, 1)‖² with no working-set change.
    #[test]
    fn a_pair_tight_on_both_sides_in_the_guess_is_kept_once() {
        let p = DMatrix::identity(2, 2);
        let q = vec![-3.0, -1.0];
        let mut a = DMatrix::zeros(3, 2);
        a[(0, 0)] = 1.0;
        a[(1, 0)] = -1.0;
        // x₁ + x₂ ≤ 3 closes the set; with x₁ = 1 it holds (x₂ = 1).
        a[(2, 0)] = 1.0;
        a[(2, 1)] = 1.0;
        let b = vec![1.0, -1.0 + 1e-12, 3.0];
        let mut s = ActiveSet::new(2, 3);
        s.record(&a, &b, 0, &[1.0, 1.0]);
        assert_eq!(s.guess(), &[true, true, false]);
        assert!(s.solve_from_guess(QpData::new(&p, &q, &a, &b, 0), 0));
        assert!((s.x[0] - 1.0).abs() < 1e-14 && (s.x[1] - 1.0).abs() < 1e-14);
        assert_eq!(s.guess(), &[true, false, false]);
        assert!((s.lam[0] - 2.0).abs() < 1e-14);
    }

    /// x₁ ≤ −1 and −x₁ ≤ 0 cannot both hold: the dependent row's coefficient on the working row
    /// is negative, which proves infeasibility (no retry from another start).
    #[test]
    fn an_infeasible_pair_is_detected() {
        let p = DMatrix::identity(1, 1);
        let q = vec![0.0];
        let mut a = DMatrix::zeros(2, 1);
        a[(0, 0)] = 1.0;
        a[(1, 0)] = -1.0;
        let b = vec![-1.0, 0.0];
        let mut s = ActiveSet::new(1, 2);
        assert!(!s.solve(QpData::new(&p, &q, &a, &b, 0), 10));
        assert!(s.infeasible);
    }
}
