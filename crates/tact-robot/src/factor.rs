//! The factorisation M = Lᵀ D L of the mass matrix that exploits the tree's sparsity (Featherstone's
//! LTDL, *Rigid Body Dynamics Algorithms* §6.5; MuJoCo's `mj_factorM` computes the same), and solves
//! with it.
//!
//! L is unit lower triangular with L_ij ≠ 0 only where dof j is an ancestor of dof i, the pattern of
//! M itself: processed from the last dof to the first, the factorisation creates no fill-in, and
//! every loop walks the dof-parent chain λ (for a serial chain it is the dense factorisation, in
//! n³/6 multiply-adds). No square roots; the solves multiply by the stored 1/D.
//!
//! ```
//! use tact_robot::{crba, factor, wam, RobotData};
//! let model = wam::model().unwrap();
//! let mut data = RobotData::new(&model);
//! let m = crba::mass_matrix(&model, &mut data, &[0.3, 0.8, -0.5, 1.57, 0.4, -0.7, 0.2]).clone();
//! assert!(factor::factor_mass_matrix(&model, &mut data));
//! let v = [1.0, -2.0, 0.5, 0.0, 3.0, -1.0, 0.25];
//! let mut x: Vec<f64> = (0..7).map(|i| (0..7).map(|j| m[(i, j)] * v[j]).sum()).collect();
//! factor::solve(&data, &mut x); // x = M⁻¹ (M v)
//! assert!(x.iter().zip(&v).all(|(a, b)| (a - b).abs() < 1e-10));
//! ```
use crate::data::RobotData;
use crate::model::{NONE, RobotModel};

/// Factors the mass matrix of the last [`crate::crba`] call, M = Lᵀ D L, into `data`. False (and
/// [`solve`] then gives NaN) if M is not positive definite or not finite.
pub fn factor_mass_matrix(model: &RobotModel, data: &mut RobotData) -> bool {
    let n = model.dof_count();
    debug_assert_eq!(data.mass_matrix.nrows(), n, "data of another model");
    // M is exactly symmetric (the CRBA writes both halves), so its column-major storage is also
    // its row-major one.
    let h = &mut data.factor;
    h.copy_from_slice(data.mass_matrix.as_slice());
    let lambda = &data.dof_parent;
    let d_inv = &mut data.factor_diagonal_inverse;
    if data.chain {
        let ok = chain_ltdl(h, n, d_inv);
        data.factor_valid = ok;
        return ok;
    }
    let mut ok = true;
    for k in (0..n).rev() {
        let d = h[k * n + k];
        if !(d > 0.0 && d.is_finite()) {
            ok = false;
            break;
        }
        let inv = 1.0 / d;
        d_inv[k] = inv;
        let (rows_above, rest) = h.split_at_mut(k * n);
        let row_k = &mut rest[..n];
        {
            let mut i = lambda[k];
            while i != NONE {
                let a = row_k[i] * inv;
                // Row i, columns i and its ancestors, minus a × row k there.
                let row_i = &mut rows_above[i * n..(i + 1) * n];
                let mut j = i;
                while j != NONE {
                    row_i[j] -= row_k[j] * a;
                    j = lambda[j];
                }
                row_k[i] = a;
                i = lambda[i];
            }
        }
    }
    data.factor_valid = ok;
    ok
}

/// The LTDL of a chain (every dof an ancestor of the next: the dense case), two steps at a time:
/// steps k and k − 1 update each row above them in one pass, which halves the short loops.
fn chain_ltdl(h: &mut [f64], n: usize, d_inv: &mut [f64]) -> bool {
    let pivot = |d: f64| (d > 0.0 && d.is_finite()).then(|| 1.0 / d);
    let mut k = n;
    while k >= 2 {
        let (ka, kb) = (k - 1, k - 2);
        let (rows_below_a, rest) = h.split_at_mut(ka * n);
        let row_a = &mut rest[..n];
        let (rows_above, rest) = rows_below_a.split_at_mut(kb * n);
        let row_b = &mut rest[..n];
        // Step ka: its pivot, and its update of row kb.
        let Some(ia) = pivot(row_a[ka]) else {
            return false;
        };
        d_inv[ka] = ia;
        let r = row_a[kb];
        let f = r * ia;
        // The next pivot is on the critical path: r² is ready before 1/d.
        row_b[kb] -= (r * r) * ia;
        for (x, y) in row_b[..kb].iter_mut().zip(&row_a[..kb]) {
            *x -= y * f;
        }
        row_a[kb] = f;
        let Some(ib) = pivot(row_b[kb]) else {
            return false;
        };
        d_inv[kb] = ib;
        // Steps ka and kb on every row i < kb.
        for (i, row_i) in rows_above.chunks_exact_mut(n).enumerate().rev() {
            let (ra, rb) = (row_a[i], row_b[i]);
            let (fa, fb) = (ra * ia, rb * ib);
            let row_i = &mut row_i[..=i];
            row_i[i] -= (ra * ra) * ia + (rb * rb) * ib;
            for ((x, ya), yb) in row_i[..i].iter_mut().zip(&row_a[..i]).zip(&row_b[..i]) {
                *x -= ya * fa + yb * fb;
            }
            row_a[i] = fa;
            row_b[i] = fb;
        }
        k -= 2;
    }
    if k == 1 {
        let Some(i0) = pivot(h[0]) else {
            return false;
        };
        d_inv[0] = i0;
    }
    true
}

/// Solves M x = b in place (`x` holds b on entry) with the factor of the last
/// [`factor_mass_matrix`]: Lᵀ y = b, then D⁻¹, then L x = D⁻¹ y. All NaN if that factorisation
/// failed or none was made since the last mass matrix.
pub fn solve(data: &RobotData, x: &mut [f64]) {
    let n = data.factor_diagonal_inverse.len();
    assert_eq!(x.len(), n, "right-hand side of the wrong length");
    if !data.factor_valid {
        x.fill(f64::NAN);
        return;
    }
    transposed_unit_solve(data, x);
    for (v, d) in x.iter_mut().zip(&data.factor_diagonal_inverse) {
        *v *= d;
    }
    let (h, lambda) = (&data.factor, &data.dof_parent);
    for i in 0..n {
        let row = &h[i * n..(i + 1) * n];
        let mut s = x[i];
        if data.chain {
            s -= row[..i]
                .iter()
                .zip(&x[..i])
                .map(|(l, v)| l * v)
                .sum::<f64>();
        } else {
            let mut j = lambda[i];
            while j != NONE {
                s -= row[j] * x[j];
                j = lambda[j];
            }
        }
        x[i] = s;
    }
}

/// y = D^(−1/2) L⁻ᵀ b in place: with M = Uᵀ U, U = D^(1/2) L, this is U⁻ᵀ b, so that for any B,
/// Bᵀ M⁻¹ B = Yᵀ Y (how an operational-space inertia J M⁻¹ Jᵀ is formed from J's columns). All NaN
/// if no valid factorisation is there, as for [`solve`].
pub fn half_solve(data: &RobotData, x: &mut [f64]) {
    let n = data.factor_diagonal_inverse.len();
    assert_eq!(x.len(), n, "right-hand side of the wrong length");
    if !data.factor_valid {
        x.fill(f64::NAN);
        return;
    }
    transposed_unit_solve(data, x);
    for (v, d) in x.iter_mut().zip(&data.factor_diagonal_inverse) {
        *v *= d.sqrt();
    }
}

/// Whether the last [`factor_mass_matrix`] succeeded and still belongs to the current mass matrix.
pub fn is_factored(data: &RobotData) -> bool {
    data.factor_valid
}

/// Lᵀ y = b in place, L unit lower triangular in the tree pattern: the leaves first.
#[inline]
fn transposed_unit_solve(data: &RobotData, x: &mut [f64]) {
    let (h, lambda) = (&data.factor, &data.dof_parent);
    let n = x.len();
    for i in (0..n).rev() {
        let row = &h[i * n..(i + 1) * n];
        let (head, tail) = x.split_at_mut(i);
        let xi = tail[0];
        if data.chain {
            for (v, l) in head.iter_mut().zip(&row[..i]) {
                *v -= l * xi;
            }
        } else {
            let mut j = lambda[i];
            while j != NONE {
                head[j] -= row[j] * xi;
                j = lambda[j];
            }
        }
    }
}
