//! The strict resolution: level k is solved with the optimum of the levels above kept.
//!
//! Level 1 gives the minimal violation s* of its rows; each level below sees them relaxed by
//! s*(1 + (k − 1)κ) + (k − 1)σ from rows tightened by 3σ, a one-sided safety row relaxed by
//! s₂* + (k − 2)σ, the box shrunk by (4 − k)ε, and the residuals of the equality levels above
//! kept on an orthonormal basis of their row space. So each level's optimum is strictly
//! feasible for the next one, and the final torque meets the exact box and the exact level-1
//! rows within s*.
//!
//! Clarabel is the last resort at every level: the closed-form hierarchy is tried first and,
//! when it meets a level's rows, is that level's optimum and the optimum of every level below;
//! after a Clarabel level the cascade restarts from its optimum.

use super::QpController;
use super::active_set_steps;
use super::assemble::{fill_kept, fill_level_rows, fill_objective, fill_slack_safety_row};
use super::layout::safety_row;
use super::run::{Slot, run_clarabel, solve_convex_level};
use super::slack::minimal_violation_kkt;
use crate::settings::Level;
use crate::telemetry::{FallbackKind, LevelStatus};

/// Whether the cycle's torque is decided after a level.
enum Next {
    /// `scratch.tau` holds the torque.
    Done,
    /// The levels below run; `safety_kept`: level 2 was solved as an objective and its
    /// residuals are kept below.
    Continue { safety_kept: bool },
}

impl QpController {
    pub(super) fn solve_strict(&mut self) -> Result<(), FallbackKind> {
        let fast = self.fast();
        let last = self.settings.lowest_level;
        let box_margin = self.settings.tolerances.box_margin;
        let soft_margin = self.settings.tolerances.soft_margin;
        self.prep.hard.bound_offset = -3.0 * soft_margin;
        let one_sided = self.prep.one_sided.on;
        // With task damping ρ > 0 the task level is ½‖e‖²_W + ½ρ‖q̈ − q̈⁰‖²_M with q̈⁰ the
        // closed form: the level is strictly convex, the posture acts through q̈⁰ and level 4
        // has nothing left to do.
        let damped = self.prep.damping.weight > 0.0 && last >= Level::Task;
        let row_imposed = self.strict_closed_form(last, damped);
        // Level 1. With the task damped (its level strictly convex) and nothing kept above it but
        // inequalities, a level-1 point is first looked for as the task level's own optimum: the
        // exact active-set path on the task QP with the level-1 rows and the one-sided safety row
        // at their unrelaxed bounds (s* = s₂* = 0). Its KKT point certifies both minimal
        // violations to be zero and is the task level's optimum up to the margins σ the levels
        // below may use.
        let optimistic =
            fast && damped && (one_sided || !self.prep.objectives.safety_on) && last >= Level::Task;
        if !self.solve_hard_with(3.0 * box_margin, !optimistic)? {
            if self.optimistic_strict(3.0 * box_margin, last) {
                return Ok(());
            }
            self.solve_hard(3.0 * box_margin)?;
        }
        self.scratch.u_hard.copy_from_slice(&self.scratch.u);
        self.keep_best(Level::Hard, true);
        if last == Level::Hard {
            self.prep
                .scaling
                .tau_of_u(&self.scratch.u_hard, &mut self.scratch.tau);
            return Ok(());
        }
        self.scratch
            .tau
            .copy_from_slice(&self.scratch.tau_closed_form);

        // Whole cascade in closed form?
        let safety_on = self.prep.objectives.safety_on;
        if fast && self.check_tau(2.0 * box_margin, true) {
            // Unconstrained unless the one-sided row had to be imposed (as an equality).
            self.telemetry.unconstrained = !row_imposed;
            for l in [Level::Safety, Level::Task, Level::Posture] {
                if l <= last {
                    self.telemetry.levels[l.index()].status = if l == Level::Safety && !safety_on {
                        LevelStatus::Inactive
                    } else {
                        LevelStatus::FastPath
                    };
                }
            }
            return Ok(());
        }
        let Next::Continue { safety_kept } = self.strict_safety(last, damped, optimistic)? else {
            return Ok(());
        };
        if let Next::Done = self.strict_task(last, damped, safety_kept)? {
            return Ok(());
        }
        self.strict_posture(last)
    }

    /// The closed-form hierarchy from q̈ = 0 into `scratch.tau` and `scratch.tau_closed_form`
    /// (and q̈⁰ when `damped`). A one-sided safety row is first left out; if that optimum
    /// violates it, the row is put on top as an equality (exact: if the optimum of the levels
    /// below ignoring a half-space lies outside it, their optimum within it lies on its
    /// boundary), for the damped task level one rank-one step away. True when the row was
    /// imposed.
    fn strict_closed_form(&mut self, last: Level, damped: bool) -> bool {
        let rank = self.settings.tolerances.rank;
        let one_sided = self.prep.one_sided.on;
        self.prep.build_chain(rank, !one_sided);
        self.closed_form(last);
        if damped {
            self.prep.set_damping_reference(&self.scratch.qdd);
        }
        let mut row_imposed = false;
        if one_sided && !(self.prep.qdd_safety_margin(&self.scratch.qdd) >= 0.0) {
            row_imposed = true;
            let stepped = damped && {
                let (prep, scratch) = (&self.prep, &mut self.scratch);
                prep.damped_row_step(&mut scratch.qdd, &mut scratch.work_joints)
            };
            if !stepped {
                self.prep.build_chain(rank, true);
                self.closed_form(last);
            }
        }
        self.tau_from_qdd();
        self.scratch
            .tau_closed_form
            .copy_from_slice(&self.scratch.tau);
        row_imposed
    }

    /// Level 2 (safety), as a one-sided row, as an objective, or inactive.
    fn strict_safety(
        &mut self,
        last: Level,
        damped: bool,
        optimistic: bool,
    ) -> Result<Next, FallbackKind> {
        let fast = self.fast();
        let box_margin = self.settings.tolerances.box_margin;
        let soft_margin = self.settings.tolerances.soft_margin;
        let n = self.prep.n;
        let safety_on = self.prep.objectives.safety_on;
        if safety_on && self.prep.one_sided.on {
            if optimistic
                && self.prep.hard.min_violation.iter().all(|&v| v == 0.0)
                && !self.one_sided_candidate(2.0 * box_margin)
                && self.optimistic_strict(3.0 * box_margin, last)
            {
                return Ok(Next::Done);
            }
            self.one_sided_safety(2.0 * box_margin, soft_margin)?;
            self.keep_best(Level::Safety, false);
            if last == Level::Safety {
                self.prep
                    .scaling
                    .tau_of_u(&self.scratch.u_kept, &mut self.scratch.tau);
                return Ok(Next::Done);
            }
            // Below a one-sided level nothing is kept but the row: the kept task rows of level
            // 4 span the task's row space (the chain without the safety rows). The closed form
            // of levels 3-4 is the one already checked (it does not depend on the level-2
            // point), so the solver comes next.
            if self.prep.chain.with_safety {
                self.prep.build_chain(self.settings.tolerances.rank, false);
            }
            Ok(Next::Continue { safety_kept: false })
        } else if safety_on {
            let prep = &self.prep;
            let qp = &mut self.solvers.safety;
            fill_objective(prep, qp, Level::Safety);
            qp.a.fill(0.0);
            fill_level_rows(prep, qp, 0, 2.0 * box_margin, soft_margin, None);
            let accept = self.settings.solver.accept_almost_solved;
            run_clarabel(qp, &mut self.telemetry, Slot::Level(Level::Safety), accept)?;
            self.scratch.u_kept.copy_from_slice(&qp.x()[..n]);
            self.scratch.u_best.copy_from_slice(&self.scratch.u_kept);
            self.scratch.best = Some(Level::Safety);
            if last == Level::Safety {
                prep.scaling
                    .tau_of_u(&self.scratch.u_kept, &mut self.scratch.tau);
                return Ok(Next::Done);
            }
            // Levels 3.. in closed form from the level-2 optimum?
            if fast && !damped {
                let scratch = &mut self.scratch;
                prep.scaling.qdd_of_u(&scratch.u_kept, &mut scratch.qdd);
                prep.cascade(
                    Level::Task,
                    last,
                    &mut scratch.qdd,
                    &mut scratch.work_rows,
                    &mut scratch.work_joints,
                );
                self.tau_from_qdd();
                if self.check_tau(box_margin, true) {
                    self.mark_fast(Level::Task, last);
                    return Ok(Next::Done);
                }
            }
            Ok(Next::Continue { safety_kept: true })
        } else {
            self.telemetry.levels[Level::Safety.index()].status = LevelStatus::Inactive;
            if last == Level::Safety {
                // Nothing to optimise: the level-1 point.
                self.prep
                    .scaling
                    .tau_of_u(&self.scratch.u_hard, &mut self.scratch.tau);
                return Ok(Next::Done);
            }
            if fast && self.check_tau(box_margin, true) {
                self.mark_fast(Level::Task, last);
                return Ok(Next::Done);
            }
            Ok(Next::Continue { safety_kept: false })
        }
    }

    /// Level 3 (task), keeping level 2's optimum when `safety_kept`.
    fn strict_task(
        &mut self,
        last: Level,
        damped: bool,
        safety_kept: bool,
    ) -> Result<Next, FallbackKind> {
        let fast = self.fast();
        let box_margin = self.settings.tolerances.box_margin;
        let soft_margin = self.settings.tolerances.soft_margin;
        let accept = self.settings.solver.accept_almost_solved;
        let (n, kept_rows) = (self.prep.n, self.kept_safety_rows);
        let prep = &self.prep;
        let qp = &mut self.solvers.task;
        fill_objective(prep, qp, Level::Task);
        qp.a.fill(0.0);
        let kept_cols = if safety_kept {
            prep.chain.kept_safety
        } else {
            0
        };
        fill_kept(prep, qp, 0, kept_rows, 0..kept_cols, &self.scratch.u_kept);
        fill_level_rows(
            prep,
            qp,
            kept_rows,
            box_margin,
            2.0 * soft_margin,
            Some(soft_margin),
        );
        let slot = Slot::Level(Level::Task);
        solve_convex_level(qp, kept_rows, fast, &mut self.telemetry, slot, accept)?;
        self.scratch.u_kept.copy_from_slice(&qp.x()[..n]);
        self.scratch.u_best.copy_from_slice(&self.scratch.u_kept);
        self.scratch.best = Some(Level::Task);
        if last == Level::Task || damped {
            prep.scaling
                .tau_of_u(&self.scratch.u_kept, &mut self.scratch.tau);
            if damped && last >= Level::Posture {
                // The damped task level is strictly convex: nothing is left for the posture.
                self.telemetry.levels[Level::Posture.index()].status = LevelStatus::Inactive;
            }
            return Ok(Next::Done);
        }
        Ok(Next::Continue { safety_kept })
    }

    /// Level 4 (posture), keeping levels 2 and 3.
    fn strict_posture(&mut self, last: Level) -> Result<(), FallbackKind> {
        let fast = self.fast();
        let soft_margin = self.settings.tolerances.soft_margin;
        let accept = self.settings.solver.accept_almost_solved;
        let n = self.prep.n;
        let posture = Level::Posture.index();
        if fast {
            let (prep, scratch) = (&self.prep, &mut self.scratch);
            prep.scaling.tau_of_u(&scratch.u_kept, &mut scratch.tau);
            if prep.chain.task.null_dim == 0 {
                // No freedom left below the task: the posture cannot change anything.
                self.telemetry.levels[posture].status = LevelStatus::FastPath;
                return Ok(());
            }
            prep.scaling.qdd_of_u(&scratch.u_kept, &mut scratch.qdd);
            prep.cascade(
                Level::Posture,
                last,
                &mut scratch.qdd,
                &mut scratch.work_rows,
                &mut scratch.work_joints,
            );
            self.tau_from_qdd();
            if self.check_tau(0.0, true) {
                self.telemetry.levels[posture].status = LevelStatus::FastPath;
                return Ok(());
            }
        }
        let prep = &self.prep;
        let qp = &mut self.solvers.posture;
        let kept_rows = self.kept_safety_rows + prep.task_dim;
        fill_objective(prep, qp, Level::Posture);
        qp.a.fill(0.0);
        let kept_cols = prep.chain.kept_safety + prep.chain.kept_task;
        fill_kept(prep, qp, 0, kept_rows, 0..kept_cols, &self.scratch.u_kept);
        fill_level_rows(
            prep,
            qp,
            kept_rows,
            0.0,
            3.0 * soft_margin,
            Some(2.0 * soft_margin),
        );
        let slot = Slot::Level(Level::Posture);
        solve_convex_level(qp, kept_rows, fast, &mut self.telemetry, slot, accept)?;
        let scratch = &mut self.scratch;
        scratch.u_kept.copy_from_slice(&qp.x()[..n]);
        prep.scaling.tau_of_u(&scratch.u_kept, &mut scratch.tau);
        Ok(())
    }

    /// The strict hierarchy in one exact active-set solve of the damped task level, with every
    /// level-1 row at level 1's own bound, the box at level 1's (shrunk by `shrink`) and the
    /// one-sided safety row unrelaxed (s* = s₂* = 0): if it has a KKT point, that point meets
    /// levels 1 and 2 with zero violation, which certifies s* = s₂* = 0; the task level's own
    /// problem (with its margins) is then solved from that working set, so the result is the
    /// level's optimum as Clarabel would compute it. The posture acts through q̈⁰. False: nothing
    /// is changed but the guess.
    fn optimistic_strict(&mut self, shrink: f64, last: Level) -> bool {
        let n = self.prep.n;
        self.prep
            .hard
            .min_violation
            .iter_mut()
            .for_each(|v| *v = 0.0);
        self.prep.one_sided.min_violation = 0.0;
        let kept_rows = self.kept_safety_rows;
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
            let (box_margin, soft_margin) = (
                self.settings.tolerances.box_margin,
                self.settings.tolerances.soft_margin,
            );
            qp.a.fill(0.0);
            fill_kept(prep, qp, 0, kept_rows, 0..0, &scratch.u_kept);
            fill_level_rows(
                prep,
                qp,
                kept_rows,
                box_margin,
                2.0 * soft_margin,
                Some(soft_margin),
            );
            if qp.solve_active_set(kept_rows, active_set_steps(qp.nv)) {
                scratch.u_kept.copy_from_slice(&qp.x()[..n]);
            }
        }
        let safety_on = self.prep.objectives.safety_on;
        let levels = &mut self.telemetry.levels;
        // Level 1 is answered here only when it was not already (after level 1, from level 2, it
        // keeps its own status: inactive, a fast path or Clarabel).
        if levels[Level::Hard.index()].status == LevelStatus::NotRun {
            levels[Level::Hard.index()].status = LevelStatus::FastPath;
        }
        levels[Level::Safety.index()].status = if safety_on {
            LevelStatus::FastPath
        } else {
            LevelStatus::Inactive
        };
        levels[Level::Task.index()].status = LevelStatus::FastPath;
        if last >= Level::Posture {
            levels[Level::Posture.index()].status = LevelStatus::Inactive;
        }
        self.prep
            .scaling
            .tau_of_u(&self.scratch.u_kept, &mut self.scratch.tau);
        true
    }

    /// Level 2 with a one-sided safety row: the minimal violation s₂* under the box shrunk by
    /// `shrink` and the level-1 rows relaxed by s* + `soft_margin`. Zero when a candidate meets
    /// the row and every level-1 constraint; else Clarabel minimises ½s² + s. On return
    /// `scratch.u_kept` holds a level-2 point and s₂* is set.
    fn one_sided_safety(&mut self, shrink: f64, soft_margin: f64) -> Result<(), FallbackKind> {
        let fast = self.fast();
        let n = self.prep.n;
        self.prep.one_sided.min_violation = 0.0;
        if fast && self.one_sided_candidate(shrink) {
            self.telemetry.levels[Level::Safety.index()].status = LevelStatus::FastPath;
            return Ok(());
        }
        let prep = &self.prep;
        let qp = &mut self.solvers.safety;
        qp.p.fill(0.0);
        qp.q.iter_mut().for_each(|v| *v = 0.0);
        qp.p[(n, n)] = 1.0;
        qp.q[n] = 1.0;
        qp.a.fill(0.0);
        fill_level_rows(prep, qp, 0, shrink, soft_margin, None);
        fill_slack_safety_row(prep, qp, safety_row(n), 1.0);
        // The same minimal-violation structure as level 1 (one slack): its KKT certificate.
        if fast && minimal_violation_kkt(qp, n, &mut self.scratch.work_joints) {
            self.telemetry.levels[Level::Safety.index()].status = LevelStatus::FastPath;
        } else {
            let accept = self.settings.solver.accept_almost_solved;
            run_clarabel(qp, &mut self.telemetry, Slot::Level(Level::Safety), accept)?;
        }
        let x = qp.x();
        self.scratch.u_kept.copy_from_slice(&x[..n]);
        let margin = prep.one_sided.margin(&self.scratch.u_kept);
        self.prep.one_sided.min_violation = x[n].max(-margin).max(0.0);
        Ok(())
    }

    /// Marks the levels from `from` to `last` (task and posture) as solved by a fast path.
    fn mark_fast(&mut self, from: Level, last: Level) {
        for l in [Level::Task, Level::Posture] {
            if l >= from && l <= last {
                self.telemetry.levels[l.index()].status = LevelStatus::FastPath;
            }
        }
    }
}
