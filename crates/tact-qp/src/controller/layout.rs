//! The sparsity layouts of the five Clarabel problems, fixed at construction.
//!
//! Clarabel's data updates keep the pattern of P and A, so every entry a cycle may ever write is
//! stored from the start (as an explicit zero when unused) and every row has a fixed place. The
//! variables are x = (u, slacks); the rows of levels 2-4 and of the weighted QP are, in order:
//!
//! | rows | what | pattern |
//! |---|---|---|
//! | kept | zero cone: the residuals of the levels above, kept at their optimum (levels 3, 4) | dense over u |
//! | 2n | the torque box, u ≤ u_hi and −u ≤ −u_lo | diagonal |
//! | 2n + 1 + k | the level-1 rows (joint limits up, down, x_O's barrier, k further points) | dense over u |
//! | 1 | the one-sided safety row | dense over u (and its slack) |
//! | 0 or 1 | the safety slack ≥ 0 (one-sided level 2 and weighted QP) | the slack |
//!
//! Level 1 has its own layout: variables (u, s) with one slack per joint and one per barrier row,
//! rows box (2n), level-1 rows each with its slack (2n + 1 + k), and s ≥ 0 (n + 1 + k).

use clarabel::solver::SupportedConeT::{self, NonnegativeConeT, ZeroConeT};

use super::SAFETY_ROWS;
use super::limits;
use crate::deadline::DeadlineClock;
use crate::export::ClarabelProblem;
use crate::qp::{BuildError, DenseQp, clarabel_settings};
use crate::settings::{QpSettings, SafetyAxes};

/// Inequality rows of levels 2-4 and of the weighted QP, without the slack row: box (2n),
/// level-1 rows (2n + 1 + k), the one-sided safety row (1).
fn level_rows(n: usize, points: usize) -> usize {
    2 * n + limits::rows(n, points) + 1
}

/// Index of the one-sided safety row within the inequality block (its slack row follows it), for
/// `n` joints and `points` further barrier points.
pub(super) fn safety_row(n: usize, points: usize) -> usize {
    2 * n + limits::rows(n, points)
}

/// The level QPs with their Clarabel solvers, one per level plus the weighted QP, built once, in
/// the order of [`ClarabelProblem::ALL`].
pub(super) struct Solvers([DenseQp; 5]);

impl Solvers {
    /// The QP of one problem.
    pub(super) fn get_mut(&mut self, problem: ClarabelProblem) -> &mut DenseQp {
        &mut self.0[problem as usize]
    }

    /// The five problems in the order of [`ClarabelProblem::ALL`].
    pub(super) fn all(&self) -> [&DenseQp; 5] {
        self.0.each_ref()
    }

    /// The five problems, mutably, in the same order.
    pub(super) fn all_mut(&mut self) -> [&mut DenseQp; 5] {
        self.0.each_mut()
    }
}

/// Pattern of A for levels 2-4 and the weighted QP: `kept` dense kept-optimum rows, then the
/// inequality block (see the module docs), the safety row also on the slack column n when
/// `slack`, and with `slack` the row s ≥ 0.
fn level_mask(n: usize, points: usize, kept: usize, slack: bool) -> impl Fn(usize, usize) -> bool {
    let safety = safety_row(n, points);
    move |i, j| {
        if i < kept {
            return j < n; // kept-optimum rows (dense)
        }
        let k = i - kept;
        if k < 2 * n {
            k % n == j
        } else if k < safety {
            j < n
        } else if k == safety {
            j < n || (slack && j == n)
        } else {
            j == n
        }
    }
}

/// Builds the five solvers for `n` joints, a task of dimension `task_dim` and `points` further
/// barrier points.
pub(super) fn build(
    n: usize,
    task_dim: usize,
    points: usize,
    settings: &QpSettings,
    clock: &DeadlineClock,
) -> Result<Solvers, BuildError> {
    let cs = clarabel_settings(&settings.solver);
    let rows = level_rows(n, points);
    let dense_u = |i: usize, j: usize| i < n && j < n;
    let one_sided = settings.safety_axes == SafetyAxes::OneSided;
    let kept_safety_rows = if one_sided { 0 } else { SAFETY_ROWS };
    let slack_vars = usize::from(one_sided);
    // Level 1: variables (u, s), s = n joint slacks + 1 + k barrier slacks.
    let (hard_rows, hard_slacks) = (limits::rows(n, points), limits::slacks(n, points));
    let hard_m = 2 * n + hard_rows + hard_slacks;
    let hard = DenseQp::new(
        n + hard_slacks,
        hard_m,
        &|i, j| i == j && j >= n,
        &|i, j| {
            if i < 2 * n {
                j == i % n
            } else if i < 2 * n + hard_rows {
                let r = i - 2 * n;
                let slack = if r < 2 * n { n + r % n } else { r };
                j < n || j == slack
            } else {
                j == n + (i - (2 * n + hard_rows))
            }
        },
        &[NonnegativeConeT(hard_m)],
        cs.clone(),
        clock,
    )?;
    // Level 2: over u (objective, equality modes) or over (u, s₂) (one-sided: ½s₂² + s₂).
    let safety = if one_sided {
        DenseQp::new(
            n + 1,
            rows + 1,
            &|i, j| i == n && j == n,
            &level_mask(n, points, 0, true),
            &[NonnegativeConeT(rows + 1)],
            cs.clone(),
            clock,
        )?
    } else {
        DenseQp::new(
            n,
            rows,
            &dense_u,
            &level_mask(n, points, 0, false),
            &[NonnegativeConeT(rows)],
            cs.clone(),
            clock,
        )?
    };
    let cones = |kept: usize| -> Vec<SupportedConeT<f64>> {
        if kept > 0 {
            vec![ZeroConeT(kept), NonnegativeConeT(rows)]
        } else {
            vec![NonnegativeConeT(rows)]
        }
    };
    let task = DenseQp::new(
        n,
        kept_safety_rows + rows,
        &dense_u,
        &level_mask(n, points, kept_safety_rows, false),
        &cones(kept_safety_rows),
        cs.clone(),
        clock,
    )?;
    let posture_kept = kept_safety_rows + task_dim;
    let posture = DenseQp::new(
        n,
        posture_kept + rows,
        &dense_u,
        &level_mask(n, points, posture_kept, false),
        &cones(posture_kept),
        cs.clone(),
        clock,
    )?;
    let weighted = DenseQp::new(
        n + slack_vars,
        rows + slack_vars,
        &|i, j| (i < n && j < n) || (i == n && j == n),
        &level_mask(n, points, 0, one_sided),
        &[NonnegativeConeT(rows + slack_vars)],
        cs,
        clock,
    )?;
    Ok(Solvers([hard, safety, task, posture, weighted]))
}
