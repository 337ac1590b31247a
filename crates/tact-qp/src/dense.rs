//! Small dense kernels that work in preallocated buffers (nalgebra's decompositions consume or
//! allocate their matrices). Sizes are a few joints, so plain loops are as fast as anything.

use nalgebra::DMatrix;

/// The smallest pivot of [`cholesky`], relative to the largest diagonal entry.
const CHOLESKY_FLOOR: f64 = 1e-14;

/// In-place Cholesky factorisation of the leading `n`×`n` block of `a` (lower triangle read),
/// leaving L (lower, upper part zeroed) with A = L Lᵀ. Returns false when a pivot is not
/// above 1e-14 of the largest diagonal entry or not finite.
pub fn cholesky(a: &mut DMatrix<f64>, n: usize) -> bool {
    let mut dmax: f64 = 0.0;
    for i in 0..n {
        dmax = dmax.max(a[(i, i)].abs());
    }
    let floor = CHOLESKY_FLOOR * dmax;
    for j in 0..n {
        let mut d = a[(j, j)];
        for k in 0..j {
            d -= a[(j, k)] * a[(j, k)];
        }
        if !(d > floor) || !d.is_finite() {
            return false;
        }
        let d = d.sqrt();
        a[(j, j)] = d;
        for i in (j + 1)..n {
            let mut s = a[(i, j)];
            for k in 0..j {
                s -= a[(i, k)] * a[(j, k)];
            }
            a[(i, j)] = s / d;
        }
        for i in 0..j {
            a[(i, j)] = 0.0;
        }
    }
    true
}

/// [`cholesky`] of a diagonal matrix, to the bit (L_jj = √a_jj, false under the same floor),
/// without its loops over the zeros.
pub(crate) fn diagonal_cholesky(a: &mut DMatrix<f64>, n: usize) -> bool {
    let dmax = (0..n).fold(0.0f64, |m, i| m.max(a[(i, i)].abs()));
    let floor = CHOLESKY_FLOOR * dmax;
    for j in 0..n {
        let d = a[(j, j)];
        if !(d > floor) || !d.is_finite() {
            return false;
        }
        a[(j, j)] = d.sqrt();
    }
    true
}

/// Solves L Lᵀ x = b in place (`b` holds x on return), L from [`cholesky`].
pub fn cholesky_solve(l: &DMatrix<f64>, n: usize, b: &mut [f64]) {
    for i in 0..n {
        let mut s = b[i];
        for k in 0..i {
            s -= l[(i, k)] * b[k];
        }
        b[i] = s / l[(i, i)];
    }
    for i in (0..n).rev() {
        let mut s = b[i];
        for k in (i + 1)..n {
            s -= l[(k, i)] * b[k];
        }
        b[i] = s / l[(i, i)];
    }
}

/// True when the leading `n`×`n` block is symmetric to a relative tolerance.
pub(crate) fn is_symmetric(a: &DMatrix<f64>, n: usize, rel: f64) -> bool {
    for j in 0..n {
        for i in (j + 1)..n {
            let (x, y) = (a[(i, j)], a[(j, i)]);
            if (x - y).abs() > rel * (x.abs().max(y.abs())) + 1e-300 {
                return false;
            }
        }
    }
    true
}

/// One-sided (Hestenes) Jacobi SVD of the leading `m`×`r` block of `b`, in place: on return the
/// columns of `b` are B V = U Σ (mutually orthogonal), `v` (leading r×r) is orthogonal and
/// `sigma[j]` is the norm of column j. Works for any m, r (wide blocks give zero columns).
pub(crate) fn jacobi_svd(
    b: &mut DMatrix<f64>,
    m: usize,
    r: usize,
    v: &mut DMatrix<f64>,
    sigma: &mut [f64],
) {
    let ldv = v.nrows();
    let vs = v.as_mut_slice();
    for j in 0..r {
        for (i, x) in vs[j * ldv..j * ldv + r].iter_mut().enumerate() {
            *x = if i == j { 1.0 } else { 0.0 };
        }
    }
    jacobi_sweeps(b, m, r, v, sigma);
}

/// Householder QR of Bᵀ for the leading `m`×`r` block B of `b` with m ≤ r: Bᵀ = Q₁ R, Q = (Q₁ Q₂)
/// orthogonal (r×r, into the leading block of `q`), R upper triangular (m×m, into the leading
/// block of `r_factor`). The columns of Q₁ span B's row space, those of Q₂ its null space, and
/// the minimum-norm solution of B x = y is Q₁ R⁻ᵀ y. `work` (r×m) holds the reflectors.
///
/// Returns a lower bound on B's smallest singular value, 1/‖R⁻¹‖_F (σ_min(B) = σ_min(R) and
/// ‖R⁻¹‖₂ ≤ ‖R⁻¹‖_F), or 0 when a column of the reduction vanished (B does not have full row
/// rank). About a fifth of a Jacobi SVD's work on a 6×7 block, and no iteration.
pub(crate) fn qr_of_transpose(
    b: &DMatrix<f64>,
    m: usize,
    r: usize,
    q: &mut DMatrix<f64>,
    r_factor: &mut DMatrix<f64>,
    work: &mut DMatrix<f64>,
) -> f64 {
    debug_assert!(m <= r);
    // ‖R⁻¹‖_F is formed in a stack buffer (no allocation); a larger block is left to the
    // caller's SVD.
    let mut col = [0.0f64; 16];
    if m > col.len() {
        return 0.0;
    }
    for i in 0..r {
        for k in 0..m {
            work[(i, k)] = b[(k, i)];
        }
    }
    // Reflector k: v = x − α e₁ (stored over column k from row k), H = I − 2vvᵀ/vᵀv.
    for k in 0..m {
        let norm = (k..r)
            .map(|i| work[(i, k)] * work[(i, k)])
            .sum::<f64>()
            .sqrt();
        if !(norm > 0.0) {
            return 0.0;
        }
        let alpha = if work[(k, k)] > 0.0 { -norm } else { norm };
        work[(k, k)] -= alpha;
        let vv: f64 = (k..r).map(|i| work[(i, k)] * work[(i, k)]).sum();
        for j in (k + 1)..m {
            let d: f64 = (k..r).map(|i| work[(i, k)] * work[(i, j)]).sum();
            let f = 2.0 * d / vv;
            for i in k..r {
                work[(i, j)] -= f * work[(i, k)];
            }
            r_factor[(k, j)] = work[(k, j)];
        }
        r_factor[(k, k)] = alpha;
        for j in 0..k {
            r_factor[(k, j)] = 0.0;
        }
        // Stored as a unit vector, so that forming Q needs no per-reflector factor.
        let scale = 1.0 / vv.sqrt();
        for i in k..r {
            work[(i, k)] *= scale;
        }
    }
    // Q = H₀ H₁ ⋯ H_{m−1} I, applied from the last reflector (each acts on rows k.. only).
    for j in 0..r {
        for i in 0..r {
            q[(i, j)] = if i == j { 1.0 } else { 0.0 };
        }
    }
    for k in (0..m).rev() {
        for j in k..r {
            let d: f64 = (k..r).map(|i| work[(i, k)] * q[(i, j)]).sum();
            for i in k..r {
                q[(i, j)] -= 2.0 * d * work[(i, k)];
            }
        }
    }
    // ‖R⁻¹‖_F by columns of R⁻¹: column j = R⁻¹ e_j (zero below row j), by back substitution.
    let mut fro2 = 0.0;
    for j in 0..m {
        col[j] = 1.0 / r_factor[(j, j)];
        for i in (0..j).rev() {
            let mut s = 0.0;
            for l in (i + 1)..=j {
                s += r_factor[(i, l)] * col[l];
            }
            col[i] = -s / r_factor[(i, i)];
        }
        fro2 += col[..=j].iter().map(|x| x * x).sum::<f64>();
    }
    let bound = 1.0 / fro2.sqrt();
    if bound.is_finite() { bound } else { 0.0 }
}

/// [`jacobi_svd`] started from the V already in `v` (leading r×r, e.g. the last cycle's): V is
/// first made orthonormal again (modified Gram-Schmidt, so that round-off cannot build up over
/// cycles) and B replaced by B V, so the sweeps start from nearly orthogonal columns when B
/// changed little. The result meets the same convergence test as from the identity; only the
/// basis chosen within a repeated (or zero) singular value can differ. `work` holds r numbers.
/// Falls back to the identity start if V has lost rank.
pub(crate) fn jacobi_svd_from(
    b: &mut DMatrix<f64>,
    m: usize,
    r: usize,
    v: &mut DMatrix<f64>,
    sigma: &mut [f64],
    work: &mut [f64],
) {
    if !orthonormalize_columns(v, r) {
        jacobi_svd(b, m, r, v, sigma);
        return;
    }
    for i in 0..m {
        for (k, w) in work[..r].iter_mut().enumerate() {
            let mut acc = 0.0;
            for j in 0..r {
                acc += b[(i, j)] * v[(j, k)];
            }
            *w = acc;
        }
        for k in 0..r {
            b[(i, k)] = work[k];
        }
    }
    jacobi_sweeps(b, m, r, v, sigma);
}

/// Modified Gram-Schmidt on the leading r×r block's columns; false if one is (nearly) dependent.
fn orthonormalize_columns(v: &mut DMatrix<f64>, r: usize) -> bool {
    for k in 0..r {
        for p in 0..k {
            let dot: f64 = (0..r).map(|i| v[(i, p)] * v[(i, k)]).sum();
            for i in 0..r {
                v[(i, k)] -= dot * v[(i, p)];
            }
        }
        let norm = (0..r).map(|i| v[(i, k)] * v[(i, k)]).sum::<f64>().sqrt();
        if !(norm > 0.5) {
            return false;
        }
        for i in 0..r {
            v[(i, k)] /= norm;
        }
    }
    true
}

/// The sweeps of [`jacobi_svd`] from the orthogonal V in `v` and the columns B V in `b`.
fn jacobi_sweeps(
    b: &mut DMatrix<f64>,
    m: usize,
    r: usize,
    v: &mut DMatrix<f64>,
    sigma: &mut [f64],
) {
    // Columns as slices of the column-major storage (no bounds checks in the inner loops; the
    // arithmetic, and its order, is the plain loops').
    let (ldb, ldv) = (b.nrows(), v.nrows());
    let b = b.as_mut_slice();
    let v = v.as_mut_slice();
    // A column whose squared norm is below 1e-30 of the block's is numerically zero: it is not
    // rotated against (the plain |γ| ≤ ε√(αβ) test never settles on such a column, whose γ is
    // round-off of the other column, and the sweeps would run to their limit).
    let mut fro2 = 0.0;
    for j in 0..r {
        for x in &b[j * ldb..j * ldb + m] {
            fro2 += x * x;
        }
    }
    let negligible = 1e-30 * fro2;
    // The squared column norms live in `sigma` during the sweeps: recomputed at the start of
    // each sweep (so round-off cannot build up) and updated by each rotation in closed form
    // (α' = α − tγ, β' = β + tγ), which leaves one dot product per pair instead of three.
    for _sweep in 0..40 {
        for (j, n2) in sigma.iter_mut().enumerate().take(r) {
            *n2 = b[j * ldb..j * ldb + m].iter().map(|x| x * x).sum();
        }
        let mut rotated = false;
        for p in 0..r {
            for q in (p + 1)..r {
                let (head, tail) = b.split_at_mut(q * ldb);
                let (bp, bq) = (&mut head[p * ldb..p * ldb + m], &mut tail[..m]);
                let (alpha, beta) = (sigma[p], sigma[q]);
                if alpha.min(beta) <= negligible {
                    continue;
                }
                let mut gamma = 0.0;
                for (x, y) in bp.iter().zip(bq.iter()) {
                    gamma += x * y;
                }
                if gamma == 0.0 || gamma.abs() <= 1e-15 * (alpha * beta).sqrt() {
                    continue;
                }
                rotated = true;
                // √(1 + x²) directly: libm's `hypot` (exact to the last bit) was a fifth of a mode
                // (b) cycle, and here |t| ≤ 1 while |ζ| is capped where ζ² would overflow.
                let zeta = (beta - alpha) / (2.0 * gamma);
                let za = zeta.abs();
                let root = if za < 1e150 {
                    (1.0 + za * za).sqrt()
                } else {
                    za
                };
                let t = zeta.signum() / (za + root);
                let c = 1.0 / (1.0 + t * t).sqrt();
                let s = c * t;
                sigma[p] = alpha - t * gamma;
                sigma[q] = beta + t * gamma;
                for (x, y) in bp.iter_mut().zip(bq.iter_mut()) {
                    let (xv, yv) = (*x, *y);
                    *x = c * xv - s * yv;
                    *y = s * xv + c * yv;
                }
                let (head, tail) = v.split_at_mut(q * ldv);
                let (vp, vq) = (&mut head[p * ldv..p * ldv + r], &mut tail[..r]);
                for (x, y) in vp.iter_mut().zip(vq.iter_mut()) {
                    let (xv, yv) = (*x, *y);
                    *x = c * xv - s * yv;
                    *y = s * xv + c * yv;
                }
            }
        }
        if !rotated {
            break;
        }
    }
    for (j, s) in sigma.iter_mut().enumerate().take(r) {
        let mut acc = 0.0;
        for x in &b[j * ldb..j * ldb + m] {
            acc += x * x;
        }
        *s = acc.sqrt();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cholesky_solves() {
        let a = DMatrix::from_row_slice(3, 3, &[4.0, 2.0, 0.4, 2.0, 5.0, 1.0, 0.4, 1.0, 3.0]);
        let mut l = a.clone();
        assert!(cholesky(&mut l, 3));
        let mut x = [1.0, 2.0, 3.0];
        cholesky_solve(&l, 3, &mut x);
        let r = &a * nalgebra::DVector::from_column_slice(&x);
        for (i, want) in [1.0, 2.0, 3.0].iter().enumerate() {
            assert!((r[i] - want).abs() < 1e-12);
        }
        let mut bad = DMatrix::from_row_slice(2, 2, &[1.0, 2.0, 2.0, 1.0]);
        assert!(!cholesky(&mut bad, 2));
    }

    #[test]
    fn jacobi_svd_matches_nalgebra() {
        let a = DMatrix::from_row_slice(
            2,
            4,
            &[1.0, 2.0, 3.0, 4.0, -1.0, 0.5, 2.0, 0.0], //
        );
        let mut b = a.clone();
        let mut v = DMatrix::zeros(4, 4);
        let mut s = [0.0; 4];
        jacobi_svd(&mut b, 2, 4, &mut v, &mut s);
        let mut got: Vec<f64> = s.to_vec();
        got.sort_by(|x, y| y.partial_cmp(x).unwrap());
        let want = a.clone().svd(false, false).singular_values;
        assert!((got[0] - want[0]).abs() < 1e-12 && (got[1] - want[1]).abs() < 1e-12);
        assert!(got[2] < 1e-12 && got[3] < 1e-12);
        // B V = b
        let bv = &a * &v;
        assert!((bv - b).abs().max() < 1e-12);
        assert!((v.transpose() * &v - DMatrix::identity(4, 4)).abs().max() < 1e-12);
    }

    #[test]
    fn a_warm_start_from_the_last_v_gives_the_same_decomposition() {
        let a = DMatrix::from_fn(6, 7, |i, j| {
            ((i * 7 + j) as f64 * 0.37).sin() + (i == j) as u8 as f64
        });
        let (mut b, mut v, mut s) = (a.clone(), DMatrix::zeros(7, 7), [0.0; 7]);
        jacobi_svd(&mut b, 6, 7, &mut v, &mut s);
        // The next "cycle": B changed a little; start from the last V, slightly non-orthogonal.
        let a2 = a.map(|x| x * (1.0 + 1e-4)) + DMatrix::from_fn(6, 7, |i, j| 1e-5 * (i + j) as f64);
        v[(0, 0)] += 1e-9;
        let (mut b2, mut s2, mut work) = (a2.clone(), [0.0; 7], [0.0; 7]);
        jacobi_svd_from(&mut b2, 6, 7, &mut v, &mut s2, &mut work);
        let (mut b3, mut v3, mut s3) = (a2.clone(), DMatrix::zeros(7, 7), [0.0; 7]);
        jacobi_svd(&mut b3, 6, 7, &mut v3, &mut s3);
        let sorted = |x: [f64; 7]| {
            let mut x = x.to_vec();
            x.sort_by(|p, q| q.partial_cmp(p).unwrap());
            x
        };
        let (w, c) = (sorted(s2), sorted(s3));
        for k in 0..7 {
            assert!(
                (w[k] - c[k]).abs() < 1e-12 * c[0],
                "σ{k}: {} against {}",
                w[k],
                c[k]
            );
        }
        assert!((&a2 * &v - &b2).abs().max() < 1e-12);
        assert!((v.transpose() * &v - DMatrix::identity(7, 7)).abs().max() < 1e-13);
        // The columns of B V are mutually orthogonal (the numerically zero one aside: B has rank 6).
        let g = b2.transpose() * &b2;
        let big = (0..7).map(|p| g[(p, p)]).fold(0.0, f64::max);
        for p in 0..7 {
            for q in 0..p {
                if g[(p, p)].min(g[(q, q)]) <= 1e-24 * big {
                    continue;
                }
                assert!(g[(p, q)].abs() <= 1e-13 * (g[(p, p)] * g[(q, q)]).sqrt());
            }
        }
    }

    #[test]
    fn qr_of_the_transpose_spans_the_row_and_null_spaces_with_a_true_bound() {
        let a = DMatrix::from_fn(6, 7, |i, j| {
            ((i * 7 + j) as f64 * 0.61).cos() + 2.0 * (i == j) as u8 as f64
        });
        let (mut q, mut r, mut w) = (
            DMatrix::zeros(7, 7),
            DMatrix::zeros(6, 6),
            DMatrix::zeros(7, 6),
        );
        let bound = qr_of_transpose(&a, 6, 7, &mut q, &mut r, &mut w);
        assert!((q.transpose() * &q - DMatrix::identity(7, 7)).abs().max() < 1e-14);
        // Bᵀ = Q₁ R, and B annihilates Q₂.
        let q1 = q.columns(0, 6).into_owned();
        assert!((&q1 * &r - a.transpose()).abs().max() < 1e-13);
        assert!((&a * q.column(6)).abs().max() < 1e-13);
        for i in 0..6 {
            for j in 0..i {
                assert_eq!(r[(i, j)], 0.0);
            }
        }
        // σ_min/√6 ≤ bound ≤ σ_min (‖R⁻¹‖₂ ≤ ‖R⁻¹‖_F ≤ √6 ‖R⁻¹‖₂).
        let sigma_min = a.clone().svd(false, false).singular_values.min();
        assert!(
            bound <= sigma_min * (1.0 + 1e-12),
            "{bound} > σ_min = {sigma_min}"
        );
        assert!(bound >= sigma_min / 6f64.sqrt() * (1.0 - 1e-12));
        // A row that repeats another: no full row rank, and a bound at round-off level.
        let mut dep = a.clone();
        let row0 = dep.row(0).into_owned();
        dep.row_mut(5).copy_from(&row0);
        let bound = qr_of_transpose(&dep, 6, 7, &mut q, &mut r, &mut w);
        assert!(bound < 1e-14, "{bound}");
    }
}
