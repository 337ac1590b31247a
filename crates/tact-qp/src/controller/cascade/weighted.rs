//! The weighted resolution: level 1, then one QP minimising w_s·r·safety + w_t·task +
//! w_p·posture under the level-1 rows relaxed by s* + σ and the box.
//!
//! Its closed form without inequalities is one Cholesky solve of H q̈ = g. With a one-sided
//! safety row the objective is piecewise quadratic (½w_s·s₂² on the violated side only);
//! exactly one of its two pieces holds at the optimum: the optimum without the safety term if
//! it meets the row, else the optimum with the squared row (which then violates it). When the
//! closed form meets every row it is the optimum and Clarabel is skipped.

use nalgebra::DMatrix;

use super::super::layout::safety_row;
use super::super::objectives::Objectives;
use super::super::objectives::fill_weighted_objective;
use super::super::scaling::tau_from_qdd;
use super::super::{Prepared, SAFETY_ROWS};
use super::assemble::{fill_level_rows, fill_slack_safety_row};
use super::{ClosedFormRow, Margins, Model, Plan, SafetyForm, SafetyTerm, TaskForm, Workspace};
use crate::dense::{cholesky, cholesky_solve};
use crate::export::ClarabelProblem;
use crate::settings::{Level, PostureMetric, Resolution, Weights};

/// H and g of the weighted closed form H q̈ = g.
pub(super) struct WeightedClosedForm {
    /// H, then its Cholesky factor.
    hessian: DMatrix<f64>,
    rhs: Vec<f64>,
}

impl WeightedClosedForm {
    pub(super) fn new(n: usize) -> Self {
        Self {
            hessian: DMatrix::zeros(n, n),
            rhs: vec![0.0; n],
        }
    }
}

/// Whether the weighted closed form includes the safety residual.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum SafetyResidual {
    /// w_s·r·½‖safety residual‖² (as a square on both sides).
    Included,
    /// Left out.
    LeftOut,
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

/// The weighted cascade's plan (level 1, then the weighted QP), after its closed form (into
/// `scratch.tau` and `scratch.tau_closed_form`).
pub(super) fn plan(m: &Model, ws: &mut Workspace) -> Plan {
    let last = m.settings.lowest_level;
    let weights = LevelWeights::now(&m.settings.weights, &ws.prep.objectives, last);
    let safety_term = if ws.prep.one_sided.on && weights.safety > 0.0 {
        SafetyTerm::InObjective
    } else {
        SafetyTerm::Absent
    };
    // A one-sided term is first left out (see the module docs): the optimum without it is the
    // optimum if it meets the row.
    let first = match safety_term {
        SafetyTerm::InObjective => SafetyResidual::LeftOut,
        SafetyTerm::Absent => SafetyResidual::Included,
    };
    let (prep, scratch) = (&ws.prep, &mut ws.scratch);
    let form = &mut ws.cascade.weighted;
    form.solve(prep, weights, first, &mut scratch.qdd);
    let mut closed_form_row = ClosedFormRow::Met;
    if safety_term == SafetyTerm::InObjective && !(prep.qdd_safety_margin(&scratch.qdd) >= 0.0) {
        form.solve(prep, weights, SafetyResidual::Included, &mut scratch.qdd);
        closed_form_row = ClosedFormRow::Imposed;
    }
    tau_from_qdd(prep, scratch);
    scratch.tau_closed_form.copy_from_slice(&scratch.tau);
    Plan {
        resolution: Resolution::Weighted,
        last,
        margins: Margins::new(&m.settings.tolerances, 2),
        task: TaskForm::Plain,
        safety: SafetyForm::Inactive,
        closed_form_row,
        slack_bound: None,
        safety_term,
    }
}

/// The weighted QP's data: the objective and the rows: the box shrunk by `shrink`, the level-1
/// rows relaxed by s* + `extra`, the one-sided safety row with its slack (in the objective as
/// `term` says).
pub(super) fn fill(m: &Model, ws: &mut Workspace, shrink: f64, extra: f64, term: SafetyTerm) {
    let prep = &ws.prep;
    let n = prep.n;
    let weights = LevelWeights::now(
        &m.settings.weights,
        &prep.objectives,
        m.settings.lowest_level,
    );
    let qp = ws.solvers.get_mut(ClarabelProblem::Weighted);
    let slack = m.one_sided_safety();
    // ½ w_s (a q̈ − c)² = ½ w_s ν² (coeffs·u − bound)² on the violated side: ½ w_s ν² s².
    let norm = prep.one_sided.norm;
    let slack_weight = slack.then_some(match term {
        SafetyTerm::InObjective => weights.safety * norm * norm,
        SafetyTerm::Absent => weights.posture,
    });
    let w = (weights.safety, weights.task, weights.posture);
    fill_weighted_objective(prep, qp, w, slack_weight);
    qp.a.fill(0.0);
    fill_level_rows(prep, qp, 0, shrink, extra, None);
    if slack {
        let row = safety_row(n, prep.hard.points());
        fill_slack_safety_row(prep, qp, row, 1.0);
        if term == SafetyTerm::Absent {
            // Inactive safety: the slack stays at 0 (vacuous row, ½ w_p s²).
            for j in 0..=n {
                qp.a[(row, j)] = 0.0;
            }
            qp.b[row] = 1.0;
        }
    }
}

impl WeightedClosedForm {
    /// `qdd` = argmin of the weighted objective without inequalities, with or without the
    /// safety term (H q̈ = g by Cholesky; q̈ = 0 if H is singular, which w_p > 0 prevents).
    fn solve(
        &mut self,
        prep: &Prepared,
        weights: LevelWeights,
        safety: SafetyResidual,
        qdd: &mut [f64],
    ) {
        let (n, task_dim) = (prep.n, prep.task_dim);
        let (obj, mass) = (&prep.objectives, &prep.dynamics.mass);
        let w_safety = match safety {
            SafetyResidual::Included => weights.safety,
            SafetyResidual::LeftOut => 0.0,
        };
        let (w_task, w_posture) = (weights.task, weights.posture);
        let inertia = obj.posture_metric == PostureMetric::Inertia;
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
                self.hessian[(i, j)] = h;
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
            self.rhs[i] = g;
        }
        let mut ok = cholesky(&mut self.hessian, n);
        if ok {
            qdd.copy_from_slice(&self.rhs);
            cholesky_solve(&self.hessian, n, qdd);
            ok = qdd.iter().all(|v| v.is_finite());
        }
        if !ok {
            qdd.iter_mut().for_each(|v| *v = 0.0);
        }
    }
}

impl LevelWeights {
    /// The weights of this cycle.
    fn now(w: &Weights, obj: &Objectives, last: Level) -> Self {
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
