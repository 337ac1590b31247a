use super::*;

impl QpController {
    pub(super) fn solve_weighted(&mut self) -> Result<(), FallbackKind> {
        let fast = self.fast();
        let eps = self.settings.tolerances.box_margin;
        let sig = self.settings.tolerances.soft_margin;
        let accept = self.settings.solver.accept_almost_solved;
        let wt = self.settings.weights.clone();
        let last = self.settings.lowest_level;
        let n = self.pr.n;
        let (ws, wtk, wp) = self.weights_now(&wt, last);
        self.pr.row_shift = -sig;
        let oneside = self.pr.oneside && ws > 0.0;
        // Closed form: H q̈ = g. With a one-sided safety row the objective is piecewise
        // quadratic; exactly one of its two pieces holds at the optimum: the optimum without the
        // safety term if it meets the row, else the optimum with the squared row (which then
        // violates it).
        self.weighted_closed_form(ws, wtk, wp, !oneside);
        let mut stepped = false;
        if oneside && !(self.pr.qdd_safety_margin(&self.sc.x) >= 0.0) {
            self.weighted_closed_form(ws, wtk, wp, true);
            stepped = true;
        }
        self.tau_from_x();
        self.sc.tau_c.copy_from_slice(&self.sc.tau);
        // Level 1; when no candidate meets every row, first the weighted QP itself by the exact
        // active-set path with the level-1 rows at level 1's bounds (see `optimistic_strict`).
        let optimistic = fast && last > Level::Hard;
        if !self.level1_with(eps, !optimistic)? {
            self.pr.s_star.iter_mut().for_each(|v| *v = 0.0);
            self.fill_weighted(eps, 0.0, (ws, wtk, wp), oneside);
            if self.qp.w.solve_active_set(0, ACTIVE_SET_STEPS) {
                // s* = 0 certified; the weighted QP with its own margins from that working set.
                self.fill_weighted(0.0, sig, (ws, wtk, wp), oneside);
                self.qp.w.solve_active_set(0, ACTIVE_SET_STEPS);
                self.tel.levels[Level::Hard.index()].status = LevelStatus::FastPath;
                self.tel.weighted.status = LevelStatus::FastPath;
                let (pr, sc) = (&self.pr, &mut self.sc);
                sc.u_anchor.copy_from_slice(&self.qp.w.x()[..n]);
                pr.tau_of_u(&sc.u_anchor, &mut sc.tau);
                return Ok(());
            }
            self.level1(eps)?;
        }
        if last == Level::Hard {
            let (pr, sc) = (&self.pr, &mut self.sc);
            pr.tau_of_u(&sc.u, &mut sc.tau);
            return Ok(());
        }
        self.sc.tau.copy_from_slice(&self.sc.tau_c);
        if fast && self.check_tau(0.0, false) {
            self.tel.weighted.status = LevelStatus::FastPath;
            self.tel.unconstrained = !stepped;
            return Ok(());
        }
        self.fill_weighted(0.0, sig, (ws, wtk, wp), oneside);
        let (pr, qp) = (&self.pr, &mut self.qp.w);
        solve_level(
            qp,
            0,
            fast,
            &mut self.tel.weighted,
            &mut self.tel.solver_calls,
            &mut self.tel.solver_time,
            accept,
        )?;
        let (sc, x) = (&mut self.sc, qp.x());
        sc.u_anchor.copy_from_slice(&x[..n]);
        pr.tau_of_u(&sc.u_anchor, &mut sc.tau);
        Ok(())
    }

    /// The weighted QP's data: the objective (weights `w` = safety, task, posture) and the rows:
    /// the box shrunk by `shrink`, the level-1 rows relaxed by s* + `extra`, the one-sided safety
    /// row with its slack.
    pub(super) fn fill_weighted(
        &mut self,
        shrink: f64,
        extra: f64,
        w: (f64, f64, f64),
        oneside: bool,
    ) {
        let (ws, wtk, wp) = w;
        let n = self.pr.n;
        let pr = &self.pr;
        let qp = &mut self.qp.w;
        qp.p.fill(0.0);
        qp.q.iter_mut().for_each(|v| *v = 0.0);
        if ws > 0.0 && !pr.oneside {
            accumulate(qp, &pr.r2, &pr.t2, NS, ws);
        }
        accumulate(qp, &pr.r3, &pr.t3, pr.mt, wtk);
        accumulate(qp, &pr.r4, &pr.t4w, n, wp);
        if self.w_slack {
            // ½ w_s (a2 q̈ − c2)² = ½ w_s ν² (srow·u − sbound)² on the violated side: ½ w_s ν² s².
            qp.p[(n, n)] = if oneside {
                ws * pr.snorm * pr.snorm
            } else {
                wp
            };
        }
        scale_objective(qp);
        qp.a.fill(0.0);
        fill_level_rows(pr, &mut qp.a, &mut qp.b, 0, shrink, extra, None);
        if self.w_slack {
            fill_slack_safety_row(pr, &mut qp.a, &mut qp.b, 4 * n + 1, 1.0);
            if !oneside {
                // Inactive safety: the slack stays at 0 (vacuous row, ½ w_p s²).
                for j in 0..=n {
                    qp.a[(4 * n + 1, j)] = 0.0;
                }
                qp.b[4 * n + 1] = 1.0;
            }
        }
    }

    /// `sc.x` = argmin of the weighted objective without inequalities, with or without the
    /// safety term (H q̈ = g by Cholesky; q̈ = 0 if H is singular, which w_p > 0 prevents).
    pub(super) fn weighted_closed_form(&mut self, ws: f64, wtk: f64, wp: f64, with_safety: bool) {
        let pr = &mut self.pr;
        let (n, mt, sc) = (pr.n, pr.mt, &mut self.sc);
        let ws = if with_safety { ws } else { 0.0 };
        let inertia = pr.posture_inertia;
        for i in 0..n {
            for j in 0..n {
                let mut h = if inertia {
                    wp * pr.mass[(i, j)]
                } else if i == j {
                    wp
                } else {
                    0.0
                };
                if ws > 0.0 {
                    for k in 0..NS {
                        h += ws * pr.a2[(k, i)] * pr.a2[(k, j)];
                    }
                }
                for k in 0..mt {
                    h += wtk * pr.a3[(k, i)] * pr.a3[(k, j)];
                }
                pr.hw[(i, j)] = h;
            }
            let mut g = if inertia {
                wp * (0..n).map(|j| pr.mass[(i, j)] * pr.c4[j]).sum::<f64>()
            } else {
                wp * pr.c4[i]
            };
            if ws > 0.0 {
                for k in 0..NS {
                    g += ws * pr.a2[(k, i)] * pr.c2[k];
                }
            }
            for k in 0..mt {
                g += wtk * pr.a3[(k, i)] * pr.c3[k];
            }
            pr.gw[i] = g;
        }
        let mut ok = cholesky(&mut pr.hw, n);
        if ok {
            sc.x.copy_from_slice(&pr.gw);
            cholesky_solve(&pr.hw, n, &mut sc.x);
            ok = sc.x.iter().all(|v| v.is_finite());
        }
        if !ok {
            sc.x.iter_mut().for_each(|v| *v = 0.0);
        }
    }

    /// Effective weights (safety, task, posture) of this cycle.
    pub(super) fn weights_now(&self, w: &crate::Weights, last: Level) -> (f64, f64, f64) {
        let ws = if self.pr.safety_on {
            w.safety * self.pr.activity
        } else {
            0.0
        };
        let wt = if last >= Level::Task { w.task } else { 0.0 };
        let wp = if last >= Level::Posture {
            w.posture
        } else {
            1e-12 * w.posture.max(1.0)
        };
        (ws, wt, wp)
    }
}
