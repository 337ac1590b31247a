use super::*;

/// Box rows at `row0` (2n rows): u ≤ ub − shrink, −u ≤ −(lb + shrink); vacuous (0 ≤ 1) where
/// the side is unbounded.
pub(super) fn fill_box(
    pr: &Prepared,
    a: &mut DMatrix<f64>,
    b: &mut [f64],
    row0: usize,
    shrink: f64,
) {
    let n = pr.n;
    for i in 0..n {
        if pr.uub[i].is_finite() {
            a[(row0 + i, i)] = 1.0;
            b[row0 + i] = pr.uub[i] - shrink;
        } else {
            a[(row0 + i, i)] = 0.0;
            b[row0 + i] = 1.0;
        }
        if pr.ulb[i].is_finite() {
            a[(row0 + n + i, i)] = -1.0;
            b[row0 + n + i] = -(pr.ulb[i] + shrink);
        } else {
            a[(row0 + n + i, i)] = 0.0;
            b[row0 + n + i] = 1.0;
        }
    }
}

/// The inequality block of levels 2-4 and of the weighted QP at `row0`: box (shrunk), then the
/// level-1 rows relaxed by s* + `extra`, then the one-sided safety row relaxed by s₂* +
/// `safety` (vacuous when `safety` is `None` or the row is off).
pub(super) fn fill_level_rows(
    pr: &Prepared,
    a: &mut DMatrix<f64>,
    b: &mut [f64],
    row0: usize,
    shrink: f64,
    extra: f64,
    safety: Option<f64>,
) {
    let n = pr.n;
    fill_box(pr, a, b, row0, shrink);
    for r in 0..(2 * n + 1) {
        let row = row0 + 2 * n + r;
        if pr.soft_on[r] {
            for j in 0..n {
                a[(row, j)] = pr.soft_a[(r, j)];
            }
            let sv = pr.s_star[pr.slack_of(r)];
            b[row] = pr.soft_b[r] + pr.row_shift + sv * (1.0 + pr.kappa_per_sigma * extra) + extra;
        } else {
            for j in 0..n {
                a[(row, j)] = 0.0;
            }
            b[row] = 1.0;
        }
    }
    let row = row0 + 4 * n + 1;
    match safety {
        Some(relax) if pr.oneside => {
            // srow·u ≥ sbound − s₂* − relax  ⇔  −srow·u ≤ −sbound + s₂* + relax.
            for j in 0..n {
                a[(row, j)] = -pr.srow[j];
            }
            b[row] = -pr.sbound + pr.s2_star * (1.0 + pr.kappa_per_sigma * relax) + relax;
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
/// srow·u + s ≥ sbound, and s' ≥ 0 at `row + 1`.
pub(super) fn fill_slack_safety_row(
    pr: &Prepared,
    a: &mut DMatrix<f64>,
    b: &mut [f64],
    row: usize,
    scale: f64,
) {
    let n = pr.n;
    for j in 0..n {
        a[(row, j)] = -pr.srow[j];
    }
    a[(row, n)] = -scale;
    b[row] = -pr.sbound;
    a[(row + 1, n)] = -1.0;
    b[row + 1] = 0.0;
}

/// Kept-optimum rows (ZeroCone) at `row0`, `rows` of them: for each basis column g of
/// `pr.keep[.., cols]` (q̈-space), gᵀ T u = gᵀ T u*, normalised; the remaining rows are 0 = 0.
pub(super) fn fill_kept(
    pr: &Prepared,
    a: &mut DMatrix<f64>,
    b: &mut [f64],
    row0: usize,
    rows: usize,
    cols: std::ops::Range<usize>,
    u_star: &[f64],
) {
    let n = pr.n;
    for i in 0..rows {
        let row = row0 + i;
        for j in 0..n {
            a[(row, j)] = 0.0;
        }
        b[row] = 0.0;
    }
    for (i, col) in cols.enumerate() {
        let row = row0 + i;
        let mut nu = 0.0;
        for j in 0..n {
            let mut v = 0.0;
            for l in 0..n {
                v += pr.keep[(l, col)] * pr.t[(l, j)];
            }
            a[(row, j)] = v;
            nu += v * v;
        }
        let nu: f64 = nu.sqrt();
        if nu > 0.0 {
            let mut v = 0.0;
            for j in 0..n {
                a[(row, j)] /= nu;
                v += a[(row, j)] * u_star[j];
            }
            b[row] = v;
        }
    }
}

/// P += w RᵀR, q −= w Rᵀt (rows 0..k of R; the columns of R are the first variables).
pub(super) fn accumulate(qp: &mut DenseQp, r: &DMatrix<f64>, t: &[f64], k: usize, w: f64) {
    let n = r.ncols();
    for j in 0..n {
        for i in 0..=j {
            let mut s = 0.0;
            for l in 0..k {
                s += r[(l, i)] * r[(l, j)];
            }
            qp.p[(i, j)] += w * s;
        }
        let mut s = 0.0;
        for l in 0..k {
            s += r[(l, j)] * t[l];
        }
        qp.q[j] -= w * s;
    }
}

/// Divides P and q by P's largest diagonal entry (the argmin is unchanged).
pub(super) fn scale_objective(qp: &mut DenseQp) {
    let n = qp.nv;
    let mut d: f64 = 0.0;
    for i in 0..n {
        d = d.max(qp.p[(i, i)]);
    }
    if d > 0.0 && d.is_finite() {
        let s = 1.0 / d;
        for j in 0..n {
            for i in 0..=j {
                qp.p[(i, j)] *= s;
            }
            qp.q[j] *= s;
        }
    }
}

/// Objective of one strict level over u.
pub(super) fn fill_objective(pr: &Prepared, qp: &mut DenseQp, level: Level) {
    let w = 1.0;
    qp.p.fill(0.0);
    qp.q.iter_mut().for_each(|v| *v = 0.0);
    match level {
        Level::Safety => accumulate(qp, &pr.r2, &pr.t2, NS, w),
        Level::Task => {
            accumulate(qp, &pr.r3, &pr.t3, pr.mt, w);
            if pr.rho > 0.0 {
                accumulate(qp, &pr.rreg, &pr.treg, pr.n, pr.rho);
            }
        }
        Level::Posture => accumulate(qp, &pr.r4, &pr.t4w, pr.n, w),
        Level::Hard => {}
    }
    scale_objective(qp);
}
