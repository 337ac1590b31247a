//! The checkpoints of the cascade ([`Checkpoint`]): each certifies a level's optimum without
//! solving its QP, exactly (a point is accepted only by [`feasible`] against rows tighter than
//! the level's own, or by the active-set method's KKT conditions), so that a checkpoint never
//! uses up a margin the levels below rely on.
//!
//! solver-bench measures each one (`cargo run --release -p solver-bench`, section
//! "Checkpoints"): how often it is tried and hits on the recordings, and the cycle's time with it
//! left out.

use super::super::hierarchy::fill_kept;
use super::super::limits::Level1Rows;
use super::super::objectives::fill_objective;
use super::super::scaling::tau_from_qdd;
use super::assemble::fill_level_rows;
use super::candidates::{SafetyRow, feasible, hard_candidate, one_sided_candidate};
use super::solver::active_set_steps;
use super::{
    Answer, ClosedFormRow, LevelSpec, Model, Plan, SafetyForm, SlackBound, Stage, TaskForm, Tried,
    Workspace, level_spec, weighted,
};
use crate::export::ClarabelProblem;
use crate::settings::{Checkpoint, Level, Resolution};
use crate::telemetry::LevelStatus;

/// Tries checkpoint `c` on the level `spec`.
pub(super) fn try_one(
    c: Checkpoint,
    m: &Model,
    ws: &mut Workspace,
    plan: &mut Plan,
    spec: &LevelSpec,
) -> Tried {
    let hit = |ok: bool, answer: Answer| {
        if ok {
            Tried::Hit(answer)
        } else {
            Tried::Missed
        }
    };
    match (c, spec.stage) {
        (Checkpoint::HardCandidate, _) => {
            let (prep, scratch) = (&mut ws.prep, &mut ws.scratch);
            let ok = hard_candidate(prep, &scratch.tau, &mut scratch.u, spec.shrink);
            if ok {
                hard_certified(ws, c);
            }
            hit(ok, Answer::Level)
        }
        (Checkpoint::Optimistic, Stage::Level(level)) => {
            let applies = optimistic_applies(plan)
                && match level {
                    Level::Hard => slack_bound(ws, plan) == SlackBound::Zero,
                    _ => {
                        plan.safety == SafetyForm::OneSided
                            && ws.prep.hard.min_violation.iter().all(|&v| v == 0.0)
                    }
                };
            if !applies {
                return Tried::NotApplicable;
            }
            let level1_shrink = plan.margins.box_shrink(1);
            let ok = match plan.resolution {
                Resolution::Strict => optimistic_strict(m, ws, level1_shrink, plan),
                Resolution::Weighted => optimistic_weighted(m, ws, level1_shrink, plan),
            };
            hit(ok, Answer::Cycle)
        }
        (Checkpoint::SafetyCandidate, _) => {
            if plan.safety != SafetyForm::OneSided {
                return Tried::NotApplicable;
            }
            ws.prep.one_sided.min_violation = 0.0;
            let ok = one_sided_candidate(&mut ws.prep, &mut ws.scratch, spec.shrink);
            if ok {
                let record = &mut ws.telemetry.levels[Level::Safety.index()];
                record.status = LevelStatus::FastPath;
                record.checkpoint = Some(c);
            }
            hit(ok, Answer::Level)
        }
        (Checkpoint::ClosedForm, _) => closed_form(ws, plan, spec),
        (Checkpoint::Optimistic, Stage::Weighted) => Tried::NotApplicable,
    }
}

/// Whether the optimistic checkpoint may apply this cycle: strict, the damped task level with
/// nothing but inequalities kept above it; weighted, a level below level 1 (the stages of a
/// weighted cascade down to level 1 alone have no level for it to answer).
fn optimistic_applies(plan: &Plan) -> bool {
    match plan.resolution {
        Resolution::Strict => plan.task == TaskForm::Damped && plan.safety != SafetyForm::Objective,
        Resolution::Weighted => plan.last > Level::Hard,
    }
}

/// What the slacks' lower bounds say of s* (a checkpoint that assumes s* = 0 fails where one is
/// positive); computed at the first need.
fn slack_bound(ws: &Workspace, plan: &mut Plan) -> SlackBound {
    *plan.slack_bound.get_or_insert_with(|| {
        if ws.prep.hard.slack_certainly_positive() {
            SlackBound::Positive
        } else {
            SlackBound::Zero
        }
    })
}

/// Level 1 answered by checkpoint `c` with s* = 0 (`scratch.u` holds its point).
fn hard_certified(ws: &mut Workspace, c: Checkpoint) {
    let hard = &mut ws.prep.hard;
    hard.min_violation.iter_mut().for_each(|v| *v = 0.0);
    let record = &mut ws.telemetry.levels[Level::Hard.index()];
    record.status = LevelStatus::FastPath;
    record.checkpoint = Some(c);
}

/// The closed-form hierarchy from the optimum of the level above (level 2: from q̈ = 0, the
/// cycle's closed form), tested against this level's box and the level-1 rows relaxed by s*
/// alone: it is then the optimum of this level and of every level below.
fn closed_form(ws: &mut Workspace, plan: &Plan, spec: &LevelSpec) -> Tried {
    let last = plan.last;
    let safety_row = match plan.resolution {
        Resolution::Strict => SafetyRow::RelaxedBy(plan.margins.candidate_safety_relax()),
        Resolution::Weighted => SafetyRow::Ignored,
    };
    let first_fast = match spec.stage {
        // `scratch.tau` holds the closed form (see `keep_optimum`).
        Stage::Level(Level::Safety) | Stage::Weighted => spec.stage,
        Stage::Level(Level::Task) => match plan.safety {
            // The closed form from q̈ = 0 again, now with the task level's margins.
            SafetyForm::Inactive => spec.stage,
            // The closed form of levels 3-4 does not depend on the level-2 point: the one
            // already tested at level 2.
            SafetyForm::OneSided => return Tried::NotApplicable,
            // Damped, the task level's optimum is not the closed form's.
            SafetyForm::Objective if plan.task == TaskForm::Damped => {
                return Tried::NotApplicable;
            }
            SafetyForm::Objective => {
                cascade_from_kept(ws, Level::Task, last);
                spec.stage
            }
        },
        Stage::Level(Level::Posture) => {
            let (prep, scratch) = (&ws.prep, &mut ws.scratch);
            prep.scaling.tau_of_u(&scratch.u_kept, &mut scratch.tau);
            if prep.chain.posture_freedom() == 0 {
                // No freedom left below the task: the posture cannot change anything.
                mark_checkpoint(ws, Level::Posture, last, Checkpoint::ClosedForm);
                return Tried::Hit(Answer::Cycle);
            }
            cascade_from_kept(ws, Level::Posture, last);
            spec.stage
        }
        Stage::Level(Level::Hard) => return Tried::NotApplicable,
    };
    if !check_tau(ws, spec.shrink, safety_row) {
        return Tried::Missed;
    }
    let unconstrained = plan.closed_form_row == ClosedFormRow::Met;
    match first_fast {
        Stage::Weighted => {
            ws.telemetry.weighted.status = LevelStatus::FastPath;
            ws.telemetry.weighted.checkpoint = Some(Checkpoint::ClosedForm);
            ws.telemetry.unconstrained = unconstrained;
        }
        Stage::Level(Level::Safety) => {
            // Unconstrained unless the one-sided row had to be imposed (as an equality).
            ws.telemetry.unconstrained = unconstrained;
            mark_checkpoint(ws, Level::Safety, last, Checkpoint::ClosedForm);
            if plan.safety == SafetyForm::Inactive {
                let record = &mut ws.telemetry.levels[Level::Safety.index()];
                record.status = LevelStatus::Inactive;
                record.checkpoint = None;
            }
        }
        Stage::Level(level) => mark_checkpoint(ws, level, last, Checkpoint::ClosedForm),
    }
    Tried::Hit(Answer::Cycle)
}

/// `scratch.tau` = the closed-form hierarchy of the levels `from`..`last` from the kept optimum
/// of the level above.
fn cascade_from_kept(ws: &mut Workspace, from: Level, last: Level) {
    let (prep, scratch) = (&ws.prep, &mut ws.scratch);
    prep.scaling.qdd_of_u(&scratch.u_kept, &mut scratch.qdd);
    prep.cascade(
        from,
        last,
        &mut scratch.qdd,
        &mut scratch.work_rows,
        &mut scratch.work_joints,
    );
    tau_from_qdd(prep, scratch);
}

/// Marks the levels `from`..`last` as answered by checkpoint `c`.
fn mark_checkpoint(ws: &mut Workspace, from: Level, last: Level, c: Checkpoint) {
    for l in Level::ALL {
        if l >= from && l <= last {
            let record = &mut ws.telemetry.levels[l.index()];
            record.status = LevelStatus::FastPath;
            record.checkpoint = Some(c);
        }
    }
}

/// The strict hierarchy in one exact active-set solve of the damped task level, with every
/// level-1 row at level 1's own bound, the box at level 1's (shrunk by `shrink`) and the
/// one-sided safety row unrelaxed (s* = s₂* = 0): if it has a KKT point, that point meets levels
/// 1 and 2 with zero violation, which certifies s* = s₂* = 0; the task level's own problem (with
/// its margins) is then solved from that working set, so the result is the level's optimum as
/// Clarabel would compute it. The posture acts through q̈⁰. False: nothing is changed but the
/// guess.
fn optimistic_strict(m: &Model, ws: &mut Workspace, shrink: f64, plan: &Plan) -> bool {
    let (n, last) = (ws.prep.n, plan.last);
    let prep = &mut ws.prep;
    prep.hard.min_violation.iter_mut().for_each(|v| *v = 0.0);
    prep.one_sided.min_violation = 0.0;
    let kept_rows = m.kept_safety_rows;
    let task_spec = level_spec(m, ws, plan, Stage::Level(Level::Task));
    {
        let prep = &ws.prep;
        let scratch = &mut ws.scratch;
        let qp = ws.solvers.get_mut(ClarabelProblem::Task);
        fill_objective(prep, qp, Level::Task);
        qp.a.fill(0.0);
        fill_kept(prep, qp, 0, kept_rows, 0..0, &scratch.u_kept);
        fill_level_rows(prep, qp, kept_rows, shrink, 0.0, Some(0.0));
        if !qp.solve_active_set(kept_rows, active_set_steps(qp.nv)) {
            return false;
        }
        scratch.u_kept.copy_from_slice(&qp.x()[..n]);
        // Certified (s* = s₂* = 0): now the task level's own problem (the margins of level 3),
        // from the working set just found; should it fail, the certified point stands.
        qp.a.fill(0.0);
        fill_kept(prep, qp, 0, kept_rows, 0..0, &scratch.u_kept);
        let s = &task_spec;
        fill_level_rows(prep, qp, kept_rows, s.shrink, s.row_relax, s.safety_relax);
        if qp.solve_active_set(kept_rows, active_set_steps(qp.nv)) {
            scratch.u_kept.copy_from_slice(&qp.x()[..n]);
        }
    }
    let safety_on = ws.prep.objectives.safety_on;
    let levels = &mut ws.telemetry.levels;
    // Level 1 is answered here only when it was not already (after level 1, from level 2, it
    // keeps its own status: inactive, a fast path or Clarabel).
    let optimistic = Some(Checkpoint::Optimistic);
    if levels[Level::Hard.index()].status == LevelStatus::NotRun {
        levels[Level::Hard.index()].status = LevelStatus::FastPath;
        levels[Level::Hard.index()].checkpoint = optimistic;
    }
    levels[Level::Safety.index()].status = if safety_on {
        levels[Level::Safety.index()].checkpoint = optimistic;
        LevelStatus::FastPath
    } else {
        LevelStatus::Inactive
    };
    levels[Level::Task.index()].status = LevelStatus::FastPath;
    levels[Level::Task.index()].checkpoint = optimistic;
    if last >= Level::Posture {
        levels[Level::Posture.index()].status = LevelStatus::Inactive;
    }
    let scratch = &mut ws.scratch;
    ws.prep.scaling.tau_of_u(&scratch.u_kept, &mut scratch.tau);
    true
}

/// The weighted QP by the exact active-set method with the level-1 rows at level 1's bounds (see
/// [`optimistic_strict`]): a KKT point certifies s* = 0; the weighted QP is then solved with its
/// own margins from that working set.
fn optimistic_weighted(m: &Model, ws: &mut Workspace, shrink: f64, plan: &Plan) -> bool {
    let n = ws.prep.n;
    ws.prep.hard.min_violation.iter_mut().for_each(|v| *v = 0.0);
    let spec = level_spec(m, ws, plan, Stage::Weighted);
    weighted::fill(m, ws, shrink, 0.0, plan.safety_term);
    let qp = ws.solvers.get_mut(ClarabelProblem::Weighted);
    if !qp.solve_active_set(0, active_set_steps(qp.nv)) {
        return false;
    }
    weighted::fill(m, ws, spec.shrink, spec.row_relax, plan.safety_term);
    let qp = ws.solvers.get_mut(ClarabelProblem::Weighted);
    qp.solve_active_set(0, active_set_steps(qp.nv));
    let optimistic = Some(Checkpoint::Optimistic);
    let tel = &mut ws.telemetry;
    tel.levels[Level::Hard.index()].status = LevelStatus::FastPath;
    tel.levels[Level::Hard.index()].checkpoint = optimistic;
    tel.weighted.status = LevelStatus::FastPath;
    tel.weighted.checkpoint = optimistic;
    let scratch = &mut ws.scratch;
    scratch.u_kept.copy_from_slice(&qp.x()[..n]);
    ws.prep.scaling.tau_of_u(&scratch.u_kept, &mut scratch.tau);
    true
}

/// Is `scratch.tau` feasible for a level with box shrink `shrink`, with the level-1 rows relaxed
/// by s* only (tighter than any level's own rows, which add a margin: a point that passes is
/// feasible, hence optimal, for the level, and the margin is never used up)?
fn check_tau(ws: &mut Workspace, shrink: f64, safety: SafetyRow) -> bool {
    let (prep, scratch) = (&ws.prep, &mut ws.scratch);
    prep.scaling.u_of_tau(&scratch.tau, &mut scratch.u)
        && feasible(
            prep,
            &scratch.u,
            shrink,
            Level1Rows::WithMinViolation,
            safety,
        )
}
