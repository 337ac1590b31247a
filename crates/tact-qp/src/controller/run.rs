//! Solving one level's QP once its data is written: the exact active-set path or Clarabel, with
//! the telemetry of the solve.
//!
//! A Clarabel status other than `Solved` (or `AlmostSolved` when accepted), or a non-finite
//! solution, ends the cycle in the fallback: a level's optimum is the constraint set of the
//! levels below, so a wrong one cannot be passed on.

use clarabel::solver::SolverStatus;

use super::active_set_steps;
use crate::export::ClarabelProblem;
use crate::qp::DenseQp;
use crate::settings::Level;
use crate::telemetry::{
    DeadlineCause, DeadlineEvent, FallbackKind, LevelStatus, LevelTelemetry, Telemetry,
};

/// Where a solve is recorded in the telemetry.
#[derive(Debug, Clone, Copy)]
pub(super) enum Slot {
    Level(Level),
    Weighted,
}

impl Slot {
    fn problem(self) -> ClarabelProblem {
        match self {
            Slot::Level(Level::Hard) => ClarabelProblem::Hard,
            Slot::Level(Level::Safety) => ClarabelProblem::Safety,
            Slot::Level(Level::Task) => ClarabelProblem::Task,
            Slot::Level(Level::Posture) => ClarabelProblem::Posture,
            Slot::Weighted => ClarabelProblem::Weighted,
        }
    }
}

/// Ends the cycle at its deadline (the caller returns the best answer it has).
fn deadline(telemetry: &mut Telemetry, cause: DeadlineCause) -> Result<(), FallbackKind> {
    telemetry.deadline = Some(DeadlineEvent {
        cause,
        answer: None,
    });
    Err(FallbackKind::Deadline)
}

fn slot_mut(telemetry: &mut Telemetry, slot: Slot) -> &mut LevelTelemetry {
    match slot {
        Slot::Level(l) => &mut telemetry.levels[l.index()],
        Slot::Weighted => &mut telemetry.weighted,
    }
}

/// A strictly convex level (P positive definite: the damped task level, the posture level, the
/// weighted QP): first the exact active-set path from the last optimum's active rows (when the
/// fast paths are on), else Clarabel, whose active rows become the next guess. `kept_rows`
/// leading rows are equalities.
pub(super) fn solve_convex_level(
    qp: &mut DenseQp,
    kept_rows: usize,
    fast: bool,
    telemetry: &mut Telemetry,
    slot: Slot,
    accept_almost: bool,
) -> Result<(), FallbackKind> {
    if fast && qp.solve_active_set(kept_rows, active_set_steps(qp.nv)) {
        slot_mut(telemetry, slot).status = LevelStatus::FastPath;
        return Ok(());
    }
    run_clarabel(qp, telemetry, slot, accept_almost)?;
    qp.record_active(kept_rows);
    Ok(())
}

/// Runs one Clarabel solve and records it.
pub(super) fn run_clarabel(
    qp: &mut DenseQp,
    telemetry: &mut Telemetry,
    slot: Slot,
    accept_almost: bool,
) -> Result<(), FallbackKind> {
    if qp.deadline_passed() {
        return deadline(telemetry, DeadlineCause::BeforeSolve(slot.problem()));
    }
    if !qp.upload() {
        slot_mut(telemetry, slot).status = LevelStatus::Failed(SolverStatus::Unsolved);
        return Err(FallbackKind::SolverStatus);
    }
    let info = qp.solve();
    telemetry.solver_calls += info.solves;
    telemetry.solver_time += info.solve_time;
    let record = slot_mut(telemetry, slot);
    record.solver_status = Some(info.status);
    record.iterations = info.iterations;
    record.solve_time = info.solve_time;
    if qp.stopped_by_deadline() {
        record.status = LevelStatus::Failed(info.status);
        return deadline(telemetry, DeadlineCause::InSolve(slot.problem()));
    }
    let ok = info.status == SolverStatus::Solved
        || (accept_almost && info.status == SolverStatus::AlmostSolved);
    if !ok {
        record.status = LevelStatus::Failed(info.status);
        return Err(if info.status == SolverStatus::MaxTime {
            FallbackKind::Timeout
        } else {
            FallbackKind::SolverStatus
        });
    }
    if qp.x().iter().any(|v| !v.is_finite()) {
        record.status = LevelStatus::Failed(info.status);
        return Err(FallbackKind::NonFiniteOutput);
    }
    record.status = LevelStatus::Solved;
    Ok(())
}
