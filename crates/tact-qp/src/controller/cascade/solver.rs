//! Solving one level's QP once its data is written: the two solvers of tact behind one trait,
//! [`LevelSolver`]: the exact active-set method ([`ActiveSetSolver`]) and Clarabel
//! ([`ClarabelSolver`]). [`solve_level`] runs the primary solver the settings name
//! ([`crate::LevelSolverKind`]) and Clarabel where the active-set method does not settle.
//!
//! A Clarabel status other than `Solved` (or `AlmostSolved` when accepted), or a non-finite
//! solution, ends the cycle in the fallback: a level's optimum is the constraint set of the
//! levels below, so a wrong one cannot be passed on.

use clarabel::solver::SolverStatus;

use super::Model;
use super::slack::minimal_violation_kkt;
use crate::export::ClarabelProblem;
use crate::qp::DenseQp;
use crate::settings::{Level, LevelSolverKind};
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

/// Working-set changes the active-set method may make on a level of `nv` variables before it
/// leaves the level to Clarabel: three per variable. A vertex reached from an empty start takes nv
/// additions; the rest leaves room for rows that leave and enter again. (A fixed budget of 12 sent
/// the weighted QP, nv = 8, to Clarabel in 2 of the recorded cycles.)
pub(super) fn active_set_steps(nv: usize) -> usize {
    3 * nv
}

/// The form of a level's QP, which decides what a solver may do with it.
#[derive(Debug, Clone, Copy)]
pub(super) enum QpForm {
    /// A least-squares level whose `kept` leading rows are equalities (the kept optimum of the
    /// levels above). The active-set method needs P ≻ 0 (the damped task level, the posture
    /// level, the weighted QP) and does not settle otherwise.
    LeastSquares { kept: usize },
    /// A level whose P may be singular and is no minimal violation (the safety objective):
    /// Clarabel's alone.
    Semidefinite,
    /// A minimal-violation level: u (n variables, P zero on them), then the slacks (level 1, the
    /// one-sided level 2).
    MinViolation { n: usize },
}

/// What a solve is recorded as, and the scratch it may use.
pub(super) struct SolveRun<'a> {
    telemetry: &'a mut Telemetry,
    slot: Slot,
    /// Accept Clarabel's `AlmostSolved`.
    accept_almost: bool,
    /// n entries of scratch (the proximal centre of a minimal-violation level).
    centre: &'a mut [f64],
}

impl<'a> SolveRun<'a> {
    /// A solve of the level `slot` recorded in `telemetry`, with `centre` (n entries) as
    /// scratch.
    pub(super) fn new(
        m: &Model,
        telemetry: &'a mut Telemetry,
        slot: Slot,
        centre: &'a mut [f64],
    ) -> Self {
        Self {
            telemetry,
            slot,
            accept_almost: m.settings.solver.accept_almost_solved,
            centre,
        }
    }
}

/// A solver's answer: `Ok(true)`, the optimum is in [`DenseQp::x`]; `Ok(false)`, the solver does
/// not settle the level (the next one runs); `Err`, the cycle ends in the fallback (or at its
/// deadline).
type Settled = Result<bool, FallbackKind>;

/// One of tact's two QP solvers, as a level sees it.
pub(super) trait LevelSolver {
    /// Solves `qp` (its data written).
    fn solve(&self, qp: &mut DenseQp, form: QpForm, run: &mut SolveRun) -> Settled;
}

/// The exact active-set method: from the last optimum's active rows (a minimal-violation level:
/// from each slack's most demanding row at u = 0, with a proximal term, then the level's own KKT
/// system on the working set found), accepted only where every KKT condition holds.
pub(super) struct ActiveSetSolver;

/// Clarabel, the interior-point method; its active rows become the active-set method's next
/// guess.
pub(super) struct ClarabelSolver;

impl LevelSolver for ActiveSetSolver {
    fn solve(&self, qp: &mut DenseQp, form: QpForm, run: &mut SolveRun) -> Settled {
        let solved = match form {
            QpForm::LeastSquares { kept } => qp.solve_active_set(kept, active_set_steps(qp.nv)),
            QpForm::Semidefinite => false,
            QpForm::MinViolation { n } => minimal_violation_kkt(qp, n, run.centre),
        };
        if solved {
            slot_mut(run.telemetry, run.slot).status = LevelStatus::FastPath;
        }
        Ok(solved)
    }
}

impl LevelSolver for ClarabelSolver {
    fn solve(&self, qp: &mut DenseQp, form: QpForm, run: &mut SolveRun) -> Settled {
        run_clarabel(qp, run.telemetry, run.slot, run.accept_almost)?;
        match form {
            QpForm::LeastSquares { kept } => qp.record_active(kept),
            QpForm::Semidefinite => {}
            // The polish of level 1 starts from this working set (see `hard`).
            QpForm::MinViolation { .. } => qp.record_active(0),
        }
        Ok(true)
    }
}

/// The solver of a kind.
fn solver(kind: LevelSolverKind) -> &'static dyn LevelSolver {
    match kind {
        LevelSolverKind::ActiveSet => &ActiveSetSolver,
        LevelSolverKind::Clarabel => &ClarabelSolver,
    }
}

/// Solves a level with the `primary` solver, then with Clarabel where it does not settle.
/// Returns the solver that settled it.
pub(super) fn solve_level(
    primary: LevelSolverKind,
    qp: &mut DenseQp,
    form: QpForm,
    run: &mut SolveRun,
) -> Result<LevelSolverKind, FallbackKind> {
    if primary != LevelSolverKind::Clarabel && solver(primary).solve(qp, form, run)? {
        return Ok(primary);
    }
    ClarabelSolver.solve(qp, form, run)?;
    Ok(LevelSolverKind::Clarabel)
}

/// Runs one Clarabel solve and records it.
fn run_clarabel(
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
