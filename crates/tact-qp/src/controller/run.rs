use super::*;

/// A strictly convex level (P positive definite: the damped task level, the posture level, the
/// weighted QP): first the exact active-set path from the last optimum's active rows (when the
/// fast paths are on), else Clarabel, whose active rows become the next guess.
pub(super) fn solve_level(
    qp: &mut DenseQp,
    n_eq: usize,
    fast: bool,
    slot: &mut LevelTelemetry,
    calls: &mut u32,
    time: &mut f64,
    accept_almost: bool,
) -> Result<(), FallbackKind> {
    if fast && qp.solve_active_set(n_eq, ACTIVE_SET_STEPS) {
        slot.status = LevelStatus::FastPath;
        return Ok(());
    }
    run_qp(qp, slot, calls, time, accept_almost)?;
    qp.record_active(n_eq);
    Ok(())
}

/// Runs one Clarabel solve and records it.
pub(super) fn run_qp(
    qp: &mut DenseQp,
    slot: &mut LevelTelemetry,
    calls: &mut u32,
    time: &mut f64,
    accept_almost: bool,
) -> Result<(), FallbackKind> {
    if !qp.upload() {
        slot.status = LevelStatus::Failed(SolverStatus::Unsolved);
        return Err(FallbackKind::SolverStatus);
    }
    let info = qp.solve();
    *calls += 1;
    *time += info.solve_time;
    slot.solver_status = Some(info.status);
    slot.iterations = info.iterations;
    slot.solve_time = info.solve_time;
    let ok = info.status == SolverStatus::Solved
        || (accept_almost && info.status == SolverStatus::AlmostSolved);
    if !ok {
        slot.status = LevelStatus::Failed(info.status);
        return Err(if info.status == SolverStatus::MaxTime {
            FallbackKind::Timeout
        } else {
            FallbackKind::SolverStatus
        });
    }
    if qp.x().iter().any(|v| !v.is_finite()) {
        slot.status = LevelStatus::Failed(info.status);
        return Err(FallbackKind::NonFiniteOutput);
    }
    slot.status = LevelStatus::Solved;
    Ok(())
}
