use super::*;

impl QpController {
    pub(super) fn solve_strict(&mut self) -> Result<(), FallbackKind> {
        let fast = self.fast();
        let last = self.settings.lowest_level;
        let eps = self.settings.tolerances.box_margin;
        let sig = self.settings.tolerances.soft_margin;
        let accept = self.settings.solver.accept_almost_solved;
        let rank = self.settings.tolerances.rank;
        self.pr.row_shift = -3.0 * sig;
        let n = self.pr.n;
        let oneside = self.pr.oneside;
        let ks = self.ks;

        // Closed-form hierarchy from q̈ = 0. A one-sided safety row is first left out; if that
        // optimum violates it, the row is put on top as an equality (exact: if the optimum of
        // the levels below ignoring a half-space lies outside it, their optimum within it lies
        // on its boundary).
        //
        // With task damping ρ > 0 the task level is ½‖e‖²_W + ½ρ‖q̈ − q̈⁰‖²_M with q̈⁰ this
        // closed form: q̈⁰ is its unconstrained optimum, and with the one-sided row on top its
        // optimum is one rank-one step away. The level is then strictly convex: the posture
        // acts through q̈⁰ and level 4 has nothing left to do.
        let damped = self.pr.rho > 0.0 && last >= Level::Task;
        self.pr.build_chain(rank, !oneside);
        self.closed_form(last);
        if damped {
            self.pr.set_damping_reference(&self.sc.x);
        }
        let mut row_stepped = false;
        if oneside && !(self.pr.qdd_safety_margin(&self.sc.x) >= 0.0) {
            row_stepped = true;
            let stepped = damped && {
                let (pr, sc) = (&self.pr, &mut self.sc);
                pr.damped_row_step(&mut sc.x, &mut sc.z)
            };
            if !stepped {
                self.pr.build_chain(rank, true);
                self.closed_form(last);
            }
        }
        self.tau_from_x();
        self.sc.tau_c.copy_from_slice(&self.sc.tau);
        // Level 1. With the task damped (its level strictly convex) and nothing kept above it but
        // inequalities, a level-1 point is first looked for as the task level's own optimum: the
        // exact active-set path on the task QP with the level-1 rows and the one-sided safety row at
        // their unrelaxed bounds (s* = s₂* = 0). Its KKT point certifies both minimal violations to
        // be zero and is the task level's optimum up to the margins σ the levels below may use.
        let optimistic = fast && damped && (oneside || !self.pr.safety_on) && last >= Level::Task;
        if !self.level1_with(3.0 * eps, !optimistic)? {
            if self.optimistic_strict(3.0 * eps, last) {
                return Ok(());
            }
            self.level1(3.0 * eps)?;
        }
        self.sc.u1.copy_from_slice(&self.sc.u);
        if last == Level::Hard {
            let (pr, sc) = (&self.pr, &mut self.sc);
            pr.tau_of_u(&sc.u1, &mut sc.tau);
            return Ok(());
        }
        self.sc.tau.copy_from_slice(&self.sc.tau_c);

        // Whole cascade in closed form?
        let safety_on = self.pr.safety_on;
        if fast && self.check_tau(2.0 * eps, true) {
            // Unconstrained unless the one-sided row had to be imposed (as an equality).
            self.tel.unconstrained = !row_stepped;
            for l in [Level::Safety, Level::Task, Level::Posture] {
                if l <= last {
                    self.tel.levels[l.index()].status = if l == Level::Safety && !safety_on {
                        LevelStatus::Inactive
                    } else {
                        LevelStatus::FastPath
                    };
                }
            }
            return Ok(());
        }

        // Level 2.
        let mut anchored = false;
        if safety_on && oneside {
            if optimistic
                && self.pr.s_star.iter().all(|&v| v == 0.0)
                && !self.level2_oneside_candidates(2.0 * eps)
                && self.optimistic_strict(3.0 * eps, last)
            {
                return Ok(());
            }
            self.level2_oneside(2.0 * eps, sig)?;
            if last == Level::Safety {
                let (pr, sc) = (&self.pr, &mut self.sc);
                pr.tau_of_u(&sc.u_anchor, &mut sc.tau);
                return Ok(());
            }
            // Below a one-sided level nothing is kept but the row: the kept task rows of level
            // 4 span the task's row space (the chain without the safety rows). The closed form
            // of levels 3-4 is the one already checked above (it does not depend on the
            // anchor), so the solver comes next.
            if self.pr.chain_safety {
                self.pr.build_chain(rank, false);
            }
        } else if safety_on {
            let pr = &self.pr;
            let qp = &mut self.qp.l2;
            fill_objective(pr, qp, Level::Safety);
            qp.a.fill(0.0);
            fill_level_rows(pr, &mut qp.a, &mut qp.b, 0, 2.0 * eps, sig, None);
            let slot = &mut self.tel.levels[Level::Safety.index()];
            run_qp(
                qp,
                slot,
                &mut self.tel.solver_calls,
                &mut self.tel.solver_time,
                accept,
            )?;
            self.sc.u_anchor.copy_from_slice(&qp.x()[..n]);
            anchored = true;
            if last == Level::Safety {
                let (pr, sc) = (&self.pr, &mut self.sc);
                pr.tau_of_u(&sc.u_anchor, &mut sc.tau);
                return Ok(());
            }
            // Levels 3.. in closed form from the level-2 optimum?
            if fast && !damped {
                let (pr, sc) = (&self.pr, &mut self.sc);
                pr.qdd_of_u(&sc.u_anchor, &mut sc.x);
                pr.cascade(Level::Task, last, &mut sc.x, &mut sc.y, &mut sc.z);
                self.tau_from_x();
                if self.check_tau(eps, true) {
                    self.mark_fast(Level::Task, last);
                    return Ok(());
                }
            }
        } else {
            self.tel.levels[Level::Safety.index()].status = LevelStatus::Inactive;
            if last == Level::Safety {
                // Nothing to optimise: the level-1 point.
                let (pr, sc) = (&self.pr, &mut self.sc);
                pr.tau_of_u(&sc.u1, &mut sc.tau);
                return Ok(());
            }
            if fast && self.check_tau(eps, true) {
                self.mark_fast(Level::Task, last);
                return Ok(());
            }
        }

        // Level 3, keeping level 2's optimum.
        {
            let pr = &self.pr;
            let qp = &mut self.qp.l3;
            fill_objective(pr, qp, Level::Task);
            qp.a.fill(0.0);
            let k2 = if anchored { pr.k2 } else { 0 };
            fill_kept(pr, &mut qp.a, &mut qp.b, 0, ks, 0..k2, &self.sc.u_anchor);
            fill_level_rows(pr, &mut qp.a, &mut qp.b, ks, eps, 2.0 * sig, Some(sig));
            let slot = &mut self.tel.levels[Level::Task.index()];
            solve_level(
                qp,
                ks,
                fast,
                slot,
                &mut self.tel.solver_calls,
                &mut self.tel.solver_time,
                accept,
            )?;
            self.sc.u_anchor.copy_from_slice(&qp.x()[..n]);
        }
        if last == Level::Task || damped {
            let (pr, sc) = (&self.pr, &mut self.sc);
            pr.tau_of_u(&sc.u_anchor, &mut sc.tau);
            if damped && last >= Level::Posture {
                // The damped task level is strictly convex: nothing is left for the posture.
                self.tel.levels[Level::Posture.index()].status = LevelStatus::Inactive;
            }
            return Ok(());
        }

        // Level 4, keeping levels 2 and 3.
        if fast {
            let (pr, sc) = (&self.pr, &mut self.sc);
            pr.tau_of_u(&sc.u_anchor, &mut sc.tau);
            if pr.r3dim == 0 {
                // No freedom left below the task: the posture cannot change anything.
                self.tel.levels[Level::Posture.index()].status = LevelStatus::FastPath;
                return Ok(());
            }
            pr.qdd_of_u(&sc.u_anchor, &mut sc.x);
            pr.cascade(Level::Posture, last, &mut sc.x, &mut sc.y, &mut sc.z);
            self.tau_from_x();
            if self.check_tau(0.0, true) {
                self.tel.levels[Level::Posture.index()].status = LevelStatus::FastPath;
                return Ok(());
            }
        }
        {
            let pr = &self.pr;
            let qp = &mut self.qp.l4;
            fill_objective(pr, qp, Level::Posture);
            qp.a.fill(0.0);
            let kk = pr.k2 + pr.k3;
            fill_kept(
                pr,
                &mut qp.a,
                &mut qp.b,
                0,
                ks + pr.mt,
                0..kk,
                &self.sc.u_anchor,
            );
            fill_level_rows(
                pr,
                &mut qp.a,
                &mut qp.b,
                ks + pr.mt,
                0.0,
                3.0 * sig,
                Some(2.0 * sig),
            );
            let slot = &mut self.tel.levels[Level::Posture.index()];
            solve_level(
                qp,
                ks + pr.mt,
                fast,
                slot,
                &mut self.tel.solver_calls,
                &mut self.tel.solver_time,
                accept,
            )?;
            let (sc, x) = (&mut self.sc, qp.x());
            sc.u_anchor.copy_from_slice(&x[..n]);
            pr.tau_of_u(&sc.u_anchor, &mut sc.tau);
        }
        Ok(())
    }

    /// The strict hierarchy in one exact active-set solve of the damped task level, with every
    /// level-1 row at level 1's own bound, the box at level 1's (shrunk by `shrink`) and the
    /// one-sided safety row unrelaxed (s* = s₂* = 0): if it has a KKT point, that point meets
    /// levels 1 and 2 with zero violation, which certifies s* = s₂* = 0; the task level's own
    /// problem (with its margins) is then solved from that working set, so the result is the
    /// level's optimum as Clarabel would compute it. The posture acts through q̈⁰. False: nothing
    /// is changed but the guess.
    pub(super) fn optimistic_strict(&mut self, shrink: f64, last: Level) -> bool {
        let n = self.pr.n;
        self.pr.s_star.iter_mut().for_each(|v| *v = 0.0);
        self.pr.s2_star = 0.0;
        let ks = self.ks;
        {
            let pr = &self.pr;
            let qp = &mut self.qp.l3;
            fill_objective(pr, qp, Level::Task);
            qp.a.fill(0.0);
            fill_kept(pr, &mut qp.a, &mut qp.b, 0, ks, 0..0, &self.sc.u_anchor);
            fill_level_rows(pr, &mut qp.a, &mut qp.b, ks, shrink, 0.0, Some(0.0));
            if !qp.solve_active_set(ks, ACTIVE_SET_STEPS) {
                return false;
            }
            self.sc.u_anchor.copy_from_slice(&qp.x()[..n]);
            // Certified (s* = s₂* = 0): now the task level's own problem (the margins of level 3),
            // from the working set just found; should it fail, the certified point stands.
            let (eps, sig) = (
                self.settings.tolerances.box_margin,
                self.settings.tolerances.soft_margin,
            );
            qp.a.fill(0.0);
            fill_kept(pr, &mut qp.a, &mut qp.b, 0, ks, 0..0, &self.sc.u_anchor);
            fill_level_rows(pr, &mut qp.a, &mut qp.b, ks, eps, 2.0 * sig, Some(sig));
            if qp.solve_active_set(ks, ACTIVE_SET_STEPS) {
                self.sc.u_anchor.copy_from_slice(&qp.x()[..n]);
            }
        }
        let safety_on = self.pr.safety_on;
        let t = &mut self.tel.levels;
        t[Level::Hard.index()].status = LevelStatus::FastPath;
        t[Level::Safety.index()].status = if safety_on {
            LevelStatus::FastPath
        } else {
            LevelStatus::Inactive
        };
        t[Level::Task.index()].status = LevelStatus::FastPath;
        if last >= Level::Posture {
            t[Level::Posture.index()].status = LevelStatus::Inactive;
        }
        let (pr, sc) = (&self.pr, &mut self.sc);
        pr.tau_of_u(&sc.u_anchor, &mut sc.tau);
        true
    }

    /// Level 2 with a one-sided safety row: the minimal violation s₂* under the box shrunk by
    /// `shrink` and the level-1 rows relaxed by s* + σ. Zero when a candidate meets the row and
    /// every level-1 constraint (the level-1 point, then it moved onto the row); else Clarabel
    /// minimises ½s² + s. On return `sc.u_anchor` holds a level-2 point and `pr.s2_star` is set.
    pub(super) fn level2_oneside(&mut self, shrink: f64, sig: f64) -> Result<(), FallbackKind> {
        let fast = self.fast();
        let n = self.pr.n;
        let slot = &mut self.tel.levels[Level::Safety.index()];
        self.pr.s2_star = 0.0;
        if fast {
            let (pr, sc) = (&mut self.pr, &mut self.sc);
            for cand in 0..3 {
                match cand {
                    0 => sc.u_anchor.copy_from_slice(&sc.u1),
                    1 => {
                        // The level-1 point moved along the (unit) row onto it, then clamped.
                        let m = pr.safety_margin(&sc.u1);
                        let step = (-m).max(0.0) + 1e-9;
                        for j in 0..n {
                            sc.u_anchor[j] = sc.u1[j] + step * pr.srow[j];
                        }
                        pr.clamp_u(&mut sc.u_anchor, shrink);
                    }
                    _ => {
                        // The closed-form optimum moved onto the level-1 rows it violates.
                        pr.u_of_tau_lenient(&sc.tau_c, &mut sc.u_anchor);
                        pr.clamp_u(&mut sc.u_anchor, shrink);
                        pr.project_rows(&mut sc.u_anchor, shrink, 1e-9);
                    }
                }
                if pr.feasible(&sc.u_anchor, shrink, true, 0.0, Some(0.0)) {
                    slot.status = LevelStatus::FastPath;
                    return Ok(());
                }
            }
        }
        let pr = &self.pr;
        let qp = &mut self.qp.l2;
        qp.p.fill(0.0);
        qp.q.iter_mut().for_each(|v| *v = 0.0);
        qp.p[(n, n)] = 1.0;
        qp.q[n] = 1.0;
        qp.a.fill(0.0);
        fill_level_rows(pr, &mut qp.a, &mut qp.b, 0, shrink, sig, None);
        fill_slack_safety_row(pr, &mut qp.a, &mut qp.b, 4 * n + 1, 1.0);
        run_qp(
            qp,
            slot,
            &mut self.tel.solver_calls,
            &mut self.tel.solver_time,
            self.settings.solver.accept_almost_solved,
        )?;
        let x = qp.x();
        self.sc.u_anchor.copy_from_slice(&x[..n]);
        let m = pr.safety_margin(&self.sc.u_anchor);
        self.pr.s2_star = x[n].max(-m).max(0.0);
        Ok(())
    }

    pub(super) fn mark_fast(&mut self, from: Level, last: Level) {
        for l in [Level::Task, Level::Posture] {
            if l >= from && l <= last {
                self.tel.levels[l.index()].status = LevelStatus::FastPath;
            }
        }
    }
}
