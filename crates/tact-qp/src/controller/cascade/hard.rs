//! Level 1 (hard), shared by both resolutions: the minimal violation s* of the joint-limit and
//! barrier rows under the hard torque box, kept as a bound for every level below.
//!
//! The rows may be infeasible together with the box (a joint too fast to stop in one step, a
//! head moving inside d_min), so level 1 minimises Σ(½s² + s) over one slack per joint and one
//! per barrier row, which is always feasible. The linear term matters: with ½‖s‖² alone the
//! objective near s = 0 is below Clarabel's gap tolerance and s would only be resolved to ~1e-5.

use super::assemble::fill_hard;
use super::slack::{EXACT_PROXIMAL, accept_vertex};
use super::solver::{ActiveSetSolver, ClarabelSolver, LevelSolver, QpForm, Slot, SolveRun};
use super::{Answer, Model, Workspace};
use crate::export::ClarabelProblem;
use crate::settings::{Level, LevelSolverKind};
use crate::telemetry::{FallbackKind, LevelStatus};

/// Solves level 1 under the box shrunk by `shrink` (its checkpoints missed): `scratch.tau` holds
/// the closed-form torque on entry; on return `scratch.u` holds a level-1 point and s* is set.
/// The active-set method's optimum is accepted only where its point meets every row relaxed by
/// s*; else Clarabel.
pub(super) fn solve(m: &Model, ws: &mut Workspace, shrink: f64) -> Result<Answer, FallbackKind> {
    let primary = m.primary();
    let (prep, scratch) = (&mut ws.prep, &mut ws.scratch);
    let n = prep.n;
    if !prep.hard.any_enabled() {
        prep.hard.min_violation.iter_mut().for_each(|v| *v = 0.0);
        ws.telemetry.levels[Level::Hard.index()].status = LevelStatus::Inactive;
        if !prep.scaling.u_of_tau(&scratch.tau, &mut scratch.u) {
            scratch.u.iter_mut().for_each(|v| *v = 0.0);
        }
        prep.scaling.clamp_u(&mut scratch.u, shrink);
        return Ok(Answer::Level);
    }
    let slot = Slot::Level(Level::Hard);
    let form = QpForm::MinViolation { n };
    if primary == LevelSolverKind::ActiveSet {
        let qp = ws.solvers.get_mut(ClarabelProblem::Hard);
        fill_hard(prep, qp, shrink, 1.0);
        // From the guess at the origin and centred on the box centre u = 0: the result is
        // then a function of level 1's data alone, like Clarabel's, whatever the lowest level
        // or the last cycles (the levels below are sensitive to s* at round-off level).
        let mut run = SolveRun::new(m, &mut ws.telemetry, slot, &mut scratch.u);
        if ActiveSetSolver.solve(qp, form, &mut run)?
            && accept_vertex(prep, qp.x(), &mut scratch.u, &mut scratch.violation, shrink)
        {
            let hard = &prep.hard;
            ws.telemetry.hard_violation =
                hard.min_violation.iter().fold(0.0, |a: f64, &b| a.max(b));
            return Ok(Answer::Level);
        }
        ws.telemetry.levels[Level::Hard.index()].status = LevelStatus::NotRun;
    }
    // Should Clarabel fail on this always-feasible problem (with violations of hundreds of
    // row units, e.g. a barrier row while a head moves fast inside d_min, it declared it
    // infeasible), it is solved once more with the slacks scaled, s = S s', S = the largest
    // violation at the closed-form torque clamped into the box (which resolves small
    // violations less finely, hence only as a retry).
    prep.scaling.u_of_tau_lenient(&scratch.tau, &mut scratch.u);
    prep.scaling.clamp_u(&mut scratch.u, shrink);
    prep.hard.violation(&scratch.u, &mut scratch.violation);
    let largest = scratch.violation.iter().fold(1.0f64, |a, &v| a.max(v));
    let largest = if largest.is_finite() { largest } else { 1.0 };
    let mut scale = 1.0;
    loop {
        let qp = ws.solvers.get_mut(ClarabelProblem::Hard);
        fill_hard(prep, qp, shrink, scale);
        let mut run = SolveRun::new(m, &mut ws.telemetry, slot, &mut scratch.work_joints);
        match ClarabelSolver.solve(qp, form, &mut run) {
            Ok(_) => break,
            Err(FallbackKind::SolverStatus) if scale == 1.0 && largest > 1.0 => scale = largest,
            Err(e) => return Err(e),
        }
    }
    // With the active-set method as the primary solver, Clarabel's point is polished to the
    // exact KKT point of its working set where it certifies (see `slack`): s* is then the
    // same to round-off whichever solver found it, and the levels below, which are
    // sensitive to it, do not depend on the solver that answered level 1.
    let qp = ws.solvers.get_mut(ClarabelProblem::Hard);
    if primary == LevelSolverKind::ActiveSet {
        if scale != 1.0 {
            fill_hard(prep, qp, shrink, 1.0);
        }
        scratch.u.copy_from_slice(&qp.x()[..n]);
        if qp.solve_exact_on_guess(0, Some((EXACT_PROXIMAL, &scratch.u))) {
            scale = 1.0;
        }
    }
    let x = qp.x();
    scratch.u.copy_from_slice(&x[..n]);
    prep.hard.violation(&scratch.u, &mut scratch.violation);
    let hard = &mut prep.hard;
    for k in 0..hard.min_violation.len() {
        hard.min_violation[k] = scratch.violation[k].max(scale * x[n + k]).max(0.0);
    }
    ws.telemetry.hard_violation = hard.min_violation.iter().fold(0.0, |a: f64, &b| a.max(b));
    Ok(Answer::Level)
}
