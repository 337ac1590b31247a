use super::*;

impl QpController {
    /// Finds the minimal violation s* of the level-1 rows under the box shrunk by `shrink`.
    /// `sc.tau` holds a candidate torque on entry; on return `sc.u` holds a level-1 solution.
    pub(super) fn level1(&mut self, shrink: f64) -> Result<(), FallbackKind> {
        self.level1_with(shrink, true).map(|_| ())
    }

    /// [`Self::level1`]; with `solve` false, returns `Ok(false)` instead of calling Clarabel
    /// when no candidate meets every row (the caller then tries something else first).
    pub(super) fn level1_with(&mut self, shrink: f64, solve: bool) -> Result<bool, FallbackKind> {
        let fast = self.fast();
        let pr = &mut self.pr;
        let sc = &mut self.sc;
        let slot = &mut self.tel.levels[Level::Hard.index()];
        let n = pr.n;
        if !pr.soft_on.iter().any(|&b| b) {
            pr.s_star.iter_mut().for_each(|v| *v = 0.0);
            slot.status = LevelStatus::Inactive;
            let ok = pr.u_of_tau(&sc.tau, &mut sc.u);
            if !ok {
                sc.u.iter_mut().for_each(|v| *v = 0.0);
            }
            pr.clamp_u(&mut sc.u, shrink);
            return Ok(true);
        }
        if fast {
            // Any point of the box meeting every row certifies s* = 0 (exact): the closed-form
            // optimum of the levels below, then it, τ_prev and h clamped into the box, then the
            // closed-form optimum projected onto the rows it violates.
            for cand in 0..5 {
                let src: &[f64] = match cand {
                    0 | 1 | 4 => &sc.tau,
                    2 => &pr.tau_prev,
                    _ => &pr.bias,
                };
                let ok = if cand == 0 {
                    pr.u_of_tau(src, &mut sc.u)
                } else {
                    pr.u_of_tau_lenient(src, &mut sc.u);
                    pr.clamp_u(&mut sc.u, shrink);
                    true
                };
                if cand == 4 {
                    // The closed-form torque moved onto the rows it violates.
                    pr.project_rows(&mut sc.u, shrink, 1e-9);
                }
                if ok && pr.feasible(&sc.u, shrink, false, 0.0, None) {
                    pr.s_star.iter_mut().for_each(|v| *v = 0.0);
                    slot.status = LevelStatus::FastPath;
                    return Ok(true);
                }
            }
        }
        if !solve {
            return Ok(false);
        }
        // Clarabel: min Σ (½ s² + s) s.t. box, rows − s ≤ b, s ≥ 0. (With ½‖s‖² alone the
        // objective near s = 0 is below the gap tolerance and s would only be resolved to ~1e-5.)
        // This problem is always feasible; should Clarabel still fail on it (with violations of
        // hundreds of row units, e.g. a barrier row while a head moves fast inside d_min, it
        // declared it infeasible), it is solved once more with the slacks scaled, s = S s',
        // S = the largest violation at the closed-form torque clamped into the box (which resolves
        // small violations less finely, hence only as a retry).
        pr.u_of_tau_lenient(&sc.tau, &mut sc.u);
        pr.clamp_u(&mut sc.u, shrink);
        pr.violation(&sc.u, &mut sc.viol);
        let big = sc.viol.iter().fold(1.0f64, |a, &v| a.max(v));
        let big = if big.is_finite() { big } else { 1.0 };
        let accept = self.settings.solver.accept_almost_solved;
        let mut scale = 1.0;
        loop {
            let qp = &mut self.qp.l1;
            qp.p.fill(0.0);
            qp.q.iter_mut().for_each(|v| *v = 0.0);
            for j in n..(2 * n + 1) {
                qp.p[(j, j)] = 1.0;
                qp.q[j] = 1.0 / scale;
            }
            qp.a.fill(0.0);
            fill_box(pr, &mut qp.a, &mut qp.b, 0, shrink);
            for r in 0..(2 * n + 1) {
                let row = 2 * n + r;
                if pr.soft_on[r] {
                    for j in 0..n {
                        qp.a[(row, j)] = pr.soft_a[(r, j)];
                    }
                    qp.a[(row, n + pr.slack_of(r))] = -scale;
                    qp.b[row] = pr.soft_b[r] + pr.row_shift;
                } else {
                    qp.b[row] = 1.0;
                }
            }
            for k in 0..(n + 1) {
                let row = 4 * n + 1 + k;
                qp.a[(row, n + k)] = -1.0;
                qp.b[row] = 0.0;
            }
            let res = run_qp(
                qp,
                slot,
                &mut self.tel.solver_calls,
                &mut self.tel.solver_time,
                accept,
            );
            match res {
                Ok(()) => break,
                Err(FallbackKind::SolverStatus) if scale == 1.0 && big > 1.0 => scale = big,
                Err(e) => return Err(e),
            }
        }
        let x = self.qp.l1.x();
        sc.u.copy_from_slice(&x[..n]);
        pr.violation(&sc.u, &mut sc.viol);
        for k in 0..(n + 1) {
            pr.s_star[k] = sc.viol[k].max(scale * x[n + k]).max(0.0);
        }
        self.tel.hard_violation = pr.s_star.iter().fold(0.0, |a: f64, &b| a.max(b));
        Ok(true)
    }
}
