//! A level's QP, once its checkpoints missed: written from its [`LevelSpec`] (the objective,
//! the kept optimum of the levels above, the rows with the level's margins) and solved by the
//! primary solver, Clarabel where the primary does not settle it.

use super::super::Workspace;
use super::super::hierarchy::fill_kept;
use super::super::layout::safety_row;
use super::super::objectives::fill_objective;
use super::assemble::{fill_level_rows, fill_slack_safety_row};
use super::solver::{QpForm, Slot, SolveRun, solve_level};
use super::{Answer, LevelSpec, Model, Plan, SafetyForm, Stage, hard, weighted};
use crate::export::ClarabelProblem;
use crate::settings::Level;
use crate::telemetry::{FallbackKind, LevelStatus};

/// Solves the level's QP. On return its optimum is in `scratch.u` (level 1) or
/// `scratch.u_kept`.
pub(super) fn solve(
    m: &Model,
    ws: &mut Workspace,
    plan: &Plan,
    spec: &LevelSpec,
) -> Result<Answer, FallbackKind> {
    let n = ws.prep.n;
    let primary = m.primary();
    let (slot, form) = match (spec.stage, spec.form) {
        (Stage::Level(Level::Hard), _) => return hard::solve(m, ws, spec.shrink),
        (Stage::Level(level), None) => {
            ws.telemetry.levels[level.index()].status = LevelStatus::Inactive;
            return Ok(Answer::Level);
        }
        (Stage::Level(level), Some(form)) => (Slot::Level(level), form),
        (Stage::Weighted, form) => {
            weighted::fill(m, ws, spec.shrink, spec.row_relax, plan.safety_term);
            (
                Slot::Weighted,
                form.unwrap_or(QpForm::LeastSquares { kept: 0 }),
            )
        }
    };
    let one_sided =
        plan.safety == SafetyForm::OneSided && spec.stage == Stage::Level(Level::Safety);
    let (prep, scratch) = (&mut ws.prep, &mut ws.scratch);
    let qp = ws.solvers.get_mut(match spec.stage {
        Stage::Weighted => ClarabelProblem::Weighted,
        Stage::Level(Level::Safety) => ClarabelProblem::Safety,
        Stage::Level(Level::Task) => ClarabelProblem::Task,
        Stage::Level(_) => ClarabelProblem::Posture,
    });
    if one_sided {
        // min ½s₂² + s₂ over (u, s₂): the row with its slack, every level-1 row relaxed.
        prep.one_sided.min_violation = 0.0;
        qp.p.fill(0.0);
        qp.q.iter_mut().for_each(|v| *v = 0.0);
        qp.p[(n, n)] = 1.0;
        qp.q[n] = 1.0;
        qp.a.fill(0.0);
        fill_level_rows(prep, qp, 0, spec.shrink, spec.row_relax, None);
        fill_slack_safety_row(prep, qp, safety_row(n, prep.hard.points()), 1.0);
    } else if let Slot::Level(level) = slot {
        fill_objective(prep, qp, level);
        qp.a.fill(0.0);
        let (rows, cols) = (spec.kept_rows, spec.kept_cols);
        fill_kept(prep, qp, 0, rows, 0..cols, &scratch.u_kept);
        let relax = (spec.row_relax, spec.safety_relax);
        fill_level_rows(prep, qp, rows, spec.shrink, relax.0, relax.1);
    }
    let mut run = SolveRun::new(m, &mut ws.telemetry, slot, &mut scratch.work_joints);
    solve_level(primary, qp, form, &mut run)?;
    let x = qp.x();
    scratch.u_kept.copy_from_slice(&x[..n]);
    if one_sided {
        let margin = prep.one_sided.margin(&scratch.u_kept);
        prep.one_sided.min_violation = x[n].max(-margin).max(0.0);
    }
    debug_assert!(!matches!(form, QpForm::MinViolation { .. }) || one_sided);
    Ok(Answer::Level)
}
