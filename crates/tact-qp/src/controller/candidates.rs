use super::*;

impl Prepared {
    pub(super) fn slack_of(&self, row: usize) -> usize {
        if row < 2 * self.n {
            row % self.n
        } else {
            self.n
        }
    }

    /// a2 (row 0) q̈ − c2[0] for a q̈: the one-sided safety row's margin in m/s² (≥ 0 when it
    /// holds; +∞ when the row is off).
    pub(super) fn qdd_safety_margin(&self, x: &[f64]) -> f64 {
        if !self.oneside {
            return f64::INFINITY;
        }
        let mut v = -self.c2[0];
        for j in 0..self.n {
            v += self.a2[(0, j)] * x[j];
        }
        v
    }

    /// Value of the one-sided safety row srow·u − sbound (≥ 0 when it holds).
    pub(super) fn safety_margin(&self, u: &[f64]) -> f64 {
        let mut v = -self.sbound;
        for j in 0..self.n {
            v += self.srow[j] * u[j];
        }
        v
    }

    /// Does u satisfy the box shrunk by `shrink`, every level-1 row relaxed by s* + `extra`
    /// (when `with_sstar`) or by nothing, and (when `safety` is given and the one-sided safety
    /// row is on) the safety row relaxed by s₂* + `safety`?
    pub(super) fn feasible(
        &self,
        u: &[f64],
        shrink: f64,
        with_sstar: bool,
        extra: f64,
        safety: Option<f64>,
    ) -> bool {
        let n = self.n;
        if let Some(relax) = safety
            && self.oneside
            && !(self.safety_margin(u) >= -(self.s2_star + relax))
        {
            return false;
        }
        for i in 0..n {
            if self.w[i] == 0.0 {
                continue;
            }
            if self.uub[i].is_finite() && u[i] > self.uub[i] - shrink {
                return false;
            }
            if self.ulb[i].is_finite() && u[i] < self.ulb[i] + shrink {
                return false;
            }
        }
        for r in 0..(2 * n + 1) {
            if !self.soft_on[r] {
                continue;
            }
            let mut v = 0.0;
            for j in 0..n {
                v += self.soft_a[(r, j)] * u[j];
            }
            let mut bound = self.soft_b[r] + self.row_shift;
            if with_sstar {
                bound += self.s_star[self.slack_of(r)] + extra;
            }
            if !(v <= bound) {
                return false;
            }
        }
        true
    }

    /// Moves u onto the level-1 rows it violates (minimum-norm correction, rows aimed at
    /// `target` inside their bound), then clamps into the box; two passes. A heuristic that only
    /// produces a candidate point; feasibility is checked by the caller.
    pub(super) fn project_rows(&mut self, u: &mut [f64], shrink: f64, target: f64) {
        let n = self.n;
        for _pass in 0..2 {
            let mut k = 0;
            for r in 0..(2 * n + 1) {
                if !self.soft_on[r] {
                    continue;
                }
                let mut v = -(self.soft_b[r] + self.row_shift);
                for j in 0..n {
                    v += self.soft_a[(r, j)] * u[j];
                }
                if v > -target {
                    for j in 0..n {
                        self.vrows[(k, j)] = self.soft_a[(r, j)];
                    }
                    self.vres[k] = v + target;
                    self.vidx[k] = r;
                    k += 1;
                }
            }
            if k == 0 {
                return;
            }
            for a in 0..k {
                for b in 0..k {
                    let mut g = if a == b { 1e-12 } else { 0.0 };
                    for j in 0..n {
                        g += self.vrows[(a, j)] * self.vrows[(b, j)];
                    }
                    self.vgram[(a, b)] = g;
                }
            }
            if !cholesky(&mut self.vgram, k) {
                return;
            }
            cholesky_solve(&self.vgram, k, &mut self.vres[..k]);
            for j in 0..n {
                let mut d = 0.0;
                for a in 0..k {
                    d += self.vrows[(a, j)] * self.vres[a];
                }
                u[j] -= d;
            }
            self.clamp_u(u, shrink);
        }
    }

    /// Largest violation of the level-1 rows by u, per slack.
    pub(super) fn violation(&self, u: &[f64], out: &mut [f64]) {
        let n = self.n;
        out.iter_mut().for_each(|s| *s = 0.0);
        for r in 0..(2 * n + 1) {
            if !self.soft_on[r] {
                continue;
            }
            let mut v = -(self.soft_b[r] + self.row_shift);
            for j in 0..n {
                v += self.soft_a[(r, j)] * u[j];
            }
            let k = self.slack_of(r);
            out[k] = out[k].max(v);
        }
    }
}

impl QpController {
    /// The zero-violation candidates of [`Self::level2_oneside`] alone (true: one meets the row and
    /// every level-1 constraint; `sc.u_anchor` holds it). Marks nothing.
    pub(super) fn level2_oneside_candidates(&mut self, shrink: f64) -> bool {
        let n = self.pr.n;
        let (pr, sc) = (&mut self.pr, &mut self.sc);
        for cand in 0..3 {
            match cand {
                0 => sc.u_anchor.copy_from_slice(&sc.u1),
                1 => {
                    let m = pr.safety_margin(&sc.u1);
                    let step = (-m).max(0.0) + 1e-9;
                    for j in 0..n {
                        sc.u_anchor[j] = sc.u1[j] + step * pr.srow[j];
                    }
                    pr.clamp_u(&mut sc.u_anchor, shrink);
                }
                _ => {
                    pr.u_of_tau_lenient(&sc.tau_c, &mut sc.u_anchor);
                    pr.clamp_u(&mut sc.u_anchor, shrink);
                    pr.project_rows(&mut sc.u_anchor, shrink, 1e-9);
                }
            }
            if pr.feasible(&sc.u_anchor, shrink, true, 0.0, Some(0.0)) {
                return true;
            }
        }
        false
    }

    /// Is `sc.tau` feasible for a level with box shrink `shrink`, with the level-1 rows relaxed by
    /// s* only (tighter than any level's own rows, which add a margin: a candidate that passes is
    /// feasible, hence optimal, for the level, and the margin is never used up by a fast path)?
    ///
    /// With `safety` (strict levels below the safety level) a one-sided safety row must hold
    /// too, relaxed by s₂* + σ/2 (levels 3 and 4 relax it by s₂* + σ and s₂* + 2σ).
    pub(super) fn check_tau(&mut self, shrink: f64, safety: bool) -> bool {
        let half_sigma = 0.5 * self.settings.tolerances.soft_margin;
        let (pr, sc) = (&self.pr, &mut self.sc);
        let s = safety.then_some(half_sigma);
        pr.u_of_tau(&sc.tau, &mut sc.u) && pr.feasible(&sc.u, shrink, true, 0.0, s)
    }
}
