//! Per-cycle telemetry and cumulative fallback counters.

pub use clarabel::solver::SolverStatus;

use crate::export::ClarabelProblem;
use crate::settings::{Checkpoint, Level, Resolution};

/// What happened to one level (or to the weighted QP) in the last cycle.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum LevelStatus {
    /// Not reached this cycle (a fallback happened before, or the level is below
    /// [`crate::QpSettings::lowest_level`], or the other resolution ran).
    #[default]
    NotRun,
    /// The level had nothing to do: safety activity at or below the activation threshold, hard
    /// level without any joint-limit or barrier row that can bind.
    Inactive,
    /// Solved exactly without Clarabel: its closed-form optimum satisfied every inequality (or, for
    /// the hard level, a point with zero violation was found; for the posture level, no freedom
    /// was left).
    FastPath,
    /// Solved by Clarabel with status `Solved` (or `AlmostSolved` when accepted).
    Solved,
    /// Clarabel returned this status; the cycle fell back.
    Failed(SolverStatus),
}

/// Telemetry of one level in the last cycle.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct LevelTelemetry {
    /// Outcome of the level.
    pub status: LevelStatus,
    /// Clarabel's status when Clarabel ran for this level.
    pub solver_status: Option<SolverStatus>,
    /// Clarabel iterations (0 when it did not run).
    pub iterations: u32,
    /// Clarabel's own solve time \[s\] (0 when it did not run).
    pub solve_time: f64,
    /// The checkpoint that answered the level without its QP being solved (`None`: solved, by
    /// the active-set method when [`LevelStatus::FastPath`], else by Clarabel; or inactive).
    pub checkpoint: Option<Checkpoint>,
}

impl LevelTelemetry {
    /// True when the level's fast path hit.
    pub fn fast_path_hit(&self) -> bool {
        self.status == LevelStatus::FastPath
    }
}

/// Why a cycle fell back to the safe torque.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum FallbackKind {
    /// Clarabel returned a status other than `Solved` (and not an accepted `AlmostSolved`),
    /// other than `MaxTime`; also a rejected data update.
    SolverStatus,
    /// Clarabel hit its time limit (`MaxTime`).
    Timeout,
    /// A NaN or infinite number in the cycle's input.
    NonFiniteInput,
    /// A finite but invalid input: wrong buffer shape (or a number of further barrier points other
    /// than the problem's), M or W_T not symmetric positive definite, a zero normal on an enabled
    /// barrier row. (A bad limit, step or gain is refused
    /// once, by [`crate::QpController::new`]: [`crate::BuildError::BadProblem`].)
    InvalidInput,
    /// The solution contained a non-finite number.
    NonFiniteOutput,
    /// The cycle's time budget ([`crate::QpSettings::budget`]) ran out before level 1 had a point
    /// (see [`DeadlineEvent`]).
    Deadline,
}

/// Where a cycle ran out of its time budget ([`crate::QpSettings::budget`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum DeadlineCause {
    /// The budget was spent before this problem's Clarabel solve could start (the clock is read
    /// before every solve).
    BeforeSolve(ClarabelProblem),
    /// This problem's Clarabel solve was stopped by the budget (the clock is read at every
    /// interior-point iteration).
    InSolve(ClarabelProblem),
}

impl DeadlineCause {
    /// The problem that could not be solved in time.
    pub fn problem(self) -> ClarabelProblem {
        match self {
            Self::BeforeSolve(p) | Self::InSolve(p) => p,
        }
    }
}

/// A cycle that ran out of its time budget, and what it returned instead of its optimum.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct DeadlineEvent {
    /// Where the budget ran out.
    pub cause: DeadlineCause,
    /// The level whose optimum the torque is (the last level finished: it meets level 1, the
    /// torque box and the rate box), or `None` when level 1 had no point yet and the torque is
    /// the safe fallback torque ([`FallbackKind::Deadline`]).
    pub answer: Option<Level>,
}

/// Cumulative deadline events since construction, by cause, indexed like
/// [`ClarabelProblem::ALL`] (hard, safety, task, posture, weighted).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct DeadlineCounts {
    /// [`DeadlineCause::BeforeSolve`], per problem.
    pub before_solve: [u64; 5],
    /// [`DeadlineCause::InSolve`], per problem.
    pub in_solve: [u64; 5],
}

impl DeadlineCounts {
    /// Events of one cause.
    pub fn get(&self, cause: DeadlineCause) -> u64 {
        match cause {
            DeadlineCause::BeforeSolve(p) => self.before_solve[p.index()],
            DeadlineCause::InSolve(p) => self.in_solve[p.index()],
        }
    }

    pub(crate) fn bump(&mut self, cause: DeadlineCause) {
        match cause {
            DeadlineCause::BeforeSolve(p) => self.before_solve[p.index()] += 1,
            DeadlineCause::InSolve(p) => self.in_solve[p.index()] += 1,
        }
    }

    /// Sum over all causes.
    pub fn total(&self) -> u64 {
        self.before_solve.iter().sum::<u64>() + self.in_solve.iter().sum::<u64>()
    }
}

/// Outcome of the last cycle.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Outcome {
    /// No cycle yet.
    #[default]
    NoCycle,
    /// The torque is the QP optimum (clamped onto the exact torque box, a move within the
    /// solver's feasibility tolerance).
    Optimal,
    /// The torque is the safe fallback torque.
    Fallback(FallbackKind),
    /// The time budget ran out after level 1 had a point: the torque is the optimum of the last
    /// level finished ([`DeadlineEvent::answer`]), within every hard limit.
    Deadline(DeadlineEvent),
}

/// Cumulative fallback counters since construction, one per [`FallbackKind`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct FallbackCounts {
    /// [`FallbackKind::SolverStatus`].
    pub solver_status: u64,
    /// [`FallbackKind::Timeout`].
    pub timeout: u64,
    /// [`FallbackKind::NonFiniteInput`].
    pub non_finite_input: u64,
    /// [`FallbackKind::InvalidInput`].
    pub invalid_input: u64,
    /// [`FallbackKind::NonFiniteOutput`].
    pub non_finite_output: u64,
    /// [`FallbackKind::Deadline`].
    pub deadline: u64,
}

impl FallbackCounts {
    /// Counter of one kind.
    pub fn get(&self, kind: FallbackKind) -> u64 {
        match kind {
            FallbackKind::SolverStatus => self.solver_status,
            FallbackKind::Timeout => self.timeout,
            FallbackKind::NonFiniteInput => self.non_finite_input,
            FallbackKind::InvalidInput => self.invalid_input,
            FallbackKind::NonFiniteOutput => self.non_finite_output,
            FallbackKind::Deadline => self.deadline,
        }
    }

    pub(crate) fn bump(&mut self, kind: FallbackKind) {
        match kind {
            FallbackKind::SolverStatus => self.solver_status += 1,
            FallbackKind::Timeout => self.timeout += 1,
            FallbackKind::NonFiniteInput => self.non_finite_input += 1,
            FallbackKind::InvalidInput => self.invalid_input += 1,
            FallbackKind::NonFiniteOutput => self.non_finite_output += 1,
            FallbackKind::Deadline => self.deadline += 1,
        }
    }

    /// Sum over all kinds.
    pub fn total(&self) -> u64 {
        self.solver_status
            + self.timeout
            + self.non_finite_input
            + self.invalid_input
            + self.non_finite_output
            + self.deadline
    }
}

/// Cumulative checkpoint counters since construction, indexed by [`Checkpoint::index`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct CheckpointCounts {
    /// How often each checkpoint was tried.
    pub tried: [u64; 4],
    /// How often it certified its level.
    pub hit: [u64; 4],
}

impl CheckpointCounts {
    pub(crate) fn record(&mut self, c: Checkpoint, hit: bool) {
        self.tried[c.index()] += 1;
        self.hit[c.index()] += u64::from(hit);
    }
}

/// Telemetry of the last cycle plus cumulative counters.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Telemetry {
    /// Number of cycles run since construction.
    pub cycles: u64,
    /// Outcome of the last cycle.
    pub outcome: Outcome,
    /// Resolution used in the last cycle (`None` before the first cycle).
    pub resolution: Option<Resolution>,
    /// Per level, indexed by [`Level::index`] (in weighted mode only the hard level is used
    /// there; the weighted QP is in [`Telemetry::weighted`]).
    pub levels: [LevelTelemetry; 4],
    /// The weighted QP (weighted mode only).
    pub weighted: LevelTelemetry,
    /// Cumulative fallbacks by kind.
    pub fallbacks: FallbackCounts,
    /// Cumulative checkpoint attempts and hits.
    pub checkpoints: CheckpointCounts,
    /// The deadline event of the last cycle, if its budget ran out.
    pub deadline: Option<DeadlineEvent>,
    /// Cumulative deadline events by cause (those that fell back are also in
    /// [`Telemetry::fallbacks`] as [`FallbackKind::Deadline`]).
    pub deadline_events: DeadlineCounts,
    /// Minimal violation s* of the level-1 rows found this cycle (∞-norm, normalised row units;
    /// 0 when every joint-limit and barrier row can be met).
    pub hard_violation: f64,
    /// Minimal violation s₂* of the one-sided safety row found this cycle [m/s²] (0 when it can
    /// be met, or when the level is not one-sided or inactive).
    pub safety_violation: f64,
    /// The torque box and the rate box did not intersect (τ_prev outside the torque box by more
    /// than Δτ_max); the torque box won and the rate limit was relaxed this cycle.
    pub rate_limit_relaxed: bool,
    /// The torque is the closed-form optimum of the levels without any inequality (strict: the
    /// hierarchy; weighted: the weighted objective's minimiser): no limit, barrier or one-sided
    /// safety row is active. False when any inequality shaped the result (whether the active-set
    /// path or Clarabel found it) or the cycle fell back.
    pub unconstrained: bool,
    /// Number of Clarabel solves this cycle (a solve repeated with iterative refinement counts
    /// twice).
    pub solver_calls: u32,
    /// Sum of Clarabel's own solve times this cycle \[s\].
    pub solver_time: f64,
    /// Wall time of the whole `solve` call \[s\].
    pub cycle_time: f64,
}

impl Telemetry {
    /// Telemetry of one level.
    pub fn level(&self, level: Level) -> &LevelTelemetry {
        &self.levels[level.index()]
    }
}
