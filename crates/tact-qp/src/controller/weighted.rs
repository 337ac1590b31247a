//! The weighted resolution: level 1, then one QP minimising w_s·r·safety + w_t·task +
//! w_p·posture under the level-1 rows relaxed by s* + σ and the box.
//!
//! Its closed form without inequalities is one Cholesky solve of H q̈ = g. With a one-sided
//! safety row the objective is piecewise quadratic (½w_s·s₂² on the violated side only);
//! exactly one of its two pieces holds at the optimum: the optimum without the safety term if
//! it meets the row, else the optimum with the squared row (which then violates it). When the
//! closed form meets every row it is the optimum and Clarabel is skipped.

use nalgebra::DMatrix;

use super::assemble::{add_least_squares, fill_level_rows, fill_slack_safety_row, scale_objective};
use super::cascade::{Margins, Plan, SafetyForm};
use super::layout::safety_row;
use super::{QpController, SAFETY_ROWS};
use crate::dense::{cholesky, cholesky_solve};
use crate::settings::{Level, LevelSolverKind, Resolution};

/// H and g of the weighted closed form H q̈ = g.
pub(super) struct WeightedClosedForm {
    /// H, then its Cholesky factor.
    pub(super) hessian: DMatrix<f64>,
    pub(super) rhs: Vec<f64>,
}

impl WeightedClosedForm {
    pub(super) fn new(n: usize) -> Self {
        Self {
            hessian: DMatrix::zeros(n, n),
            rhs: vec![0.0; n],
        }
    }
}

/// The weights of this cycle.
#[derive(Debug, Clone, Copy)]
struct LevelWeights {
    /// w_s·r (0 when the safety level is off).
    safety: f64,
    /// w_t (0 when the task is below the lowest level).
    task: f64,
    /// w_p (a tiny multiple when the posture is below the lowest level, to keep H regular).
    posture: f64,
}

impl QpController {
    /// The weighted cascade's plan (level 1, then the weighted QP), after its closed form (into
    /// `scratch.tau` and `scratch.tau_closed_form`).
    pub(super) fn weighted_plan(&mut self) -> Plan {
        let last = self.settings.lowest_level;
        let weights = self.weights_now(last);
        let one_sided_term = self.prep.one_sided.on && weights.safety > 0.0;
        self.weighted_closed_form(weights, !one_sided_term);
        let mut row_imposed = false;
        if one_sided_term && !(self.prep.qdd_safety_margin(&self.scratch.qdd) >= 0.0) {
            self.weighted_closed_form(weights, true);
            row_imposed = true;
        }
        self.tau_from_qdd();
        self.scratch
            .tau_closed_form
            .copy_from_slice(&self.scratch.tau);
        Plan {
            resolution: Resolution::Weighted,
            last,
            margins: Margins::new(&self.settings.tolerances, 2),
            damped: false,
            safety: SafetyForm::Inactive,
            // When no candidate meets every level-1 row, the weighted QP itself is tried first
            // with the level-1 rows at level 1's bounds (the optimistic checkpoint).
            optimistic: self.primary() == LevelSolverKind::ActiveSet && last > Level::Hard,
            row_imposed,
            positive: None,
            one_sided_term,
        }
    }

    /// The weighted QP's data: the objective and the rows: the box shrunk by `shrink`, the
    /// level-1 rows relaxed by s* + `extra`, the one-sided safety row with its slack (in the
    /// objective when `one_sided_term`).
    pub(super) fn fill_weighted(&mut self, shrink: f64, extra: f64, one_sided_term: bool) {
        let n = self.prep.n;
        let weights = self.weights_now(self.settings.lowest_level);
        let (prep, obj) = (&self.prep, &self.prep.objectives);
        let qp = &mut self.solvers.weighted;
        qp.p.fill(0.0);
        qp.q.iter_mut().for_each(|v| *v = 0.0);
        if weights.safety > 0.0 && !prep.one_sided.on {
            add_least_squares(
                qp,
                &obj.safety_rows_u,
                &obj.safety_target_u,
                SAFETY_ROWS,
                weights.safety,
            );
        }
        add_least_squares(
            qp,
            &obj.task_rows_u,
            &obj.task_target_u,
            prep.task_dim,
            weights.task,
        );
        add_least_squares(
            qp,
            &obj.posture_rows_u,
            &obj.posture_target_u,
            n,
            weights.posture,
        );
        if self.safety_slack {
            // ½ w_s (a q̈ − c)² = ½ w_s ν² (coeffs·u − bound)² on the violated side: ½ w_s ν² s².
            let norm = prep.one_sided.norm;
            qp.p[(n, n)] = if one_sided_term {
                weights.safety * norm * norm
            } else {
                weights.posture
            };
        }
        scale_objective(qp);
        qp.a.fill(0.0);
        fill_level_rows(prep, qp, 0, shrink, extra, None);
        if self.safety_slack {
            let row = safety_row(n);
            fill_slack_safety_row(prep, qp, row, 1.0);
            if !one_sided_term {
                // Inactive safety: the slack stays at 0 (vacuous row, ½ w_p s²).
                for j in 0..=n {
                    qp.a[(row, j)] = 0.0;
                }
                qp.b[row] = 1.0;
            }
        }
    }

    /// `scratch.qdd` = argmin of the weighted objective without inequalities, with or without
    /// the safety term (H q̈ = g by Cholesky; q̈ = 0 if H is singular, which w_p > 0 prevents).
    fn weighted_closed_form(&mut self, weights: LevelWeights, with_safety: bool) {
        let prep = &mut self.prep;
        let (n, task_dim, scratch) = (prep.n, prep.task_dim, &mut self.scratch);
        let (obj, mass) = (&prep.objectives, &prep.dynamics.mass);
        let form = &mut prep.weighted;
        let w_safety = if with_safety { weights.safety } else { 0.0 };
        let (w_task, w_posture) = (weights.task, weights.posture);
        let inertia = obj.posture_inertia;
        let (safety_rows, safety_target) = (&obj.safety_rows, &obj.safety_target);
        let (task_rows, task_target) = (&obj.task_rows, &obj.task_target);
        let posture_target = &obj.posture_target;
        for i in 0..n {
            for j in 0..n {
                let mut h = if inertia {
                    w_posture * mass[(i, j)]
                } else if i == j {
                    w_posture
                } else {
                    0.0
                };
                if w_safety > 0.0 {
                    for k in 0..SAFETY_ROWS {
                        h += w_safety * safety_rows[(k, i)] * safety_rows[(k, j)];
                    }
                }
                for k in 0..task_dim {
                    h += w_task * task_rows[(k, i)] * task_rows[(k, j)];
                }
                form.hessian[(i, j)] = h;
            }
            let mut g = if inertia {
                w_posture
                    * (0..n)
                        .map(|j| mass[(i, j)] * posture_target[j])
                        .sum::<f64>()
            } else {
                w_posture * posture_target[i]
            };
            if w_safety > 0.0 {
                for k in 0..SAFETY_ROWS {
                    g += w_safety * safety_rows[(k, i)] * safety_target[k];
                }
            }
            for k in 0..task_dim {
                g += w_task * task_rows[(k, i)] * task_target[k];
            }
            form.rhs[i] = g;
        }
        let qdd = &mut scratch.qdd;
        let mut ok = cholesky(&mut form.hessian, n);
        if ok {
            qdd.copy_from_slice(&form.rhs);
            cholesky_solve(&form.hessian, n, qdd);
            ok = qdd.iter().all(|v| v.is_finite());
        }
        if !ok {
            qdd.iter_mut().for_each(|v| *v = 0.0);
        }
    }

    /// The weights of this cycle.
    fn weights_now(&self, last: Level) -> LevelWeights {
        let w = &self.settings.weights;
        let obj = &self.prep.objectives;
        let safety = if obj.safety_on {
            w.safety * obj.activity
        } else {
            0.0
        };
        let task = if last >= Level::Task { w.task } else { 0.0 };
        let posture = if last >= Level::Posture {
            w.posture
        } else {
            1e-12 * w.posture.max(1.0)
        };
        LevelWeights {
            safety,
            task,
            posture,
        }
    }
}
