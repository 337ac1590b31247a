//! The cascade of both resolutions as one loop: for each level, take a checkpoint if one
//! certifies the level, else solve the level's QP with the primary solver, then keep its optimum.
//!
//! The strict resolution has four levels (hard, safety, task, posture), the weighted one two
//! (hard, then the weighted QP). Each level is a [`LevelSpec`]: its objective, its rows, the rows
//! it keeps from the levels above and its margins, all of which follow from its depth k by one
//! function ([`Margins`]): level k of N sees the torque box shrunk by (N − k)ε, the level-1 rows
//! (tightened by (N − 1)σ at level 1) relaxed by s*(1 + (k − 1)κ) + (k − 1)σ, a one-sided safety
//! row relaxed by s₂* + (k − 2)σ, and the residuals of the least-squares levels above kept on an
//! orthonormal basis of their row space. So each level's optimum is strictly feasible for the
//! next one, and the final torque meets the exact box and the exact level-1 rows within s*.
//!
//! The checkpoints of a level ([`Checkpoint`], tried in the order of [`checkpoints_of`]) are in
//! `checkpoints`; the level QPs in `strict`, `weighted` and `hard`; the two solvers in `solver`.

use super::QpController;
use super::solver::QpForm;
use crate::settings::{Checkpoint, Level, Resolution, Tolerances};
use crate::telemetry::FallbackKind;

/// A level of a cascade.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Stage {
    /// A level of the strict hierarchy (level 1 in both resolutions).
    Level(Level),
    /// The weighted QP (the weighted resolution's second level).
    Weighted,
}

/// The nested margins of a cascade of N levels (strict 4, weighted 2), as functions of a level's
/// depth k = 1..N.
#[derive(Debug, Clone, Copy)]
pub(super) struct Margins {
    levels: usize,
    /// ε (relative to the box half-width).
    box_margin: f64,
    /// σ (normalised row units).
    soft_margin: f64,
}

impl Margins {
    pub(super) fn new(t: &Tolerances, levels: usize) -> Self {
        Self {
            levels,
            box_margin: t.box_margin,
            soft_margin: t.soft_margin,
        }
    }

    /// Level k's torque box is shrunk by (N − k)ε.
    pub(super) fn box_shrink(self, k: usize) -> f64 {
        (self.levels - k) as f64 * self.box_margin
    }

    /// The level-1 rows are tightened by (N − 1)σ (their bound offset at every level).
    pub(super) fn tightening(self) -> f64 {
        (self.levels - 1) as f64 * self.soft_margin
    }

    /// Level k keeps the (tightened) level-1 rows within s*(1 + (k − 1)κ) + (k − 1)σ.
    pub(super) fn row_relax(self, k: usize) -> f64 {
        (k - 1) as f64 * self.soft_margin
    }

    /// Level k ≥ 3 keeps a one-sided safety row within s₂* + (k − 2)σ.
    pub(super) fn safety_relax(self, k: usize) -> f64 {
        (k - 2) as f64 * self.soft_margin
    }

    /// A checkpoint's point is tested against the one-sided safety row relaxed by s₂* + σ/2,
    /// tighter than the row of any level below the safety level.
    pub(super) fn candidate_safety_relax(self) -> f64 {
        0.5 * self.soft_margin
    }
}

/// What a level is: its QP's objective, its rows, its kept rows, its margins.
#[derive(Debug, Clone, Copy)]
pub(super) struct LevelSpec {
    pub(super) stage: Stage,
    /// The objective and how the solvers may treat it; `None`: the level is inactive (nothing
    /// to optimise).
    pub(super) form: Option<QpForm>,
    /// Zero-cone rows at the top of the QP (the kept optimum of the levels above) and how many
    /// of them carry a basis column of the chain's kept basis (the others are 0 = 0).
    pub(super) kept_rows: usize,
    pub(super) kept_cols: usize,
    /// The torque box shrink (N − k)ε.
    pub(super) shrink: f64,
    /// The level-1 rows' relaxation beyond s* and the one-sided safety row's beyond s₂*
    /// (`None`: the row is not one of this level's constraints).
    pub(super) row_relax: f64,
    pub(super) safety_relax: Option<f64>,
}

/// What a level's checkpoint or solve decided.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Answer {
    /// The level has its optimum; the levels below run.
    Level,
    /// `scratch.tau` holds the cycle's torque (the levels below are answered too, or left out).
    Cycle,
}

/// A checkpoint's attempt.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Tried {
    /// The checkpoint does not apply to this level in this cycle (not counted).
    NotApplicable,
    /// It was tried and certified nothing.
    Missed,
    /// It certified the level.
    Hit(Answer),
}

/// How the safety level enters this cycle's strict cascade.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum SafetyForm {
    /// Activity at or below the threshold: nothing to do.
    Inactive,
    /// A least-squares objective whose residuals the levels below keep.
    Objective,
    /// A one-sided row: its minimal violation s₂* is kept below as an inequality.
    OneSided,
}

/// The facts of this cycle that decide its levels.
pub(super) struct Plan {
    pub(super) resolution: Resolution,
    pub(super) last: Level,
    pub(super) margins: Margins,
    /// Strict task damping ρ > 0: the task level is strictly convex, the posture acts through
    /// q̈⁰ and level 4 has nothing left to do.
    pub(super) damped: bool,
    pub(super) safety: SafetyForm,
    /// The optimistic checkpoint may apply (strict: the damped task level with nothing but
    /// inequalities kept above it; weighted: a level below level 1).
    pub(super) optimistic: bool,
    /// The closed form had to impose the one-sided safety row as an equality.
    pub(super) row_imposed: bool,
    /// A slack's lower bound is > 0 (s* > 0 for certain); computed at the first need.
    pub(super) positive: Option<bool>,
    /// Weighted: the one-sided safety row is a term of the objective.
    pub(super) one_sided_term: bool,
}

/// The checkpoints of a level, in the order they are tried. Level 1's: the cheap candidates,
/// then the optimistic hierarchy (which answers every level).
pub(super) fn checkpoints_of(stage: Stage) -> &'static [Checkpoint] {
    use Checkpoint::*;
    match stage {
        Stage::Level(Level::Hard) => &[HardCandidate, Optimistic],
        Stage::Level(Level::Safety) => &[ClosedForm, SafetyCandidate, Optimistic],
        Stage::Level(_) | Stage::Weighted => &[ClosedForm],
    }
}

impl QpController {
    /// One cycle of the resolution the settings name, after [`QpController::prepare`].
    pub(super) fn solve_cascade(&mut self) -> Result<(), FallbackKind> {
        let mut plan = match self.settings.resolution {
            Resolution::Strict => self.strict_plan(),
            Resolution::Weighted => self.weighted_plan(),
        };
        self.prep.hard.bound_offset = -plan.margins.tightening();
        for stage in stages(plan.resolution, plan.last) {
            let spec = self.level_spec(&plan, stage);
            let answer = match self.take_checkpoint(&mut plan, &spec) {
                Some(answer) => answer,
                None => self.solve_level_qp(&plan, &spec)?,
            };
            if answer == Answer::Cycle || self.keep_optimum(&plan, &spec) == Answer::Cycle {
                return Ok(());
            }
        }
        Ok(())
    }

    /// The first checkpoint of the level that certifies it, if any (each counted in the
    /// telemetry). None are taken unless the primary solver is the active-set method.
    fn take_checkpoint(&mut self, plan: &mut Plan, spec: &LevelSpec) -> Option<Answer> {
        if spec.stage == Stage::Level(Level::Hard) && !self.prep.hard.any_enabled() {
            return None;
        }
        for &c in checkpoints_of(spec.stage) {
            if !self.checkpoint_on(c) {
                continue;
            }
            match self.try_checkpoint(c, plan, spec) {
                Tried::NotApplicable => {}
                Tried::Missed => self.telemetry.checkpoints.record(c, false),
                Tried::Hit(answer) => {
                    self.telemetry.checkpoints.record(c, true);
                    return Some(answer);
                }
            }
        }
        None
    }

    /// The level's description in this cycle.
    pub(super) fn level_spec(&self, plan: &Plan, stage: Stage) -> LevelSpec {
        let n = self.prep.n;
        let depth = match stage {
            Stage::Level(l) => l.index() + 1,
            Stage::Weighted => 2,
        };
        let m = plan.margins;
        let (kept_safety_rows, chain) = (self.kept_safety_rows, &self.prep.chain);
        let (form, kept_rows, kept_cols) = match stage {
            Stage::Level(Level::Hard) => (Some(QpForm::MinViolation { n }), 0, 0),
            Stage::Level(Level::Safety) => match plan.safety {
                SafetyForm::Inactive => (None, 0, 0),
                SafetyForm::Objective => (Some(QpForm::Semidefinite), 0, 0),
                SafetyForm::OneSided => (Some(QpForm::MinViolation { n }), 0, 0),
            },
            Stage::Level(Level::Task) => {
                let cols = if plan.safety == SafetyForm::Objective {
                    chain.kept_safety
                } else {
                    0
                };
                let form = QpForm::LeastSquares {
                    kept: kept_safety_rows,
                };
                (Some(form), kept_safety_rows, cols)
            }
            Stage::Level(Level::Posture) => {
                let rows = kept_safety_rows + self.prep.task_dim;
                let form = QpForm::LeastSquares { kept: rows };
                (Some(form), rows, chain.kept_safety + chain.kept_task)
            }
            Stage::Weighted => (Some(QpForm::LeastSquares { kept: 0 }), 0, 0),
        };
        LevelSpec {
            stage,
            form,
            kept_rows,
            kept_cols,
            shrink: m.box_shrink(depth),
            row_relax: m.row_relax(depth),
            safety_relax: (depth >= 3).then(|| m.safety_relax(depth)),
        }
    }

    /// Keeps the level's optimum for the levels below (and as the answer should the budget run
    /// out); [`Answer::Cycle`] when the cycle's torque is decided.
    fn keep_optimum(&mut self, plan: &Plan, spec: &LevelSpec) -> Answer {
        let scratch = &mut self.scratch;
        let scaling = &self.prep.scaling;
        let level = match spec.stage {
            Stage::Level(l) => l,
            Stage::Weighted => {
                scaling.tau_of_u(&scratch.u_kept, &mut scratch.tau);
                return Answer::Cycle;
            }
        };
        let last = plan.last;
        match level {
            Level::Hard => {
                scratch.u_hard.copy_from_slice(&scratch.u);
                scratch.u_best.copy_from_slice(&scratch.u);
                scratch.best = Some(Level::Hard);
                if last == Level::Hard {
                    scaling.tau_of_u(&scratch.u_hard, &mut scratch.tau);
                    return Answer::Cycle;
                }
                // The checkpoints below start from the closed form.
                scratch.tau.copy_from_slice(&scratch.tau_closed_form);
                Answer::Level
            }
            Level::Safety if plan.safety == SafetyForm::Inactive => {
                if last == Level::Safety {
                    // Nothing to optimise: the level-1 point.
                    scaling.tau_of_u(&scratch.u_hard, &mut scratch.tau);
                    return Answer::Cycle;
                }
                Answer::Level
            }
            _ => {
                scratch.u_best.copy_from_slice(&scratch.u_kept);
                scratch.best = Some(level);
                let damped_task = level == Level::Task && plan.damped;
                if level == last || damped_task || level == Level::Posture {
                    scaling.tau_of_u(&scratch.u_kept, &mut scratch.tau);
                    if damped_task && last >= Level::Posture {
                        // The damped task level is strictly convex: nothing is left for the
                        // posture.
                        self.telemetry.levels[Level::Posture.index()].status =
                            crate::LevelStatus::Inactive;
                    }
                    return Answer::Cycle;
                }
                if plan.safety == SafetyForm::OneSided
                    && level == Level::Safety
                    && self.prep.chain.with_safety
                {
                    // Below a one-sided level nothing is kept but the row: the kept task rows
                    // of level 4 span the task's row space (the chain without the safety rows).
                    self.prep.build_chain(self.settings.tolerances.rank, false);
                }
                Answer::Level
            }
        }
    }
}

/// The levels of a resolution down to `last`.
fn stages(resolution: Resolution, last: Level) -> impl Iterator<Item = Stage> {
    let strict = resolution == Resolution::Strict;
    let levels = Level::ALL
        .into_iter()
        .filter(move |&l| l <= last && (strict || l == Level::Hard))
        .map(Stage::Level);
    let weighted = (!strict && last > Level::Hard).then_some(Stage::Weighted);
    levels.chain(weighted)
}
