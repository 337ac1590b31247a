//! Writes one cycle's data into a level's dense scratch (P, q, A, b), in the row order that
//! [`super::layout`] fixed.
//!
//! Each level sees the rows of the levels above it relaxed a little more than the level before
//! (s* + `extra` on the level-1 rows, s₂* + `relax` on the one-sided safety row, a box shrunk by
//! less): so the optimum of each level is strictly feasible for the next, and round-off in one
//! solve cannot make the next one infeasible. Absent rows are written as the vacuous 0·u ≤ 1,
//! never as an infinite bound (see the crate docs on infinite bounds).

use super::super::limits::{self, RowForm};
use super::super::{Prepared, layout};
use crate::qp::DenseQp;

/// Level 1: min Σ (½ s² + s/`scale`) over (u, s') with s = `scale`·s', under the box shrunk by
/// `shrink`, every row minus its slack within its bound, and s' ≥ 0.
pub(super) fn fill_hard(prep: &Prepared, qp: &mut DenseQp, shrink: f64, scale: f64) {
    let n = prep.n;
    let points = prep.hard.points();
    let (hard_rows, slacks) = (limits::rows(n, points), limits::slacks(n, points));
    qp.p.fill(0.0);
    qp.q.iter_mut().for_each(|v| *v = 0.0);
    for j in n..(n + slacks) {
        qp.p[(j, j)] = 1.0;
        qp.q[j] = 1.0 / scale;
    }
    qp.a.fill(0.0);
    prep.scaling.write_box(&mut qp.a, &mut qp.b, 0, shrink);
    let rows = RowForm::WithSlack { scale };
    prep.hard.write(&mut qp.a, &mut qp.b, 2 * n, rows);
    for k in 0..slacks {
        let row = 2 * n + hard_rows + k;
        qp.a[(row, n + k)] = -1.0;
        qp.b[row] = 0.0;
    }
}

/// The inequality block of levels 2-4 and of the weighted QP at `row0`: box (shrunk), then the
/// level-1 rows relaxed by s* + `extra`, then the one-sided safety row relaxed by s₂* +
/// `safety` (vacuous when `safety` is `None` or the row is off).
pub(super) fn fill_level_rows(
    prep: &Prepared,
    qp: &mut DenseQp,
    row0: usize,
    shrink: f64,
    extra: f64,
    safety: Option<f64>,
) {
    let n = prep.n;
    let (hard, one_sided) = (&prep.hard, &prep.one_sided);
    let (a, b) = (&mut qp.a, &mut qp.b);
    prep.scaling.write_box(a, b, row0, shrink);
    hard.write(a, b, row0 + 2 * n, RowForm::Relaxed { extra });
    let row = row0 + layout::safety_row(n, hard.points());
    match safety {
        Some(relax) if one_sided.on => {
            // coeffs·u ≥ bound − s₂* − relax  ⇔  −coeffs·u ≤ −bound + s₂* + relax.
            for j in 0..n {
                a[(row, j)] = -one_sided.coeffs[j];
            }
            b[row] = -one_sided.bound
                + one_sided.min_violation * (1.0 + hard.margin_ratio * relax)
                + relax;
        }
        _ => {
            for j in 0..n {
                a[(row, j)] = 0.0;
            }
            b[row] = 1.0;
        }
    }
}

/// The one-sided safety row with its slack s = `scale`·s' (variable n: s') at `row`,
/// coeffs·u + s ≥ bound, and s' ≥ 0 at `row + 1`.
pub(super) fn fill_slack_safety_row(prep: &Prepared, qp: &mut DenseQp, row: usize, scale: f64) {
    let n = prep.n;
    let one_sided = &prep.one_sided;
    let (a, b) = (&mut qp.a, &mut qp.b);
    for j in 0..n {
        a[(row, j)] = -one_sided.coeffs[j];
    }
    a[(row, n)] = -scale;
    b[row] = -one_sided.bound;
    a[(row + 1, n)] = -1.0;
    b[row + 1] = 0.0;
}
