//! Level 1 when s* > 0, exactly and without Clarabel where the level's KKT conditions hold.
//!
//! s* is unique (the objective Σ(½s² + s) is strictly convex in s) and the level's point u only
//! has to attain it. The active-set method on the level's QP with a small proximal term
//! δ/2‖u − u_c‖² (strictly convex, so `crate::active` applies) finds the working set, and the
//! level's own QP (δ = 0) is solved on it (`crate::kkt`; where the working rows leave part of u
//! free, a point of the optimal set nearest the proximal point) and accepted only when every KKT
//! condition of the level holds to 1e-9. s* is then taken as the larger of the certified value
//! and the rows' violation at u (as after Clarabel), so u meets every row relaxed by s* exactly.
//!
//! A joint whose two rows conflict (a·u ≤ B⁺ + s and −a·u ≤ B⁻ + s with B⁺ + B⁻ < 0: a joint
//! too fast to stop within its position limit in one step) needs s ≥ −(B⁺ + B⁻)/2 whatever u:
//! then s* > 0 for certain, and the checkpoints that assume s* = 0 are not tried.

use super::super::Prepared;
use super::super::limits::Level1Rows;
use super::candidates::{SafetyRow, feasible};
use crate::qp::DenseQp;

/// Weight δ of the proximal term of the vertex certificate (the objective's slack diagonal is 1): small
/// enough that it does not move the working set off the optimum's (the multipliers are ≥ 1 on
/// the violated rows, δ‖u − u_c‖ ≤ 2δ√n; on the recordings 1e-3 missed a third of the cases that
/// 1e-5 finds), large enough for the active-set path's factorisations.
const PROXIMAL: f64 = 1e-5;
/// Proximal rounds (each centred on the last round's point) before Clarabel.
const PROXIMAL_ROUNDS: usize = 2;
/// ε of the exact KKT solve of the vertex certificate (see `ExactKkt::solve`).
pub(super) const EXACT_PROXIMAL: f64 = 1e-8;
/// Working-set changes of the vertex certificate (from the guess at u = 0, s = 0: the rows and box sides
/// of the vertex the guess lacks, and the rows it has wrong).
const VERTEX_STEPS: usize = 48;

/// s* per slack: the rows' violation at `u` (into `violation`, one per slack), at least the
/// certified slacks `s`, at least 0.
fn set_min_violation(prep: &mut Prepared, u: &[f64], s: &[f64], violation: &mut [f64]) {
    let hard = &mut prep.hard;
    hard.violation(u, violation);
    for k in 0..hard.min_violation.len() {
        hard.min_violation[k] = violation[k].max(s[k]).max(0.0);
    }
    // v − B rounds: where B + s* would round below v, s* grows by the rounding, so that u
    // passes the exact test `v ≤ B + s*` of the levels below.
    hard.cover_rounding(u);
}

/// The vertex certificate's point: `u` = the optimum in `x` (n torques, then the slacks, found
/// by [`minimal_violation_kkt`]) clamped into the box shrunk by `shrink`, s* set from it
/// (`violation`: one entry per slack, scratch). True when the point meets every level-1 row relaxed
/// by s*.
pub(super) fn accept_vertex(
    prep: &mut Prepared,
    x: &[f64],
    u: &mut [f64],
    violation: &mut [f64],
    shrink: f64,
) -> bool {
    let n = prep.n;
    u.copy_from_slice(&x[..n]);
    prep.scaling.clamp_u(u, shrink);
    set_min_violation(prep, u, &x[n..], violation);
    feasible(
        prep,
        u,
        shrink,
        Level1Rows::WithMinViolation,
        SafetyRow::Ignored,
    )
}

/// The vertex certificate on a minimal-violation QP whose data are written (variables u (n), then the
/// slacks; P zero on u): the active-set path with the proximal term from the guess at the origin
/// (each slack's most demanding row at u = 0), centred on u = 0, then the QP's own KKT system on
/// its working set. True: [`DenseQp::x`] is an optimum. `centre` (n) is scratch. The QP's data
/// are as on entry.
pub(super) fn minimal_violation_kkt(qp: &mut DenseQp, n: usize, centre: &mut [f64]) -> bool {
    qp.guess_at_origin(n);
    centre.iter_mut().for_each(|v| *v = 0.0);
    for _ in 0..PROXIMAL_ROUNDS {
        for j in 0..n {
            qp.p[(j, j)] = PROXIMAL;
            qp.q[j] = -PROXIMAL * centre[j];
        }
        let found = qp.solve_active_set(0, VERTEX_STEPS);
        for j in 0..n {
            qp.p[(j, j)] = 0.0;
            qp.q[j] = 0.0;
        }
        if !found {
            return false;
        }
        // Centred on the proximal point, which lies within O(δ) of the optimal set: exact at a
        // vertex, and where the working rows leave u free (the optimum is then a set) a point of
        // that set to a stationarity residual of ε·O(δ).
        centre.copy_from_slice(&qp.x()[..n]);
        if qp.solve_exact_on_guess(0, Some((EXACT_PROXIMAL, centre))) {
            return true;
        }
    }
    false
}
