//! The closed-form strict hierarchy: each level's least-squares optimum within the null space of
//! the levels above, without inequalities.
//!
//! When no inequality binds this is the strict optimum, and then no QP needs solving; otherwise
//! it is the first candidate of every level and, with task damping ρ > 0, the reference q̈⁰ of
//! the damped task level ½‖e‖²_W + ½ρ‖q̈ − q̈⁰‖²_M. The null spaces come from small one-sided
//! Jacobi SVDs (at most n columns), rank-revealing to [`crate::Tolerances::rank`]: the safety
//! rows A2 (when on top), then the task rows restricted to the null space Z2 of A2, leaving Z3
//! for the posture. The range vectors found on the way are kept as an orthonormal basis of the
//! rows the levels below must keep at their optimum.

use nalgebra::DMatrix;

use super::{Prepared, SAFETY_ROWS, Scratch};
use crate::dense::{cholesky, cholesky_solve, jacobi_svd, jacobi_svd_from, qr_of_transpose};
use crate::qp::DenseQp;
use crate::settings::{Level, PostureMetric};

/// Whether the chain puts the safety rows on top, as equalities.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum SafetyRows {
    /// The safety rows first (when the safety level is on), the task in their null space.
    OnTop,
    /// The task rows first (a one-sided safety row is met as an inequality instead).
    LeftOut,
}

/// How a stage of the chain is factored.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Factorisation {
    /// The Jacobi SVD.
    Svd,
    /// The Householder QR of Bᵀ where it certifies full row rank, else the SVD.
    QrWhereCertified,
}

/// One level of the chain: its rows B restricted to the null space of the levels above, and
/// either their SVD B V = U Σ or, when B certainly has full row rank, the QR factors Bᵀ = Q₁ R.
struct ChainStage {
    /// B; after an SVD, B V = U Σ (mutually orthogonal columns).
    scaled_left: DMatrix<f64>,
    /// V, or Q = (Q₁ Q₂) after a QR: in both, the columns counted as range span B's row space
    /// and the others its null space.
    right: DMatrix<f64>,
    /// Σ (column norms of `scaled_left`); after a QR, the certified lower bound on every
    /// singular value for the range columns and 0 for the null columns.
    singular: Vec<f64>,
    /// Singular values above this are range, the others null space.
    rank_threshold: f64,
    /// Orthonormal basis (columns, q̈-space) of the null space left below this level.
    null_basis: DMatrix<f64>,
    /// Its dimension.
    null_dim: usize,
    /// `right` holds the V (or Q) of this stage's last factorisation with this many columns (0:
    /// none yet): the next SVD starts from it, the rows changing little from one cycle to the
    /// next.
    warm_cols: usize,
    /// Scratch of the warm start.
    work: Vec<f64>,
    /// The last factorisation: the SVD, or the QR with R (rows×rows) and the reflectors.
    factored: Factorisation,
    r_factor: DMatrix<f64>,
    reflectors: DMatrix<f64>,
}

/// The null-space chain of the strict hierarchy.
pub(super) struct NullSpaceChain {
    /// The chain was built with the safety rows on top.
    pub(super) with_safety: bool,
    safety: ChainStage,
    task: ChainStage,
    /// Orthonormal basis (columns, q̈-space) of the row space of A2 (first `kept_safety`
    /// columns) and of A3 within the null space of A2 (next `kept_task` columns): keeping A2 q̈
    /// and A3 q̈ at their optimum is the same as keeping these independent rows there.
    kept_basis: DMatrix<f64>,
    pub(super) kept_safety: usize,
    pub(super) kept_task: usize,
    /// M Z3 and the Cholesky factor of Z3ᵀ M Z3 (the posture in the metric M).
    mass_null: DMatrix<f64>,
    null_gram_factor: DMatrix<f64>,
}

impl ChainStage {
    fn new(rows: usize, n: usize, null_dim: usize) -> Self {
        Self {
            scaled_left: DMatrix::zeros(rows, n),
            right: DMatrix::zeros(n, n),
            singular: vec![0.0; n],
            rank_threshold: 0.0,
            null_basis: DMatrix::zeros(n, n),
            null_dim,
            warm_cols: 0,
            work: vec![0.0; n],
            factored: Factorisation::Svd,
            r_factor: DMatrix::zeros(rows, rows),
            reflectors: DMatrix::zeros(n, rows),
        }
    }

    /// Factors the leading `rows`×`cols` block B of `scaled_left`, with `rank_threshold` set.
    /// The rank decision is always the SVD's (singular values above the threshold are range):
    /// with `qr_allowed`, the QR is used when it proves every singular value above the threshold
    /// (B has full row rank, the usual case), and then its row and null spaces and minimum-norm
    /// solutions are the SVD's, for about a fifth of the work; otherwise the Jacobi SVD decides.
    fn factor(&mut self, rows: usize, cols: usize, allowed: Factorisation) {
        if allowed == Factorisation::QrWhereCertified && rows <= cols {
            let bound = qr_of_transpose(
                &self.scaled_left,
                rows,
                cols,
                &mut self.right,
                &mut self.r_factor,
                &mut self.reflectors,
            );
            if bound > self.rank_threshold {
                self.factored = Factorisation::QrWhereCertified;
                for (k, s) in self.singular.iter_mut().enumerate().take(cols) {
                    *s = if k < rows { bound } else { 0.0 };
                }
                self.warm_cols = cols;
                return;
            }
        }
        self.factored = Factorisation::Svd;
        self.svd(rows, cols);
    }

    /// The SVD of the leading `rows`×`cols` block of `scaled_left`, from the last V when it has
    /// the same size.
    fn svd(&mut self, rows: usize, cols: usize) {
        let (b, v, sigma) = (&mut self.scaled_left, &mut self.right, &mut self.singular);
        if self.warm_cols == cols {
            jacobi_svd_from(b, rows, cols, v, sigma, &mut self.work);
        } else {
            jacobi_svd(b, rows, cols, v, sigma);
        }
        self.warm_cols = cols;
    }

    /// out += V Σ⁻² (B V)ᵀ `residual` over the first `cols` columns that are range (after a QR,
    /// the same vector as Q₁ R⁻ᵀ `residual`): the minimum-norm least-squares step of this stage
    /// (`out` in the stage's coordinates).
    fn add_step(&self, residual: &[f64], rows: usize, cols: usize, out: &mut [f64]) {
        if self.factored == Factorisation::QrWhereCertified {
            // Q₁ R⁻ᵀ residual (forward substitution with Rᵀ; `factor` took the QR only for
            // rows ≤ 16).
            let mut y = [0.0f64; 16];
            for k in 0..rows {
                let mut s = residual[k];
                for l in 0..k {
                    s -= self.r_factor[(l, k)] * y[l];
                }
                y[k] = s / self.r_factor[(k, k)];
            }
            for (l, o) in out.iter_mut().enumerate() {
                *o += (0..rows).map(|k| y[k] * self.right[(l, k)]).sum::<f64>();
            }
            return;
        }
        for k in 0..cols {
            if self.singular[k] > self.rank_threshold {
                let mut coef = 0.0;
                for i in 0..rows {
                    coef += self.scaled_left[(i, k)] * residual[i];
                }
                coef /= self.singular[k] * self.singular[k];
                for l in 0..out.len() {
                    out[l] += coef * self.right[(l, k)];
                }
            }
        }
    }
}

impl NullSpaceChain {
    pub(super) fn new(n: usize, task_dim: usize) -> Self {
        let m = |r, c| DMatrix::zeros(r, c);
        Self {
            with_safety: false,
            safety: ChainStage::new(SAFETY_ROWS, n, n),
            task: ChainStage::new(task_dim, n, 0),
            kept_basis: m(n, n),
            kept_safety: 0,
            kept_task: 0,
            mass_null: m(n, n),
            null_gram_factor: m(n, n),
        }
    }

    /// The dimension of the null space left below the task: the posture's freedom.
    pub(super) fn posture_freedom(&self) -> usize {
        self.task.null_dim
    }

    /// The next SVDs start from the identity, as a fresh chain's.
    pub(super) fn forget_warm_start(&mut self) {
        self.safety.warm_cols = 0;
        self.task.warm_cols = 0;
    }
}

impl Prepared {
    /// Builds the null-space chain, with the safety rows on top (as equalities) or without them.
    pub(super) fn build_chain(&mut self, rank: f64, top: SafetyRows) {
        let (n, task_dim) = (self.n, self.task_dim);
        let obj = &self.objectives;
        let chain = &mut self.chain;
        chain.kept_safety = 0;
        chain.kept_task = 0;
        chain.with_safety = top == SafetyRows::OnTop && obj.safety_on;
        let safety = &mut chain.safety;
        if chain.with_safety {
            safety.scaled_left.copy_from(&obj.safety_rows);
            safety.rank_threshold = rank * obj.safety_rows.norm();
            // The safety stage keeps the SVD: its null basis Z2 is the task stage's coordinates,
            // and the warm-started V keeps Z2 continuous from cycle to cycle where Householder's
            // sign choice can flip Q₂'s columns (a variant with the QR here too fell back more
            // often on random hard-scenario strict cycles: 7 against 4 in 120 000).
            safety.factor(SAFETY_ROWS, n, Factorisation::Svd);
            let mut null_dim = 0;
            for k in 0..n {
                if safety.singular[k] > safety.rank_threshold {
                    for i in 0..n {
                        chain.kept_basis[(i, chain.kept_safety)] = safety.right[(i, k)];
                    }
                    chain.kept_safety += 1;
                } else {
                    for i in 0..n {
                        safety.null_basis[(i, null_dim)] = safety.right[(i, k)];
                    }
                    null_dim += 1;
                }
            }
            safety.null_dim = null_dim;
        } else {
            safety.null_basis.fill(0.0);
            for i in 0..n {
                safety.null_basis[(i, i)] = 1.0;
            }
            safety.null_dim = n;
        }
        // The task rows within the safety level's null space: B3 = A3 Z2.
        let (safety_null, safety_null_dim) = (&safety.null_basis, safety.null_dim);
        let task = &mut chain.task;
        for i in 0..task_dim {
            for k in 0..safety_null_dim {
                let mut s = 0.0;
                for j in 0..n {
                    s += obj.task_rows[(i, j)] * safety_null[(j, k)];
                }
                task.scaled_left[(i, k)] = s;
            }
        }
        task.rank_threshold = rank * obj.task_rows.norm();
        task.factor(task_dim, safety_null_dim, Factorisation::QrWhereCertified);
        let mut null_dim = 0;
        for k in 0..safety_null_dim {
            let range = task.singular[k] > task.rank_threshold;
            let col = if range {
                chain.kept_safety + chain.kept_task
            } else {
                null_dim
            };
            for i in 0..n {
                let mut s = 0.0;
                for l in 0..safety_null_dim {
                    s += safety_null[(i, l)] * task.right[(l, k)];
                }
                if range {
                    chain.kept_basis[(i, col)] = s;
                } else {
                    task.null_basis[(i, col)] = s;
                }
            }
            if range {
                chain.kept_task += 1;
            } else {
                null_dim += 1;
            }
        }
        task.null_dim = null_dim;
        let posture_dim = null_dim;
        let inertia = obj.posture_metric == PostureMetric::Inertia;
        if inertia && posture_dim > 0 {
            let (task_null, mass) = (&task.null_basis, &self.dynamics.mass);
            for l in 0..posture_dim {
                for i in 0..n {
                    let mut v = 0.0;
                    for j in 0..n {
                        v += mass[(i, j)] * task_null[(j, l)];
                    }
                    chain.mass_null[(i, l)] = v;
                }
            }
            for a in 0..posture_dim {
                for b in 0..posture_dim {
                    let mut v = 0.0;
                    for i in 0..n {
                        v += task_null[(i, a)] * chain.mass_null[(i, b)];
                    }
                    chain.null_gram_factor[(a, b)] = v;
                }
            }
            if !cholesky(&mut chain.null_gram_factor, posture_dim) {
                // Cannot happen for an orthonormal Z3 and M > 0; fall back to the identity metric.
                for l in 0..posture_dim {
                    for i in 0..n {
                        chain.mass_null[(i, l)] = task_null[(i, l)];
                    }
                }
                for a in 0..posture_dim {
                    for b in 0..posture_dim {
                        chain.null_gram_factor[(a, b)] = if a == b { 1.0 } else { 0.0 };
                    }
                }
            }
        }
    }

    /// The closed-form strict hierarchy from the anchor `qdd`, starting at level `from`: each
    /// level's least-squares optimum within the null space of the levels above (`residual` and
    /// `coords` are scratch).
    pub(super) fn cascade(
        &self,
        from: Level,
        last: Level,
        qdd: &mut [f64],
        residual: &mut [f64],
        coords: &mut [f64],
    ) {
        let (n, task_dim) = (self.n, self.task_dim);
        let (obj, chain) = (&self.objectives, &self.chain);
        if from <= Level::Safety && last >= Level::Safety && chain.with_safety {
            for i in 0..SAFETY_ROWS {
                let mut s = obj.safety_target[i];
                for j in 0..n {
                    s -= obj.safety_rows[(i, j)] * qdd[j];
                }
                residual[i] = s;
            }
            chain
                .safety
                .add_step(residual, SAFETY_ROWS, n, &mut qdd[..n]);
        }
        if from <= Level::Task && last >= Level::Task {
            let safety_null_dim = chain.safety.null_dim;
            for i in 0..task_dim {
                let mut s = obj.task_target[i];
                for j in 0..n {
                    s -= obj.task_rows[(i, j)] * qdd[j];
                }
                residual[i] = s;
            }
            coords[..safety_null_dim].iter_mut().for_each(|v| *v = 0.0);
            chain.task.add_step(
                residual,
                task_dim,
                safety_null_dim,
                &mut coords[..safety_null_dim],
            );
            let safety_null = &chain.safety.null_basis;
            for j in 0..n {
                let mut s = 0.0;
                for l in 0..safety_null_dim {
                    s += safety_null[(j, l)] * coords[l];
                }
                qdd[j] += s;
            }
        }
        if last >= Level::Posture {
            let task_null_dim = chain.task.null_dim;
            for j in 0..n {
                residual[j] = obj.posture_target[j] - qdd[j];
            }
            // min ‖q̈ + Z3 z − c4‖² (identity), or in the metric M: z = (Z3ᵀ M Z3)⁻¹ (M Z3)ᵀ(c4 − q̈).
            let inertia = obj.posture_metric == PostureMetric::Inertia;
            let posture_basis = if inertia {
                &chain.mass_null
            } else {
                &chain.task.null_basis
            };
            for l in 0..task_null_dim {
                let mut s = 0.0;
                for j in 0..n {
                    s += posture_basis[(j, l)] * residual[j];
                }
                coords[l] = s;
            }
            if inertia && task_null_dim > 0 {
                cholesky_solve(
                    &chain.null_gram_factor,
                    task_null_dim,
                    &mut coords[..task_null_dim],
                );
            }
            let task_null = &chain.task.null_basis;
            for j in 0..n {
                let mut s = 0.0;
                for l in 0..task_null_dim {
                    s += task_null[(j, l)] * coords[l];
                }
                qdd[j] += s;
            }
        }
    }
}

/// `scratch.qdd` = the closed-form hierarchy (current chain) from q̈ = 0, down to `last`.
pub(super) fn closed_form(prep: &Prepared, scratch: &mut Scratch, last: Level) {
    scratch.qdd.iter_mut().for_each(|v| *v = 0.0);
    prep.cascade(
        Level::Safety,
        last,
        &mut scratch.qdd,
        &mut scratch.work_rows,
        &mut scratch.work_joints,
    );
}

/// Kept-optimum rows (zero cone) at `row0`, `rows` of them: for each basis column g of the
/// chain's kept basis in `cols` (q̈-space), gᵀ T u = gᵀ T u*, normalised; the remaining rows are
/// 0 = 0.
pub(super) fn fill_kept(
    prep: &Prepared,
    qp: &mut DenseQp,
    row0: usize,
    rows: usize,
    cols: std::ops::Range<usize>,
    u_star: &[f64],
) {
    let n = prep.n;
    let basis = &prep.chain.kept_basis;
    let (a, b) = (&mut qp.a, &mut qp.b);
    for i in 0..rows {
        let row = row0 + i;
        for j in 0..n {
            a[(row, j)] = 0.0;
        }
        b[row] = 0.0;
    }
    for (i, col) in cols.enumerate() {
        let row = row0 + i;
        let mut norm = 0.0;
        for j in 0..n {
            let v = prep.scaling.row_over_u(|l| basis[(l, col)], j);
            a[(row, j)] = v;
            norm += v * v;
        }
        let norm: f64 = norm.sqrt();
        if norm > 0.0 {
            let mut v = 0.0;
            for j in 0..n {
                a[(row, j)] /= norm;
                v += a[(row, j)] * u_star[j];
            }
            b[row] = v;
        }
    }
}
