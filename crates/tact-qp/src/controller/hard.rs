//! Level 1 (hard), shared by both resolutions: the minimal violation s* of the joint-limit and
//! barrier rows under the hard torque box, kept as a bound for every level below.
//!
//! The rows may be infeasible together with the box (a joint too fast to stop in one step, a
//! head moving inside d_min), so level 1 minimises Σ(½s² + s) over one slack per joint and one
//! for the barrier, which is always feasible. The linear term matters: with ½‖s‖² alone the
//! objective near s = 0 is below Clarabel's gap tolerance and s would only be resolved to ~1e-5.

use super::QpController;
use super::assemble::fill_hard;
use super::run::{Slot, run_clarabel};
use super::slack::EXACT_PROXIMAL;
use crate::settings::Level;
use crate::telemetry::{FallbackKind, LevelStatus};

impl QpController {
    /// Finds the minimal violation s* of the level-1 rows under the box shrunk by `shrink`.
    /// `scratch.tau` holds a candidate torque on entry; on return `scratch.u` holds a level-1
    /// solution.
    pub(super) fn solve_hard(&mut self, shrink: f64) -> Result<(), FallbackKind> {
        self.solve_hard_with(shrink, true).map(|_| ())
    }

    /// [`Self::solve_hard`]; with `use_clarabel` false, returns `Ok(false)` instead of calling
    /// Clarabel when no candidate meets every row and s* > 0 is not certain (the caller then
    /// tries something else first, which assumes s* = 0).
    pub(super) fn solve_hard_with(
        &mut self,
        shrink: f64,
        use_clarabel: bool,
    ) -> Result<bool, FallbackKind> {
        let fast = self.fast();
        let (prep, scratch) = (&mut self.prep, &mut self.scratch);
        let status = &mut self.telemetry.levels[Level::Hard.index()].status;
        let n = prep.n;
        if !prep.hard.enabled.iter().any(|&b| b) {
            prep.hard.min_violation.iter_mut().for_each(|v| *v = 0.0);
            *status = LevelStatus::Inactive;
            let ok = prep.scaling.u_of_tau(&scratch.tau, &mut scratch.u);
            if !ok {
                scratch.u.iter_mut().for_each(|v| *v = 0.0);
            }
            prep.scaling.clamp_u(&mut scratch.u, shrink);
            return Ok(true);
        }
        if fast && prep.hard_candidate(&scratch.tau, &mut scratch.u, shrink) {
            prep.hard.min_violation.iter_mut().for_each(|v| *v = 0.0);
            *status = LevelStatus::FastPath;
            return Ok(true);
        }
        // Rows that conflict by themselves make s* > 0 certain: the caller's own attempt, which
        // assumes s* = 0, and the projection onto the rows would both fail.
        let positive = fast && prep.slack_lower_bounds();
        if !positive {
            if !use_clarabel {
                return Ok(false);
            }
            // After the caller's own attempt (`use_clarabel` false), which, when it succeeds,
            // solves more than level 1.
            if fast && prep.hard_projection(&scratch.tau, &mut scratch.u, shrink) {
                prep.hard.min_violation.iter_mut().for_each(|v| *v = 0.0);
                *status = LevelStatus::FastPath;
                return Ok(true);
            }
        }
        let certified = fast
            && ((positive && prep.attain_lower_bounds(&scratch.tau, &mut scratch.u, shrink))
                || self.hard_vertex(shrink));
        if certified {
            let hard = &self.prep.hard;
            self.telemetry.hard_violation =
                hard.min_violation.iter().fold(0.0, |a: f64, &b| a.max(b));
            self.telemetry.levels[Level::Hard.index()].status = LevelStatus::FastPath;
            return Ok(true);
        }
        if !use_clarabel && !positive {
            return Ok(false);
        }
        let (prep, scratch) = (&mut self.prep, &mut self.scratch);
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
        let accept = self.settings.solver.accept_almost_solved;
        let mut scale = 1.0;
        loop {
            let qp = &mut self.solvers.hard;
            fill_hard(prep, qp, shrink, scale);
            let result = run_clarabel(qp, &mut self.telemetry, Slot::Level(Level::Hard), accept);
            match result {
                Ok(()) => break,
                Err(FallbackKind::SolverStatus) if scale == 1.0 && largest > 1.0 => scale = largest,
                Err(e) => return Err(e),
            }
        }
        // The next cycle's vertex certificate starts from this working set. With the fast paths
        // on, Clarabel's point is polished to the exact KKT point of that working set where it
        // certifies (see `slack`): s* is then the same to round-off whichever way it was found,
        // and the levels below, which are sensitive to it, do not depend on the path taken.
        let qp = &mut self.solvers.hard;
        qp.record_active(0);
        if fast {
            if scale != 1.0 {
                fill_hard(prep, qp, shrink, 1.0);
            }
            let n = prep.n;
            scratch.u.copy_from_slice(&qp.x()[..n]);
            if qp.solve_exact_on_guess(0, Some((EXACT_PROXIMAL, &scratch.u))) {
                scale = 1.0;
            }
        }
        let x = self.solvers.hard.x();
        scratch.u.copy_from_slice(&x[..n]);
        prep.hard.violation(&scratch.u, &mut scratch.violation);
        let hard = &mut prep.hard;
        for k in 0..(n + 1) {
            hard.min_violation[k] = scratch.violation[k].max(scale * x[n + k]).max(0.0);
        }
        self.telemetry.hard_violation = hard.min_violation.iter().fold(0.0, |a: f64, &b| a.max(b));
        Ok(true)
    }
}
