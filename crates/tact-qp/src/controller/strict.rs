//! The strict resolution's levels: level k is solved with the optimum of the levels above kept
//! (the loop over them and their margins: `cascade`).
//!
//! The closed-form hierarchy is computed first; it is the first candidate of every level and,
//! where it meets a level's rows, that level's optimum and the optimum of every level below
//! (`checkpoints`). Each level's QP is written here from its [`LevelSpec`] and solved by the
//! primary solver (`solver`).

use super::QpController;
use super::assemble::{fill_kept, fill_level_rows, fill_objective, fill_slack_safety_row};
use super::cascade::{Answer, LevelSpec, Margins, Plan, SafetyForm, Stage};
use super::layout::safety_row;
use super::solver::{QpForm, Slot, SolveRun, solve_level};
use crate::settings::{Level, LevelSolverKind, Resolution};
use crate::telemetry::{FallbackKind, LevelStatus};

impl QpController {
    /// The strict cascade's plan, after its closed form (into `scratch.tau` and
    /// `scratch.tau_closed_form`).
    pub(super) fn strict_plan(&mut self) -> Plan {
        let last = self.settings.lowest_level;
        let active_set = self.primary() == LevelSolverKind::ActiveSet;
        let obj = &self.prep.objectives;
        let one_sided = self.prep.one_sided.on;
        let safety = match (obj.safety_on, one_sided) {
            (false, _) => SafetyForm::Inactive,
            (true, false) => SafetyForm::Objective,
            (true, true) => SafetyForm::OneSided,
        };
        // With task damping ρ > 0 the task level is ½‖e‖²_W + ½ρ‖q̈ − q̈⁰‖²_M with q̈⁰ the
        // closed form: the level is strictly convex, the posture acts through q̈⁰ and level 4
        // has nothing left to do.
        let damped = self.prep.damping.weight > 0.0 && last >= Level::Task;
        // With the task damped (its level strictly convex) and nothing kept above it but
        // inequalities, a level-1 point is first looked for as the task level's own optimum
        // (the optimistic checkpoint).
        let optimistic = active_set && damped && safety != SafetyForm::Objective;
        let row_imposed = self.strict_closed_form(last, damped);
        Plan {
            resolution: Resolution::Strict,
            last,
            margins: Margins::new(&self.settings.tolerances, 4),
            damped,
            safety,
            optimistic,
            row_imposed,
            positive: None,
            one_sided_term: false,
        }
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

    /// Solves the level's QP (its checkpoints missed) with the primary solver, Clarabel where
    /// the primary does not settle it. On return its optimum is in `scratch.u` (level 1) or
    /// `scratch.u_kept`.
    pub(super) fn solve_level_qp(
        &mut self,
        plan: &Plan,
        spec: &LevelSpec,
    ) -> Result<Answer, FallbackKind> {
        let n = self.prep.n;
        let (primary, accept_almost) = (self.primary(), self.settings.solver.accept_almost_solved);
        let (slot, form) = match (spec.stage, spec.form) {
            (Stage::Level(Level::Hard), _) => return self.solve_hard(spec.shrink),
            (Stage::Level(level), None) => {
                self.telemetry.levels[level.index()].status = LevelStatus::Inactive;
                return Ok(Answer::Level);
            }
            (Stage::Level(level), Some(form)) => (Slot::Level(level), form),
            (Stage::Weighted, form) => {
                self.fill_weighted(spec.shrink, spec.row_relax, plan.one_sided_term);
                (
                    Slot::Weighted,
                    form.unwrap_or(QpForm::LeastSquares { kept: 0 }),
                )
            }
        };
        let one_sided =
            plan.safety == SafetyForm::OneSided && spec.stage == Stage::Level(Level::Safety);
        let (prep, scratch) = (&mut self.prep, &mut self.scratch);
        let qp = match spec.stage {
            Stage::Weighted => &mut self.solvers.weighted,
            Stage::Level(Level::Safety) => &mut self.solvers.safety,
            Stage::Level(Level::Task) => &mut self.solvers.task,
            Stage::Level(_) => &mut self.solvers.posture,
        };
        if one_sided {
            // min ½s₂² + s₂ over (u, s₂): the row with its slack, every level-1 row relaxed.
            prep.one_sided.min_violation = 0.0;
            qp.p.fill(0.0);
            qp.q.iter_mut().for_each(|v| *v = 0.0);
            qp.p[(n, n)] = 1.0;
            qp.q[n] = 1.0;
            qp.a.fill(0.0);
            fill_level_rows(prep, qp, 0, spec.shrink, spec.row_relax, None);
            fill_slack_safety_row(prep, qp, safety_row(n), 1.0);
        } else if let Slot::Level(level) = slot {
            fill_objective(prep, qp, level);
            qp.a.fill(0.0);
            let (rows, cols) = (spec.kept_rows, spec.kept_cols);
            fill_kept(prep, qp, 0, rows, 0..cols, &scratch.u_kept);
            let relax = (spec.row_relax, spec.safety_relax);
            fill_level_rows(prep, qp, rows, spec.shrink, relax.0, relax.1);
        }
        let mut run = SolveRun {
            telemetry: &mut self.telemetry,
            slot,
            accept_almost,
            centre: &mut scratch.work_joints,
        };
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
}
