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
//! Every step is a function of the [`Model`] (read only) and the [`Workspace`] (written). The
//! checkpoints of a level ([`Checkpoint`], tried in the order of [`checkpoints_of`]) are in
//! [`checkpoints`], on the candidate points of [`candidates`] and the certificate of [`slack`];
//! the plans and closed forms of the two resolutions in [`strict`] and [`weighted`]; a level's QP
//! in [`level`] (level 1's in [`hard`]), written by [`assemble`] and solved by one of the two
//! solvers of [`solver`].

use super::hierarchy::SafetyRows;
use super::{Model, Workspace};
use crate::settings::{Checkpoint, Level, Resolution, Tolerances};
use crate::telemetry::FallbackKind;
use solver::QpForm;

mod assemble;
mod candidates;
mod checkpoints;
mod hard;
mod level;
mod slack;
mod solver;
mod strict;
mod weighted;

/// The cascade's own buffers (beyond the workspace's shared vectors).
pub(super) struct Buffers {
    /// H and g of the weighted closed form.
    weighted: weighted::WeightedClosedForm,
}

impl Buffers {
    pub(super) fn new(n: usize) -> Self {
        Self {
            weighted: weighted::WeightedClosedForm::new(n),
        }
    }
}

/// A level of a cascade.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Stage {
    /// A level of the strict hierarchy (level 1 in both resolutions).
    Level(Level),
    /// The weighted QP (the weighted resolution's second level).
    Weighted,
}

/// The nested margins of a cascade of N levels (strict 4, weighted 2), as functions of a level's
/// depth k = 1..N.
#[derive(Debug, Clone, Copy)]
struct Margins {
    levels: usize,
    /// ε (relative to the box half-width).
    box_margin: f64,
    /// σ (normalised row units).
    soft_margin: f64,
}

impl Margins {
    fn new(t: &Tolerances, levels: usize) -> Self {
        Self {
            levels,
            box_margin: t.box_margin,
            soft_margin: t.soft_margin,
        }
    }

    /// Level k's torque box is shrunk by (N − k)ε.
    fn box_shrink(self, k: usize) -> f64 {
        (self.levels - k) as f64 * self.box_margin
    }

    /// The level-1 rows are tightened by (N − 1)σ (their bound offset at every level).
    fn tightening(self) -> f64 {
        (self.levels - 1) as f64 * self.soft_margin
    }

    /// Level k keeps the (tightened) level-1 rows within s*(1 + (k − 1)κ) + (k − 1)σ.
    fn row_relax(self, k: usize) -> f64 {
        (k - 1) as f64 * self.soft_margin
    }

    /// Level k ≥ 3 keeps a one-sided safety row within s₂* + (k − 2)σ.
    fn safety_relax(self, k: usize) -> f64 {
        (k - 2) as f64 * self.soft_margin
    }

    /// A checkpoint's point is tested against the one-sided safety row relaxed by s₂* + σ/2,
    /// tighter than the row of any level below the safety level.
    fn candidate_safety_relax(self) -> f64 {
        0.5 * self.soft_margin
    }
}

/// What a level is: its QP's objective, its rows, its kept rows, its margins.
#[derive(Debug, Clone, Copy)]
struct LevelSpec {
    stage: Stage,
    /// The objective and how the solvers may treat it; `None`: the level is inactive (nothing
    /// to optimise).
    form: Option<QpForm>,
    /// Zero-cone rows at the top of the QP (the kept optimum of the levels above) and how many
    /// of them carry a basis column of the chain's kept basis (the others are 0 = 0).
    kept_rows: usize,
    kept_cols: usize,
    /// The torque box shrink (N − k)ε.
    shrink: f64,
    /// The level-1 rows' relaxation beyond s* and the one-sided safety row's beyond s₂*
    /// (`None`: the row is not one of this level's constraints).
    row_relax: f64,
    safety_relax: Option<f64>,
}

/// What a level's checkpoint or solve decided.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Answer {
    /// The level has its optimum; the levels below run.
    Level,
    /// `scratch.tau` holds the cycle's torque (the levels below are answered too, or left out).
    Cycle,
}

/// A checkpoint's attempt.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Tried {
    /// The checkpoint does not apply to this level in this cycle (not counted).
    NotApplicable,
    /// It was tried and certified nothing.
    Missed,
    /// It certified the level.
    Hit(Answer),
}

/// How the safety level enters this cycle's strict cascade.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum SafetyForm {
    /// Activity at or below the threshold: nothing to do.
    Inactive,
    /// A least-squares objective whose residuals the levels below keep.
    Objective,
    /// A one-sided row: its minimal violation s₂* is kept below as an inequality.
    OneSided,
}

/// The facts of this cycle that decide its levels.
struct Plan {
    resolution: Resolution,
    last: Level,
    margins: Margins,
    /// Strict: the task level's objective.
    task: TaskForm,
    safety: SafetyForm,
    /// How the closed form met the one-sided safety row.
    closed_form_row: ClosedFormRow,
    /// Whether a slack's lower bound is > 0 (s* > 0 for certain); computed at the first need.
    slack_bound: Option<SlackBound>,
    /// Weighted: whether the one-sided safety row is a term of the objective.
    safety_term: SafetyTerm,
}

/// The strict task level's objective.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum TaskForm {
    /// ½‖e‖²_W, the posture in what is left (also: the task below the lowest level).
    Plain,
    /// Task damping ρ > 0: ½‖e‖²_W + ½ρ‖q̈ − q̈⁰‖²_M, strictly convex; the posture acts through
    /// q̈⁰ and level 4 has nothing left to do.
    Damped,
}

/// How the cycle's closed form meets the one-sided safety row.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum ClosedFormRow {
    /// Left out of the closed form, which meets it (or there is no such row).
    Met,
    /// Imposed on the closed form as an equality (the optimum without it violates it).
    Imposed,
}

/// What the slacks' lower bounds say of s*.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum SlackBound {
    /// Every lower bound is 0: s* may be 0.
    Zero,
    /// A joint's two rows conflict: s* > 0 for certain.
    Positive,
}

/// Weighted: whether the one-sided safety row enters the weighted objective.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum SafetyTerm {
    /// ½ w_s r (a q̈ − c)² on the violated side.
    InObjective,
    /// No safety term (the row is off, or its weight is 0).
    Absent,
}

/// The checkpoints of a level, in the order they are tried. Level 1's: the cheap candidates,
/// then the optimistic hierarchy (which answers every level).
fn checkpoints_of(stage: Stage) -> &'static [Checkpoint] {
    use Checkpoint::*;
    match stage {
        Stage::Level(Level::Hard) => &[HardCandidate, Optimistic],
        Stage::Level(Level::Safety) => &[ClosedForm, SafetyCandidate, Optimistic],
        Stage::Level(_) | Stage::Weighted => &[ClosedForm],
    }
}

/// One cycle of the resolution the settings name, after the preparation.
pub(super) fn run(m: &Model, ws: &mut Workspace) -> Result<(), FallbackKind> {
    let mut plan = match m.settings.resolution {
        Resolution::Strict => strict::plan(m, ws),
        Resolution::Weighted => weighted::plan(m, ws),
    };
    ws.prep.hard.bound_offset = -plan.margins.tightening();
    for stage in stages(plan.resolution, plan.last) {
        let spec = level_spec(m, ws, &plan, stage);
        let answer = match take_checkpoint(m, ws, &mut plan, &spec) {
            Some(answer) => answer,
            None => level::solve(m, ws, &plan, &spec)?,
        };
        if answer == Answer::Cycle || keep_optimum(m, ws, &plan, &spec) == Answer::Cycle {
            return Ok(());
        }
    }
    Ok(())
}

/// The first checkpoint of the level that certifies it, if any (each counted in the
/// telemetry). None are taken unless the primary solver is the active-set method.
fn take_checkpoint(
    m: &Model,
    ws: &mut Workspace,
    plan: &mut Plan,
    spec: &LevelSpec,
) -> Option<Answer> {
    if spec.stage == Stage::Level(Level::Hard) && !ws.prep.hard.any_enabled() {
        return None;
    }
    for &c in checkpoints_of(spec.stage) {
        if !m.checkpoint_on(c) {
            continue;
        }
        match checkpoints::try_one(c, m, ws, plan, spec) {
            Tried::NotApplicable => {}
            Tried::Missed => ws.telemetry.checkpoints.record(c, false),
            Tried::Hit(answer) => {
                ws.telemetry.checkpoints.record(c, true);
                return Some(answer);
            }
        }
    }
    None
}

/// The level's description in this cycle.
fn level_spec(m: &Model, ws: &Workspace, plan: &Plan, stage: Stage) -> LevelSpec {
    let n = ws.prep.n;
    let depth = match stage {
        Stage::Level(l) => l.index() + 1,
        Stage::Weighted => 2,
    };
    let margins = plan.margins;
    let (kept_safety_rows, chain) = (m.kept_safety_rows, &ws.prep.chain);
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
            let rows = kept_safety_rows + ws.prep.task_dim;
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
        shrink: margins.box_shrink(depth),
        row_relax: margins.row_relax(depth),
        safety_relax: (depth >= 3).then(|| margins.safety_relax(depth)),
    }
}

/// Keeps the level's optimum for the levels below (and as the answer should the budget run
/// out); [`Answer::Cycle`] when the cycle's torque is decided.
fn keep_optimum(m: &Model, ws: &mut Workspace, plan: &Plan, spec: &LevelSpec) -> Answer {
    let scratch = &mut ws.scratch;
    let scaling = &ws.prep.scaling;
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
            let damped_task = level == Level::Task && plan.task == TaskForm::Damped;
            if level == last || damped_task || level == Level::Posture {
                scaling.tau_of_u(&scratch.u_kept, &mut scratch.tau);
                if damped_task && last >= Level::Posture {
                    // The damped task level is strictly convex: nothing is left for the
                    // posture.
                    ws.telemetry.levels[Level::Posture.index()].status =
                        crate::LevelStatus::Inactive;
                }
                return Answer::Cycle;
            }
            if plan.safety == SafetyForm::OneSided
                && level == Level::Safety
                && ws.prep.chain.with_safety
            {
                // Below a one-sided level nothing is kept but the row: the kept task rows
                // of level 4 span the task's row space (the chain without the safety rows).
                ws.prep
                    .build_chain(m.settings.tolerances.rank, SafetyRows::LeftOut);
            }
            Answer::Level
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
