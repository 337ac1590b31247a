//! The checkpoints of the cascade ([`Checkpoint`]): each certifies a level's optimum without
//! solving its QP, exactly (a point is accepted only by [`Prepared::feasible`] against rows
//! tighter than the level's own, or by the active-set method's KKT conditions), so that a
//! checkpoint never uses up a margin the levels below rely on.
//!
//! solver-bench measures each one (`cargo run --release -p solver-bench`, section
//! "Checkpoints"): how often it is tried and hits on the recordings, and the cycle's time with it
//! left out.

use super::QpController;
use super::assemble::{fill_kept, fill_level_rows, fill_objective};
use super::candidates::{Level1Rows, SafetyRow};
use super::cascade::{Answer, LevelSpec, Plan, SafetyForm, Stage, Tried};
use super::solver::active_set_steps;
use crate::settings::{Checkpoint, Level, Resolution};
use crate::telemetry::LevelStatus;

impl QpController {
    /// Tries checkpoint `c` on the level `spec`.
    pub(super) fn try_checkpoint(
        &mut self,
        c: Checkpoint,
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
                let (prep, scratch) = (&mut self.prep, &mut self.scratch);
                let ok = prep.hard_candidate(&scratch.tau, &mut scratch.u, spec.shrink);
                if ok {
                    self.hard_certified(c);
                }
                hit(ok, Answer::Level)
            }
            (Checkpoint::Optimistic, Stage::Level(level)) => {
                let applies = plan.optimistic
                    && match level {
                        Level::Hard => !self.slack_positive(plan),
                        _ => {
                            plan.safety == SafetyForm::OneSided
                                && self.prep.hard.min_violation.iter().all(|&v| v == 0.0)
                        }
                    };
                if !applies {
                    return Tried::NotApplicable;
                }
                let level1_shrink = plan.margins.box_shrink(1);
                let ok = match plan.resolution {
                    Resolution::Strict => self.optimistic_strict(level1_shrink, plan),
                    Resolution::Weighted => self.optimistic_weighted(level1_shrink, plan),
                };
                hit(ok, Answer::Cycle)
            }
            (Checkpoint::SafetyCandidate, _) => {
                if plan.safety != SafetyForm::OneSided {
                    return Tried::NotApplicable;
                }
                self.prep.one_sided.min_violation = 0.0;
                let ok = self.one_sided_candidate(spec.shrink);
                if ok {
                    let record = &mut self.telemetry.levels[Level::Safety.index()];
                    record.status = LevelStatus::FastPath;
                    record.checkpoint = Some(c);
                }
                hit(ok, Answer::Level)
            }
            (Checkpoint::ClosedForm, _) => self.closed_form_checkpoint(plan, spec),
            (Checkpoint::Optimistic, Stage::Weighted) => Tried::NotApplicable,
        }
    }

    /// Whether some slack's lower bound is > 0 (s* > 0 for certain: a checkpoint that assumes
    /// s* = 0 would fail).
    fn slack_positive(&mut self, plan: &mut Plan) -> bool {
        *plan
            .positive
            .get_or_insert_with(|| self.prep.slack_lower_bounds())
    }

    /// Level 1 answered by checkpoint `c` with s* = 0 (`scratch.u` holds its point).
    fn hard_certified(&mut self, c: Checkpoint) {
        let hard = &mut self.prep.hard;
        hard.min_violation.iter_mut().for_each(|v| *v = 0.0);
        let record = &mut self.telemetry.levels[Level::Hard.index()];
        record.status = LevelStatus::FastPath;
        record.checkpoint = Some(c);
    }

    /// The closed-form hierarchy from the optimum of the level above (level 2: from q̈ = 0, the
    /// cycle's closed form), tested against this level's box and the level-1 rows relaxed by s*
    /// alone: it is then the optimum of this level and of every level below.
    fn closed_form_checkpoint(&mut self, plan: &Plan, spec: &LevelSpec) -> Tried {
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
                SafetyForm::Objective if plan.damped => return Tried::NotApplicable,
                SafetyForm::Objective => {
                    self.cascade_from_kept(Level::Task, last);
                    spec.stage
                }
            },
            Stage::Level(Level::Posture) => {
                let (prep, scratch) = (&self.prep, &mut self.scratch);
                prep.scaling.tau_of_u(&scratch.u_kept, &mut scratch.tau);
                if prep.chain.task.null_dim == 0 {
                    // No freedom left below the task: the posture cannot change anything.
                    self.mark_checkpoint(Level::Posture, last, Checkpoint::ClosedForm);
                    return Tried::Hit(Answer::Cycle);
                }
                self.cascade_from_kept(Level::Posture, last);
                spec.stage
            }
            Stage::Level(Level::Hard) => return Tried::NotApplicable,
        };
        if !self.check_tau(spec.shrink, safety_row) {
            return Tried::Missed;
        }
        match first_fast {
            Stage::Weighted => {
                self.telemetry.weighted.status = LevelStatus::FastPath;
                self.telemetry.weighted.checkpoint = Some(Checkpoint::ClosedForm);
                self.telemetry.unconstrained = !plan.row_imposed;
            }
            Stage::Level(Level::Safety) => {
                // Unconstrained unless the one-sided row had to be imposed (as an equality).
                self.telemetry.unconstrained = !plan.row_imposed;
                self.mark_checkpoint(Level::Safety, last, Checkpoint::ClosedForm);
                if plan.safety == SafetyForm::Inactive {
                    let record = &mut self.telemetry.levels[Level::Safety.index()];
                    record.status = LevelStatus::Inactive;
                    record.checkpoint = None;
                }
            }
            Stage::Level(level) => self.mark_checkpoint(level, last, Checkpoint::ClosedForm),
        }
        Tried::Hit(Answer::Cycle)
    }

    /// `scratch.tau` = the closed-form hierarchy of the levels `from`..`last` from the kept
    /// optimum of the level above.
    fn cascade_from_kept(&mut self, from: Level, last: Level) {
        let (prep, scratch) = (&self.prep, &mut self.scratch);
        prep.scaling.qdd_of_u(&scratch.u_kept, &mut scratch.qdd);
        prep.cascade(
            from,
            last,
            &mut scratch.qdd,
            &mut scratch.work_rows,
            &mut scratch.work_joints,
        );
        self.tau_from_qdd();
    }

    /// Marks the levels `from`..`last` as answered by checkpoint `c`.
    fn mark_checkpoint(&mut self, from: Level, last: Level, c: Checkpoint) {
        for l in Level::ALL {
            if l >= from && l <= last {
                let record = &mut self.telemetry.levels[l.index()];
                record.status = LevelStatus::FastPath;
                record.checkpoint = Some(c);
            }
        }
    }

    /// The strict hierarchy in one exact active-set solve of the damped task level, with every
    /// level-1 row at level 1's own bound, the box at level 1's (shrunk by `shrink`) and the
    /// one-sided safety row unrelaxed (s* = s₂* = 0): if it has a KKT point, that point meets
    /// levels 1 and 2 with zero violation, which certifies s* = s₂* = 0; the task level's own
    /// problem (with its margins) is then solved from that working set, so the result is the
    /// level's optimum as Clarabel would compute it. The posture acts through q̈⁰. False: nothing
    /// is changed but the guess.
    fn optimistic_strict(&mut self, shrink: f64, plan: &Plan) -> bool {
        let (n, last) = (self.prep.n, plan.last);
        let prep = &mut self.prep;
        prep.hard.min_violation.iter_mut().for_each(|v| *v = 0.0);
        prep.one_sided.min_violation = 0.0;
        let kept_rows = self.kept_safety_rows;
        let task_spec = self.level_spec(plan, Stage::Level(Level::Task));
        {
            let prep = &self.prep;
            let scratch = &mut self.scratch;
            let qp = &mut self.solvers.task;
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
        let safety_on = self.prep.objectives.safety_on;
        let levels = &mut self.telemetry.levels;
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
        self.prep
            .scaling
            .tau_of_u(&self.scratch.u_kept, &mut self.scratch.tau);
        true
    }

    /// The weighted QP by the exact active-set method with the level-1 rows at level 1's bounds
    /// (see [`Self::optimistic_strict`]): a KKT point certifies s* = 0; the weighted QP is then
    /// solved with its own margins from that working set.
    fn optimistic_weighted(&mut self, shrink: f64, plan: &Plan) -> bool {
        let n = self.prep.n;
        let prep = &mut self.prep;
        prep.hard.min_violation.iter_mut().for_each(|v| *v = 0.0);
        let spec = self.level_spec(plan, Stage::Weighted);
        self.fill_weighted(shrink, 0.0, plan.one_sided_term);
        let qp = &mut self.solvers.weighted;
        if !qp.solve_active_set(0, active_set_steps(qp.nv)) {
            return false;
        }
        self.fill_weighted(spec.shrink, spec.row_relax, plan.one_sided_term);
        let qp = &mut self.solvers.weighted;
        qp.solve_active_set(0, active_set_steps(qp.nv));
        let optimistic = Some(Checkpoint::Optimistic);
        let tel = &mut self.telemetry;
        tel.levels[Level::Hard.index()].status = LevelStatus::FastPath;
        tel.levels[Level::Hard.index()].checkpoint = optimistic;
        tel.weighted.status = LevelStatus::FastPath;
        tel.weighted.checkpoint = optimistic;
        let scratch = &mut self.scratch;
        scratch.u_kept.copy_from_slice(&qp.x()[..n]);
        self.prep
            .scaling
            .tau_of_u(&scratch.u_kept, &mut scratch.tau);
        true
    }

    /// Is `scratch.tau` feasible for a level with box shrink `shrink`, with the level-1 rows
    /// relaxed by s* only (tighter than any level's own rows, which add a margin: a point that
    /// passes is feasible, hence optimal, for the level, and the margin is never used up)?
    pub(super) fn check_tau(&mut self, shrink: f64, safety: SafetyRow) -> bool {
        let (prep, scratch) = (&self.prep, &mut self.scratch);
        prep.scaling.u_of_tau(&scratch.tau, &mut scratch.u)
            && prep.feasible(&scratch.u, shrink, Level1Rows::WithMinViolation, safety)
    }
}
