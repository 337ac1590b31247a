//! Feasibility checks and candidate points: what lets a level skip its QP.
//!
//! A minimal-violation level (level 1, the one-sided level 2) whose rows some point of the box
//! already meets has optimum 0, whatever the point; a least-squares level whose closed-form
//! optimum meets its rows has that optimum. So a few cheap points are tried against the rows
//! first: the closed form itself, it or τ_prev or h clamped into the box, and the closed form
//! moved onto the rows it violates (a minimum-norm projection). A point is only accepted by the
//! exact test [`feasible`], against rows tighter than the level's own, so a checkpoint never uses
//! up a margin that the levels below rely on.

use super::super::limits::Level1Rows;
use super::super::{Prepared, Scratch};

/// Whether a point is tested against the one-sided safety row.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum SafetyRow {
    /// Not tested.
    Ignored,
    /// Tested (when the row is on) relaxed by s₂* + this much.
    RelaxedBy(f64),
}

/// Does u satisfy the box shrunk by `shrink`, every level-1 row at the bound `rows` names, and
/// the one-sided safety row as `safety` says?
pub(super) fn feasible(
    prep: &Prepared,
    u: &[f64],
    shrink: f64,
    rows: Level1Rows,
    safety: SafetyRow,
) -> bool {
    let row = &prep.one_sided;
    if let SafetyRow::RelaxedBy(relax) = safety
        && row.on
        && !(row.margin(u) >= -(row.min_violation + relax))
    {
        return false;
    }
    prep.scaling.contains(u, shrink) && prep.hard.met_by(u, rows)
}

/// Looks for a point of the box (shrunk by `shrink`) meeting every level-1 row, which certifies
/// s* = 0: the closed-form torque `tau`, then it, τ_prev and h clamped into the box, then the
/// closed-form torque projected onto the rows it violates. True: `u` holds it.
pub(super) fn hard_candidate(prep: &mut Prepared, tau: &[f64], u: &mut [f64], shrink: f64) -> bool {
    for candidate in 0..5 {
        let scaling = &prep.scaling;
        let source: &[f64] = match candidate {
            0 | 1 | 4 => tau,
            2 => &prep.tau_prev,
            _ => &prep.bias,
        };
        let ok = if candidate == 0 {
            scaling.u_of_tau(source, u)
        } else {
            scaling.u_of_tau_lenient(source, u);
            scaling.clamp_u(u, shrink);
            true
        };
        if candidate == 4 {
            prep.hard.project(&prep.scaling, u, shrink, 1e-9);
        }
        if ok && feasible(prep, u, shrink, Level1Rows::Unrelaxed, SafetyRow::Ignored) {
            return true;
        }
    }
    false
}

/// Looks for a point meeting the one-sided safety row and every level-1 constraint (relaxed by
/// s*), which certifies s₂* = 0: the level-1 point, it moved along the (unit) row onto it and
/// clamped, the closed-form torque projected onto the level-1 rows it violates. True:
/// `scratch.u_kept` holds it. Marks nothing.
pub(super) fn one_sided_candidate(prep: &mut Prepared, scratch: &mut Scratch, shrink: f64) -> bool {
    let n = prep.n;
    for candidate in 0..3 {
        match candidate {
            0 => scratch.u_kept.copy_from_slice(&scratch.u_hard),
            1 => {
                let row = &prep.one_sided;
                let margin = row.margin(&scratch.u_hard);
                let step = (-margin).max(0.0) + 1e-9;
                for j in 0..n {
                    scratch.u_kept[j] = scratch.u_hard[j] + step * row.coeffs[j];
                }
                prep.scaling.clamp_u(&mut scratch.u_kept, shrink);
            }
            _ => {
                let scaling = &prep.scaling;
                scaling.u_of_tau_lenient(&scratch.tau_closed_form, &mut scratch.u_kept);
                scaling.clamp_u(&mut scratch.u_kept, shrink);
                prep.hard
                    .project(&prep.scaling, &mut scratch.u_kept, shrink, 1e-9);
            }
        }
        let (rows, safety) = (Level1Rows::WithMinViolation, SafetyRow::RelaxedBy(0.0));
        if feasible(prep, &scratch.u_kept, shrink, rows, safety) {
            return true;
        }
    }
    false
}
