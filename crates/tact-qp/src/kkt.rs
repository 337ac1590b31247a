//! The KKT system of a convex QP with a possibly singular P, on a given working set, solved
//! exactly and accepted only when the KKT conditions of the whole QP hold.
//!
//! [`crate::active::ActiveSet`] needs P positive definite (it factors P). Level 1's P is singular
//! in u (its objective Σ(½s² + s) is over the slacks only), and where s* > 0 its optimum is
//! typically a vertex: the working rows fix u and the slacks. Then the KKT matrix
//! [P A_Wᵀ; A_W 0] is regular and one LU solve gives x and the multipliers λ; x is the optimum of
//! the QP if A_W x = b_W, every other row a_i x ≤ b_i, λ ≥ 0 on the inequalities and
//! P x + q + A_Wᵀ λ = 0 (all checked, to the tolerances below). A singular or ill-conditioned
//! matrix, or any failed condition, rejects the working set.
use nalgebra::DMatrix;

use crate::active::QpData;

/// Primal tolerance (row units, relative to 1 + |b_i|), dual tolerance on λ and on the
/// stationarity residual (the objective is scaled to a largest diagonal of 1).
const TOL_PRIMAL: f64 = 1e-9;
const TOL_DUAL: f64 = 1e-9;
/// A pivot below this (relative to the largest entry of the matrix) counts as singular.
const PIVOT_FLOOR: f64 = 1e-12;

pub(crate) struct ExactKkt {
    nv: usize,
    m: usize,
    /// The KKT matrix, LU-factored in place (room for nv working rows).
    kkt: DMatrix<f64>,
    rhs: Vec<f64>,
    /// The working rows.
    work: Vec<usize>,
    /// The LU's row order, and scratch of its solves.
    perm: Vec<usize>,
    tmp: Vec<f64>,
    /// The solution x.
    pub x: Vec<f64>,
}

impl ExactKkt {
    pub fn new(nv: usize, m: usize) -> Self {
        Self {
            nv,
            m,
            kkt: DMatrix::zeros(2 * nv, 2 * nv),
            rhs: vec![0.0; 2 * nv],
            work: vec![0; nv],
            perm: vec![0; 2 * nv],
            tmp: vec![0.0; 2 * nv],
            x: vec![0.0; nv],
        }
    }

    /// Solves the QP (P: upper triangle used; the first `n_eq` rows are equalities, the rest
    /// inequalities) on the working set `active` (every equality row is in it) and checks the
    /// KKT conditions. True: `self.x` is the optimum.
    ///
    /// With `prox` = (ε, c), the system solved has ε/2‖x_c − c‖² added (x_c: the first c.len()
    /// variables), which makes it regular where the working rows leave some variables free (the
    /// optimum is then a set); the KKT conditions are still checked on the QP itself, whose
    /// stationarity residual is then ε(x_c − c): a small ε and a c near the optimal set keep it
    /// within the tolerance.
    pub fn solve(&mut self, qp: QpData, active: &[bool], prox: Option<(f64, &[f64])>) -> bool {
        let QpData { p, q, a, b, n_eq } = qp;
        let (nv, m) = (self.nv, self.m);
        let mut k = 0;
        for i in 0..m {
            let zero = (0..nv).all(|j| a[(i, j)] == 0.0);
            if zero || !(i < n_eq || active[i]) {
                continue;
            }
            if k == nv {
                // More working rows than variables: dependent.
                return false;
            }
            self.work[k] = i;
            k += 1;
        }
        let dim = nv + k;
        let solved = if k == nv {
            self.solve_vertex(qp, prox)
        } else {
            self.solve_full(qp, k, prox)
        };
        if !solved {
            return false;
        }
        let (x, lam) = self.rhs[..dim].split_at(nv);
        if !x.iter().chain(lam).all(|v| v.is_finite()) {
            return false;
        }
        for (c, &l) in lam.iter().enumerate() {
            if self.work[c] >= n_eq && l < -TOL_DUAL {
                return false;
            }
        }
        // Stationarity, against the original data (the factorisation may have lost accuracy).
        for j in 0..nv {
            let mut r = q[j];
            for i in 0..nv {
                r += p[(i.min(j), i.max(j))] * x[i];
            }
            for c in 0..k {
                r += a[(self.work[c], j)] * lam[c];
            }
            if !(r.abs() <= TOL_DUAL) {
                return false;
            }
        }
        let mut c = 0;
        for i in 0..m {
            let mut v = -b[i];
            for j in 0..nv {
                v += a[(i, j)] * x[j];
            }
            let tol = TOL_PRIMAL * (1.0 + b[i].abs());
            let in_work = c < k && self.work[c] == i;
            if in_work {
                c += 1;
            }
            let ok = if in_work || i < n_eq {
                v.abs() <= tol
            } else {
                v <= tol
            };
            if !ok {
                return false;
            }
        }
        self.x.copy_from_slice(x);
        true
    }

    /// The KKT system [P + εE, A_Wᵀ; A_W, 0](x, λ) = (−q + εc, b_W) of `k` working rows into
    /// `rhs[..nv + k]`, by one LU of the whole matrix.
    fn solve_full(&mut self, qp: QpData, k: usize, prox: Option<(f64, &[f64])>) -> bool {
        let QpData { p, q, a, b, .. } = qp;
        let nv = self.nv;
        let dim = nv + k;
        let kkt = &mut self.kkt;
        for j in 0..dim {
            for i in 0..dim {
                kkt[(i, j)] = match (i < nv, j < nv) {
                    (true, true) => p[(i.min(j), i.max(j))],
                    (true, false) => a[(self.work[j - nv], i)],
                    (false, true) => a[(self.work[i - nv], j)],
                    (false, false) => 0.0,
                };
            }
        }
        for i in 0..nv {
            self.rhs[i] = -q[i];
        }
        if let Some((eps, centre)) = prox {
            for (i, &c) in centre.iter().enumerate() {
                kkt[(i, i)] += eps;
                self.rhs[i] += eps * c;
            }
        }
        for c in 0..k {
            self.rhs[nv + c] = b[self.work[c]];
        }
        lu_solve(
            kkt,
            dim,
            &mut self.rhs[..dim],
            &mut self.perm,
            &mut self.tmp,
        )
    }

    /// The same system when the working rows are as many as the variables (a vertex, level 1's
    /// usual case): A_W x = b_W fixes x and A_Wᵀλ = −q + εc − (P + εE)x gives λ, both from one
    /// LU of the nv×nv matrix A_W instead of one of the 2nv×2nv KKT matrix.
    fn solve_vertex(&mut self, qp: QpData, prox: Option<(f64, &[f64])>) -> bool {
        let QpData { p, q, a, b, .. } = qp;
        let nv = self.nv;
        let kkt = &mut self.kkt;
        for j in 0..nv {
            for i in 0..nv {
                kkt[(i, j)] = a[(self.work[i], j)];
            }
        }
        if !lu_factor(kkt, nv, &mut self.perm) {
            return false;
        }
        let (x, lam) = self.rhs[..2 * nv].split_at_mut(nv);
        for c in 0..nv {
            x[c] = b[self.work[c]];
        }
        lu_solve_factored(kkt, nv, &self.perm, x, &mut self.tmp);
        for j in 0..nv {
            let mut g = -q[j];
            for i in 0..nv {
                g -= p[(i.min(j), i.max(j))] * x[i];
            }
            lam[j] = g;
        }
        if let Some((eps, centre)) = prox {
            for (i, &c) in centre.iter().enumerate() {
                lam[i] += eps * (c - x[i]);
            }
        }
        lu_solve_transposed(kkt, nv, &self.perm, lam, &mut self.tmp);
        true
    }
}

/// Solves k x = r for the leading dim×dim block of k by Gaussian elimination with partial
/// pivoting (k is overwritten by its factors, r by x). False when a pivot is below
/// [`PIVOT_FLOOR`] relative to the largest entry, or k is zero or not finite.
fn lu_solve(
    k: &mut DMatrix<f64>,
    dim: usize,
    r: &mut [f64],
    perm: &mut [usize],
    tmp: &mut [f64],
) -> bool {
    if !lu_factor(k, dim, perm) {
        return false;
    }
    lu_solve_factored(k, dim, perm, r, tmp);
    true
}

/// P k = L U in place for the leading dim×dim block of k (L unit lower triangular below the
/// diagonal, U on and above it; row i of the factors is row `perm[i]` of k). False as for
/// [`lu_solve`].
fn lu_factor(k: &mut DMatrix<f64>, dim: usize, perm: &mut [usize]) -> bool {
    let mut scale: f64 = 0.0;
    for j in 0..dim {
        for i in 0..dim {
            scale = scale.max(k[(i, j)].abs());
        }
    }
    if !(scale > 0.0) || !scale.is_finite() {
        return false;
    }
    let floor = PIVOT_FLOOR * scale;
    for (i, p) in perm[..dim].iter_mut().enumerate() {
        *p = i;
    }
    for col in 0..dim {
        let mut piv = col;
        for i in (col + 1)..dim {
            if k[(i, col)].abs() > k[(piv, col)].abs() {
                piv = i;
            }
        }
        if !(k[(piv, col)].abs() > floor) {
            return false;
        }
        if piv != col {
            for j in 0..dim {
                k.swap((piv, j), (col, j));
            }
            perm.swap(piv, col);
        }
        let d = k[(col, col)];
        let ld = k.nrows();
        let data = k.as_mut_slice();
        for i in (col + 1)..dim {
            data[col * ld + i] /= d;
        }
        // Column-major: update the trailing block column by column (contiguous).
        let (left, right) = data.split_at_mut((col + 1) * ld);
        let f = &left[col * ld + col + 1..col * ld + dim];
        for j in (col + 1)..dim {
            let cj = &mut right[(j - col - 1) * ld..(j - col - 1) * ld + dim];
            let pivot_row = cj[col];
            if pivot_row == 0.0 {
                continue;
            }
            for (v, &fi) in cj[col + 1..dim].iter_mut().zip(f) {
                *v -= fi * pivot_row;
            }
        }
    }
    true
}

/// Solves k x = r in place with the factors of [`lu_factor`] (the forward substitution by
/// columns, each entry updated in the order the elimination would have applied it to r).
/// `tmp` (dim) is scratch.
fn lu_solve_factored(k: &DMatrix<f64>, dim: usize, perm: &[usize], r: &mut [f64], tmp: &mut [f64]) {
    for i in 0..dim {
        tmp[i] = r[perm[i]];
    }
    r[..dim].copy_from_slice(&tmp[..dim]);
    for col in 0..dim {
        let rc = r[col];
        for i in (col + 1)..dim {
            r[i] -= k[(i, col)] * rc;
        }
    }
    for i in (0..dim).rev() {
        let mut s = r[i];
        for j in (i + 1)..dim {
            s -= k[(i, j)] * r[j];
        }
        r[i] = s / k[(i, i)];
    }
}

/// Solves kᵀ y = r in place with the factors of [`lu_factor`]: Uᵀw = r, Lᵀv = w, y = Pᵀv.
/// `tmp` (dim) is scratch.
fn lu_solve_transposed(
    k: &DMatrix<f64>,
    dim: usize,
    perm: &[usize],
    r: &mut [f64],
    tmp: &mut [f64],
) {
    for i in 0..dim {
        let mut s = r[i];
        for j in 0..i {
            s -= k[(j, i)] * r[j];
        }
        r[i] = s / k[(i, i)];
    }
    for i in (0..dim).rev() {
        let mut s = r[i];
        for j in (i + 1)..dim {
            s -= k[(j, i)] * r[j];
        }
        r[i] = s;
    }
    for i in 0..dim {
        tmp[perm[i]] = r[i];
    }
    r[..dim].copy_from_slice(&tmp[..dim]);
}

#[cfg(test)]
mod tests {
    use super::*;

    /// min ½s² + s over (u, s), u ∈ [−1, 1], u − s ≤ −2, s ≥ 0: the vertex u = −1, s = 1.
    #[test]
    fn solves_a_vertex_of_a_singular_qp() {
        let mut p = DMatrix::zeros(2, 2);
        p[(1, 1)] = 1.0;
        let q = [0.0, 1.0];
        let mut a = DMatrix::zeros(4, 2);
        a[(0, 0)] = 1.0;
        a[(1, 0)] = -1.0;
        a[(2, 0)] = 1.0;
        a[(2, 1)] = -1.0;
        a[(3, 1)] = -1.0;
        let b = [1.0, 1.0, -2.0, 0.0];
        let mut kkt = ExactKkt::new(2, 4);
        assert!(kkt.solve(
            QpData::new(&p, &q, &a, &b, 0),
            &[false, true, true, false],
            None
        ));
        assert!((kkt.x[0] + 1.0).abs() < 1e-15 && (kkt.x[1] - 1.0).abs() < 1e-15);
        // A wrong working set fails the checks (the upper side: λ < 0; the row alone: u = −3 is
        // outside the box).
        assert!(!kkt.solve(
            QpData::new(&p, &q, &a, &b, 0),
            &[true, false, true, false],
            None
        ));
        assert!(!kkt.solve(
            QpData::new(&p, &q, &a, &b, 0),
            &[false, false, true, false],
            None
        ));
    }

    /// One factorisation solves both k x = r and kᵀ y = r, with pivoting (the first column's
    /// largest entry is in its last row).
    #[test]
    fn one_lu_solves_the_matrix_and_its_transpose() {
        let k0 = DMatrix::from_row_slice(
            4,
            4,
            &[
                0.1, 2.0, -1.0, 0.5, //
                1.0, -0.3, 0.7, 2.0, //
                -2.0, 0.4, 3.0, -1.0, //
                4.0, 1.0, 0.2, 0.9,
            ],
        );
        let r = [1.0, -2.0, 0.5, 3.0];
        let (mut perm, mut tmp) = ([0; 4], [0.0; 4]);
        let mut k = k0.clone();
        assert!(lu_factor(&mut k, 4, &mut perm));
        assert_ne!(perm, [0, 1, 2, 3]);
        let (mut x, mut y) = (r, r);
        lu_solve_factored(&k, 4, &perm, &mut x, &mut tmp);
        lu_solve_transposed(&k, 4, &perm, &mut y, &mut tmp);
        let rx = &k0 * nalgebra::DVector::from_column_slice(&x);
        let ry = k0.transpose() * nalgebra::DVector::from_column_slice(&y);
        for i in 0..4 {
            assert!((rx[i] - r[i]).abs() < 1e-14, "k x: {rx}");
            assert!((ry[i] - r[i]).abs() < 1e-14, "kᵀ y: {ry}");
        }
        // A singular matrix is refused.
        let mut singular = DMatrix::from_row_slice(2, 2, &[1.0, 2.0, 2.0, 4.0]);
        assert!(!lu_factor(&mut singular, 2, &mut perm));
    }
}
