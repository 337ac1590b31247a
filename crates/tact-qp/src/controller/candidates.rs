//! Feasibility checks and candidate points: what lets a level skip Clarabel.
//!
//! A minimal-violation level (level 1, the one-sided level 2) whose rows some point of the box
//! already meets has optimum 0, whatever the point; a least-squares level whose closed-form
//! optimum meets its rows has that optimum. So a few cheap points are tried against the rows
//! first: the closed form itself, it or τ_prev or h clamped into the box, and the closed form
//! moved onto the rows it violates (a minimum-norm projection). A point is only accepted by the
//! exact test [`Prepared::feasible`], against rows tighter than the level's own, so a fast path
//! never uses up a margin that the levels below rely on.

use nalgebra::DMatrix;

use super::QpController;
use super::prepare::Prepared;
use crate::dense::{cholesky, cholesky_solve};

/// The bound a point is tested against on the level-1 rows.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Level1Rows {
    /// Their own (tightened) bounds: s = 0.
    Unrelaxed,
    /// Relaxed by this cycle's minimal violation s*.
    WithMinViolation,
}

/// Whether a point is tested against the one-sided safety row.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum SafetyRow {
    /// Not tested.
    Ignored,
    /// Tested (when the row is on) relaxed by s₂* + this much.
    RelaxedBy(f64),
}

/// Candidate sources and the projection's scratch.
pub(super) struct CandidateScratch {
    /// Copies of τ_prev and h.
    pub(super) tau_prev: Vec<f64>,
    pub(super) bias: Vec<f64>,
    /// The rows a point violates, their Gram matrix and the violations (one row each).
    violated_rows: DMatrix<f64>,
    violated_gram: DMatrix<f64>,
    violated_residual: Vec<f64>,
}

impl CandidateScratch {
    pub(super) fn new(n: usize) -> Self {
        let rows = 2 * n + 1;
        Self {
            tau_prev: vec![0.0; n],
            bias: vec![0.0; n],
            violated_rows: DMatrix::zeros(rows, n),
            violated_gram: DMatrix::zeros(rows, rows),
            violated_residual: vec![0.0; rows],
        }
    }
}

impl Prepared {
    /// Does u satisfy the box shrunk by `shrink`, every level-1 row at the bound `rows` names,
    /// and the one-sided safety row as `safety` says?
    pub(super) fn feasible(
        &self,
        u: &[f64],
        shrink: f64,
        rows: Level1Rows,
        safety: SafetyRow,
    ) -> bool {
        let n = self.n;
        let (scaling, hard, row) = (&self.scaling, &self.hard, &self.one_sided);
        if let SafetyRow::RelaxedBy(relax) = safety
            && row.on
            && !(row.margin(u) >= -(row.min_violation + relax))
        {
            return false;
        }
        for i in 0..n {
            if scaling.half_width[i] == 0.0 {
                continue;
            }
            if scaling.u_hi[i].is_finite() && u[i] > scaling.u_hi[i] - shrink {
                return false;
            }
            if scaling.u_lo[i].is_finite() && u[i] < scaling.u_lo[i] + shrink {
                return false;
            }
        }
        for r in 0..hard.count() {
            if !hard.enabled[r] {
                continue;
            }
            let mut v = 0.0;
            for j in 0..n {
                v += hard.coeffs[(r, j)] * u[j];
            }
            let mut bound = hard.bounds[r] + hard.bound_offset;
            if rows == Level1Rows::WithMinViolation {
                bound += hard.min_violation[hard.slack_of(r)];
            }
            if !(v <= bound) {
                return false;
            }
        }
        true
    }

    /// Moves u onto the level-1 rows it violates (minimum-norm correction, rows aimed at
    /// `target` inside their bound), then clamps into the box; two passes. A heuristic that only
    /// produces a candidate point; feasibility is checked by the caller.
    pub(super) fn project_rows(&mut self, u: &mut [f64], shrink: f64, target: f64) {
        let n = self.n;
        let (hard, scaling, work) = (&self.hard, &self.scaling, &mut self.candidates);
        for _pass in 0..2 {
            let mut k = 0;
            for r in 0..hard.count() {
                if !hard.enabled[r] {
                    continue;
                }
                let mut v = -(hard.bounds[r] + hard.bound_offset);
                for j in 0..n {
                    v += hard.coeffs[(r, j)] * u[j];
                }
                if v > -target {
                    for j in 0..n {
                        work.violated_rows[(k, j)] = hard.coeffs[(r, j)];
                    }
                    work.violated_residual[k] = v + target;
                    k += 1;
                }
            }
            if k == 0 {
                return;
            }
            for a in 0..k {
                for b in 0..k {
                    let mut g = if a == b { 1e-12 } else { 0.0 };
                    for j in 0..n {
                        g += work.violated_rows[(a, j)] * work.violated_rows[(b, j)];
                    }
                    work.violated_gram[(a, b)] = g;
                }
            }
            if !cholesky(&mut work.violated_gram, k) {
                return;
            }
            cholesky_solve(&work.violated_gram, k, &mut work.violated_residual[..k]);
            for j in 0..n {
                let mut d = 0.0;
                for a in 0..k {
                    d += work.violated_rows[(a, j)] * work.violated_residual[a];
                }
                u[j] -= d;
            }
            scaling.clamp_u(u, shrink);
        }
    }

    /// Looks for a point of the box (shrunk by `shrink`) meeting every level-1 row, which
    /// certifies s* = 0: the closed-form torque `tau`, then it, τ_prev and h clamped into the
    /// box, then the closed-form torque projected onto the rows it violates. True: `u` holds it.
    pub(super) fn hard_candidate(&mut self, tau: &[f64], u: &mut [f64], shrink: f64) -> bool {
        for candidate in 0..5 {
            let scaling = &self.scaling;
            let source: &[f64] = match candidate {
                0 | 1 | 4 => tau,
                2 => &self.candidates.tau_prev,
                _ => &self.candidates.bias,
            };
            let ok = if candidate == 0 {
                scaling.u_of_tau(source, u)
            } else {
                scaling.u_of_tau_lenient(source, u);
                scaling.clamp_u(u, shrink);
                true
            };
            if candidate == 4 {
                self.project_rows(u, shrink, 1e-9);
            }
            if ok && self.feasible(u, shrink, Level1Rows::Unrelaxed, SafetyRow::Ignored) {
                return true;
            }
        }
        false
    }
}

impl QpController {
    /// Looks for a point meeting the one-sided safety row and every level-1 constraint (relaxed
    /// by s*), which certifies s₂* = 0: the level-1 point, it moved along the (unit) row onto
    /// it and clamped, the closed-form torque projected onto the level-1 rows it violates.
    /// True: `scratch.u_kept` holds it. Marks nothing.
    pub(super) fn one_sided_candidate(&mut self, shrink: f64) -> bool {
        let n = self.prep.n;
        let (prep, scratch) = (&mut self.prep, &mut self.scratch);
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
                    prep.project_rows(&mut scratch.u_kept, shrink, 1e-9);
                }
            }
            let (rows, safety) = (Level1Rows::WithMinViolation, SafetyRow::RelaxedBy(0.0));
            if prep.feasible(&scratch.u_kept, shrink, rows, safety) {
                return true;
            }
        }
        false
    }
}
