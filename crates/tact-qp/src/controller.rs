//! The prioritised QP controller (control mode (b)). See the crate docs for the formulation.

use std::time::Instant;

use clarabel::solver::SolverStatus;
use clarabel::solver::SupportedConeT::{NonnegativeConeT, ZeroConeT};
use nalgebra::{DMatrix, DVector};

use crate::dense::{cholesky, cholesky_solve, is_symmetric, jacobi_svd};
use crate::input::CycleInput;
use crate::qp::{BuildError, DenseQp, clarabel_settings};
use crate::settings::{
    FaultInjection, JointLimitForm, Level, PostureMetric, QpSettings, Resolution, SafetyAxes,
};
use crate::telemetry::{FallbackKind, LevelStatus, LevelTelemetry, Outcome, Telemetry};

/// Number of safety rows (x_O is a point: 3 linear components).
const NS: usize = 3;

/// Everything derived from one cycle's input (all buffers preallocated).
struct Prepared {
    n: usize,
    mt: usize,
    /// Cholesky factor of M.
    chol_m: DMatrix<f64>,
    /// M⁻¹.
    minv: DMatrix<f64>,
    /// Cholesky factor of W_T.
    lw: DMatrix<f64>,
    /// Final torque box (torque box ∩ rate box) [N·m].
    lo: Vec<f64>,
    hi: Vec<f64>,
    /// Scaling τ = c + w ∘ u.
    c: Vec<f64>,
    w: Vec<f64>,
    /// Bounds of u (−1/0/−∞ and 1/0/+∞).
    ulb: Vec<f64>,
    uub: Vec<f64>,
    /// q̈ = d0 + T u.
    t: DMatrix<f64>,
    d0: Vec<f64>,
    /// Next-step joint-limit bounds on q̈ [rad/s²].
    acc_lo: Vec<f64>,
    acc_hi: Vec<f64>,
    /// Level-1 rows in "≤" form over u, normalised (2n + 1 rows: upper, lower, barrier).
    soft_a: DMatrix<f64>,
    soft_b: Vec<f64>,
    soft_on: Vec<bool>,
    /// κ/σ of [`crate::Tolerances::violation_margin`]: a kept violation s* is relaxed by
    /// s*·κ·(k − 1) at level k (so by s*·κ/σ·extra for a row relaxed by `extra`).
    kappa_per_sigma: f64,
    /// Offset added to every level-1 bound: −Lσ (L = number of levels below the hard one), so
    /// that the relaxations s* + (k − 1)σ of the lower levels end at s* on the exact rows.
    row_shift: f64,
    /// Barrier row over q̈ (nᵀ J_O) and its bound β (aᵀ q̈ ≥ β).
    bar_a: Vec<f64>,
    // Levels over q̈: residual_j = A_j q̈ − c_j (A already weighted by √W for the task).
    safety_on: bool,
    /// The safety level is one-sided and active: a2 (row 0) q̈ ≥ c2[0].
    oneside: bool,
    /// The one-sided row over u, normalised: srow·u ≥ sbound (ν = ‖a2 T‖ its norm before).
    srow: Vec<f64>,
    sbound: f64,
    snorm: f64,
    /// Minimal violation s₂* of the one-sided row (normalised units), kept below level 2.
    s2_star: f64,
    /// Whether the null-space chain was built with the safety rows on top.
    chain_safety: bool,
    activity: f64,
    a2: DMatrix<f64>,
    c2: Vec<f64>,
    a3: DMatrix<f64>,
    c3: Vec<f64>,
    c4: Vec<f64>,
    /// The posture level's metric is M (kinetic energy) instead of the identity.
    posture_inertia: bool,
    /// A copy of M.
    mass: DMatrix<f64>,
    /// M Z3 and the Cholesky factor of Z3ᵀ M Z3 (inertia-weighted posture in the chain).
    mz3: DMatrix<f64>,
    g3: DMatrix<f64>,
    /// Posture residual over u: R4 u − t4w (R4 = T, t4w = t4; or Lᵀ T and Lᵀ t4 with M = L Lᵀ).
    r4: DMatrix<f64>,
    t4w: Vec<f64>,
    // The same over u: residual = R u − t_j.
    r2: DMatrix<f64>,
    t2: Vec<f64>,
    r3: DMatrix<f64>,
    t3: Vec<f64>,
    t4: Vec<f64>,
    // Closed-form hierarchy (strict).
    b2: DMatrix<f64>,
    v2: DMatrix<f64>,
    s2: Vec<f64>,
    thr2: f64,
    z2: DMatrix<f64>,
    r2dim: usize,
    b3: DMatrix<f64>,
    v3: DMatrix<f64>,
    s3: Vec<f64>,
    thr3: f64,
    z3: DMatrix<f64>,
    r3dim: usize,
    /// Orthonormal basis (columns, q̈-space) of the row space of A2 (first k2 columns) and of
    /// A3 within the null space of A2 (next k3 columns): keeping A2 q̈ and A3 q̈ at their optimum
    /// is the same as keeping these independent rows there.
    keep: DMatrix<f64>,
    k2: usize,
    k3: usize,
    // Weighted closed form.
    hw: DMatrix<f64>,
    /// Task-level damping ρ (strict): ½‖e‖²_W + ½ρ‖q̈ − q̈⁰‖²_M, q̈⁰ = `xref`.
    rho: f64,
    xref: Vec<f64>,
    /// Cholesky factor of A3ᵀA3 + ρM (the damped task level's Hessian over q̈), when built.
    hreg: DMatrix<f64>,
    hreg_ok: bool,
    /// The damping term over u: Lᵀ T u − Lᵀ(q̈⁰ − d0).
    rreg: DMatrix<f64>,
    treg: Vec<f64>,
    gw: Vec<f64>,
    /// Kept minimal violation of the level-1 rows, per slack (n joints + barrier).
    s_star: Vec<f64>,
    /// Projection candidate scratch: violated rows and their Gram matrix.
    vrows: DMatrix<f64>,
    vgram: DMatrix<f64>,
    vres: Vec<f64>,
    vidx: Vec<usize>,
    /// Copies of τ_prev and h (level-1 candidates).
    tau_prev: Vec<f64>,
    bias: Vec<f64>,
}

impl Prepared {
    fn new(n: usize, mt: usize) -> Self {
        let m = |r, c| DMatrix::zeros(r, c);
        let v = |k| vec![0.0; k];
        Self {
            n,
            mt,
            chol_m: m(n, n),
            minv: m(n, n),
            lw: m(mt, mt),
            lo: v(n),
            hi: v(n),
            c: v(n),
            w: v(n),
            ulb: v(n),
            uub: v(n),
            t: m(n, n),
            d0: v(n),
            acc_lo: v(n),
            acc_hi: v(n),
            soft_a: m(2 * n + 1, n),
            soft_b: v(2 * n + 1),
            soft_on: vec![false; 2 * n + 1],
            row_shift: 0.0,
            kappa_per_sigma: 0.0,
            bar_a: v(n),
            safety_on: false,
            oneside: false,
            srow: v(n),
            sbound: 0.0,
            snorm: 0.0,
            s2_star: 0.0,
            chain_safety: false,
            activity: 0.0,
            a2: m(NS, n),
            c2: v(NS),
            a3: m(mt, n),
            c3: v(mt),
            c4: v(n),
            posture_inertia: false,
            mass: m(n, n),
            mz3: m(n, n),
            g3: m(n, n),
            r4: m(n, n),
            t4w: v(n),
            r2: m(NS, n),
            t2: v(NS),
            r3: m(mt, n),
            t3: v(mt),
            t4: v(n),
            b2: m(NS, n),
            v2: m(n, n),
            s2: v(n),
            thr2: 0.0,
            z2: m(n, n),
            r2dim: n,
            b3: m(mt, n),
            v3: m(n, n),
            s3: v(n),
            thr3: 0.0,
            z3: m(n, n),
            r3dim: 0,
            keep: m(n, n),
            k2: 0,
            k3: 0,
            hw: m(n, n),
            rho: 0.0,
            xref: v(n),
            hreg: m(n, n),
            hreg_ok: false,
            rreg: m(n, n),
            treg: v(n),
            gw: v(n),
            s_star: v(n + 1),
            vrows: m(2 * n + 1, n),
            vgram: m(2 * n + 1, 2 * n + 1),
            vres: v(2 * n + 1),
            vidx: vec![0; 2 * n + 1],
            tau_prev: v(n),
            bias: v(n),
        }
    }

    fn slack_of(&self, row: usize) -> usize {
        if row < 2 * self.n {
            row % self.n
        } else {
            self.n
        }
    }

    /// τ = c + w ∘ u.
    fn tau_of_u(&self, u: &[f64], tau: &mut [f64]) {
        for i in 0..self.n {
            tau[i] = self.c[i] + self.w[i] * u[i];
        }
    }

    /// u of a torque; false when a joint with a zero-width box is asked another torque.
    fn u_of_tau(&self, tau: &[f64], u: &mut [f64]) -> bool {
        for i in 0..self.n {
            if self.w[i] > 0.0 {
                u[i] = (tau[i] - self.c[i]) / self.w[i];
            } else {
                if tau[i] != self.c[i] {
                    return false;
                }
                u[i] = 0.0;
            }
        }
        true
    }

    /// u of a torque, with u = 0 for joints whose box has zero width.
    fn u_of_tau_lenient(&self, tau: &[f64], u: &mut [f64]) {
        for i in 0..self.n {
            u[i] = if self.w[i] > 0.0 {
                (tau[i] - self.c[i]) / self.w[i]
            } else {
                0.0
            };
        }
    }

    /// q̈ = d0 + T u.
    fn qdd_of_u(&self, u: &[f64], x: &mut [f64]) {
        let n = self.n;
        for i in 0..n {
            let mut s = self.d0[i];
            for j in 0..n {
                s += self.t[(i, j)] * u[j];
            }
            x[i] = s;
        }
    }

    /// a2 (row 0) q̈ − c2[0] for a q̈: the one-sided safety row's margin in m/s² (≥ 0 when it
    /// holds; +∞ when the row is off).
    fn qdd_safety_margin(&self, x: &[f64]) -> f64 {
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
    fn safety_margin(&self, u: &[f64]) -> f64 {
        let mut v = -self.sbound;
        for j in 0..self.n {
            v += self.srow[j] * u[j];
        }
        v
    }

    /// Does u satisfy the box shrunk by `shrink`, every level-1 row relaxed by s* + `extra`
    /// (when `with_sstar`) or by nothing, and (when `safety` is given and the one-sided safety
    /// row is on) the safety row relaxed by s₂* + `safety`?
    fn feasible(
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

    /// Clamps u into the box shrunk by `shrink`.
    fn clamp_u(&self, u: &mut [f64], shrink: f64) {
        for i in 0..self.n {
            if self.uub[i].is_finite() {
                u[i] = u[i].min(self.uub[i] - shrink);
            }
            if self.ulb[i].is_finite() {
                u[i] = u[i].max(self.ulb[i] + shrink);
            }
        }
    }

    /// Moves u onto the level-1 rows it violates (minimum-norm correction, rows aimed at
    /// `target` inside their bound), then clamps into the box; two passes. A heuristic that only
    /// produces a candidate point; feasibility is checked by the caller.
    fn project_rows(&mut self, u: &mut [f64], shrink: f64, target: f64) {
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
    fn violation(&self, u: &[f64], out: &mut [f64]) {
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

    /// Records q̈⁰ = x (the closed-form hierarchy without inequalities) for the damped task level and
    /// builds its rows over u, and the factor of A3ᵀA3 + ρM.
    fn set_damping_reference(&mut self, x: &[f64]) {
        let n = self.n;
        self.xref.copy_from_slice(x);
        for i in 0..n {
            let mut v = 0.0;
            for k in i..n {
                v += self.chol_m[(k, i)] * (x[k] - self.d0[k]);
            }
            self.treg[i] = v;
        }
        for i in 0..n {
            for j in 0..n {
                let mut h = self.rho * self.mass[(i, j)];
                for k in 0..self.mt {
                    h += self.a3[(k, i)] * self.a3[(k, j)];
                }
                self.hreg[(i, j)] = h;
            }
        }
        self.hreg_ok = cholesky(&mut self.hreg, n);
    }

    /// The damped task level's optimum with the one-sided safety row as an equality, from its
    /// unconstrained optimum q̈⁰ = x: x + λ H⁻¹cᵀ with c x = β (a rank-one step). False when H
    /// could not be factored.
    fn damped_row_step(&self, x: &mut [f64], v: &mut [f64]) -> bool {
        let n = self.n;
        if !self.hreg_ok {
            return false;
        }
        for j in 0..n {
            v[j] = self.a2[(0, j)];
        }
        cholesky_solve(&self.hreg, n, v);
        let cv: f64 = (0..n).map(|j| self.a2[(0, j)] * v[j]).sum();
        if !(cv > 0.0) {
            return false;
        }
        let lambda = -self.qdd_safety_margin(x) / cv;
        for j in 0..n {
            x[j] += lambda * v[j];
        }
        true
    }

    /// Builds the closed-form hierarchy's null-space chain (strict mode), with the safety rows
    /// on top (as equalities) or without them.
    fn build_chain(&mut self, rank: f64, with_safety: bool) {
        let (n, mt) = (self.n, self.mt);
        self.k2 = 0;
        self.k3 = 0;
        self.chain_safety = with_safety && self.safety_on;
        if self.chain_safety {
            self.b2.copy_from(&self.a2);
            jacobi_svd(&mut self.b2, NS, n, &mut self.v2, &mut self.s2);
            self.thr2 = rank * self.a2.norm();
            let mut r = 0;
            for k in 0..n {
                if self.s2[k] > self.thr2 {
                    for i in 0..n {
                        self.keep[(i, self.k2)] = self.v2[(i, k)];
                    }
                    self.k2 += 1;
                } else {
                    for i in 0..n {
                        self.z2[(i, r)] = self.v2[(i, k)];
                    }
                    r += 1;
                }
            }
            self.r2dim = r;
        } else {
            self.z2.fill(0.0);
            for i in 0..n {
                self.z2[(i, i)] = 1.0;
            }
            self.r2dim = n;
        }
        let r2 = self.r2dim;
        for i in 0..mt {
            for k in 0..r2 {
                let mut s = 0.0;
                for j in 0..n {
                    s += self.a3[(i, j)] * self.z2[(j, k)];
                }
                self.b3[(i, k)] = s;
            }
        }
        jacobi_svd(&mut self.b3, mt, r2, &mut self.v3, &mut self.s3);
        self.thr3 = rank * self.a3.norm();
        let mut r = 0;
        for k in 0..r2 {
            let range = self.s3[k] > self.thr3;
            let col = if range { self.k2 + self.k3 } else { r };
            for i in 0..n {
                let mut s = 0.0;
                for l in 0..r2 {
                    s += self.z2[(i, l)] * self.v3[(l, k)];
                }
                if range {
                    self.keep[(i, col)] = s;
                } else {
                    self.z3[(i, col)] = s;
                }
            }
            if range {
                self.k3 += 1;
            } else {
                r += 1;
            }
        }
        self.r3dim = r;
        if self.posture_inertia && r > 0 {
            for l in 0..r {
                for i in 0..n {
                    let mut v = 0.0;
                    for j in 0..n {
                        v += self.mass[(i, j)] * self.z3[(j, l)];
                    }
                    self.mz3[(i, l)] = v;
                }
            }
            for a in 0..r {
                for b in 0..r {
                    let mut v = 0.0;
                    for i in 0..n {
                        v += self.z3[(i, a)] * self.mz3[(i, b)];
                    }
                    self.g3[(a, b)] = v;
                }
            }
            if !cholesky(&mut self.g3, r) {
                // Cannot happen for an orthonormal Z3 and M > 0; fall back to the identity metric.
                for l in 0..r {
                    for i in 0..n {
                        self.mz3[(i, l)] = self.z3[(i, l)];
                    }
                }
                for a in 0..r {
                    for b in 0..r {
                        self.g3[(a, b)] = if a == b { 1.0 } else { 0.0 };
                    }
                }
            }
        }
    }

    /// Closed-form strict hierarchy from the anchor x (q̈), starting at level `from`: each level's
    /// least-squares optimum within the null space of the levels above (exact when no inequality
    /// binds).
    fn cascade(&self, from: Level, last: Level, x: &mut [f64], y: &mut [f64], z: &mut [f64]) {
        let (n, mt) = (self.n, self.mt);
        if from <= Level::Safety && last >= Level::Safety && self.chain_safety {
            for i in 0..NS {
                let mut s = self.c2[i];
                for j in 0..n {
                    s -= self.a2[(i, j)] * x[j];
                }
                y[i] = s;
            }
            for k in 0..n {
                if self.s2[k] > self.thr2 {
                    let mut coef = 0.0;
                    for i in 0..NS {
                        coef += self.b2[(i, k)] * y[i];
                    }
                    coef /= self.s2[k] * self.s2[k];
                    for j in 0..n {
                        x[j] += coef * self.v2[(j, k)];
                    }
                }
            }
        }
        if from <= Level::Task && last >= Level::Task {
            let r2 = self.r2dim;
            for i in 0..mt {
                let mut s = self.c3[i];
                for j in 0..n {
                    s -= self.a3[(i, j)] * x[j];
                }
                y[i] = s;
            }
            z[..r2].iter_mut().for_each(|v| *v = 0.0);
            for k in 0..r2 {
                if self.s3[k] > self.thr3 {
                    let mut coef = 0.0;
                    for i in 0..mt {
                        coef += self.b3[(i, k)] * y[i];
                    }
                    coef /= self.s3[k] * self.s3[k];
                    for l in 0..r2 {
                        z[l] += coef * self.v3[(l, k)];
                    }
                }
            }
            for j in 0..n {
                let mut s = 0.0;
                for l in 0..r2 {
                    s += self.z2[(j, l)] * z[l];
                }
                x[j] += s;
            }
        }
        if last >= Level::Posture {
            let r3 = self.r3dim;
            for j in 0..n {
                y[j] = self.c4[j] - x[j];
            }
            // min ‖x + Z3 z − c4‖² (identity), or in the metric M: z = (Z3ᵀ M Z3)⁻¹ (M Z3)ᵀ(c4 − x).
            let zmat = if self.posture_inertia {
                &self.mz3
            } else {
                &self.z3
            };
            for l in 0..r3 {
                let mut s = 0.0;
                for j in 0..n {
                    s += zmat[(j, l)] * y[j];
                }
                z[l] = s;
            }
            if self.posture_inertia && r3 > 0 {
                cholesky_solve(&self.g3, r3, &mut z[..r3]);
            }
            for j in 0..n {
                let mut s = 0.0;
                for l in 0..r3 {
                    s += self.z3[(j, l)] * z[l];
                }
                x[j] += s;
            }
        }
    }
}

/// The Clarabel solvers, one per level plus the weighted QP, built once.
struct Solvers {
    l1: DenseQp,
    l2: DenseQp,
    l3: DenseQp,
    l4: DenseQp,
    w: DenseQp,
}

/// Scratch vectors.
struct Scratch {
    x: Vec<f64>,
    y: Vec<f64>,
    z: Vec<f64>,
    tau: Vec<f64>,
    tau_c: Vec<f64>,
    u: Vec<f64>,
    /// The level-1 point of this cycle.
    u1: Vec<f64>,
    u_anchor: Vec<f64>,
    viol: Vec<f64>,
}

/// Control mode (b): prioritised QPs over the joint torques, solved with Clarabel.
///
/// Build once with [`QpController::new`], then call [`QpController::solve`] every cycle with a
/// [`CycleInput`] made by [`CycleInput::new`] with the same dimensions. See the crate docs.
pub struct QpController {
    settings: QpSettings,
    faults: FaultInjection,
    pr: Prepared,
    qp: Solvers,
    sc: Scratch,
    tau_out: DVector<f64>,
    tel: Telemetry,
    /// Kept safety rows (ZeroCone) of levels 3 and 4: NS, or 0 with a one-sided safety level.
    ks: usize,
    /// The level-2 and weighted problems carry a safety slack (one-sided safety).
    w_slack: bool,
}

/// Pattern of a level's rows: rows ..row0 kept-optimum rows (dense over u); then the box (2n,
/// diagonal), the level-1 rows (2n + 1, dense over u), the safety row (dense over u, and the
/// slack column n when `slack`), and with `slack` the row s ≥ 0.
fn level_nn_mask(n: usize, row0: usize, slack: bool) -> impl Fn(usize, usize) -> bool {
    move |i, j| {
        if i < row0 {
            return j < n; // kept-optimum rows (dense)
        }
        let k = i - row0;
        if k < 2 * n {
            k % n == j
        } else if k < 4 * n + 1 {
            j < n
        } else if k == 4 * n + 1 {
            j < n || (slack && j == n)
        } else {
            j == n
        }
    }
}

fn check_settings(s: &QpSettings) -> Result<(), BuildError> {
    let pos = |x: f64| x.is_finite() && x > 0.0;
    let nonneg = |x: f64| x.is_finite() && x >= 0.0;
    if !nonneg(s.weights.safety) || !nonneg(s.weights.task) || !pos(s.weights.posture) {
        return Err(BuildError::BadSetting("weights"));
    }
    if !nonneg(s.safety_activation) {
        return Err(BuildError::BadSetting("safety_activation"));
    }
    let t = &s.tolerances;
    if !pos(t.box_margin) || t.box_margin > 0.1 {
        return Err(BuildError::BadSetting("tolerances.box_margin"));
    }
    if !pos(t.soft_margin) {
        return Err(BuildError::BadSetting("tolerances.soft_margin"));
    }
    if !nonneg(t.violation_margin) {
        return Err(BuildError::BadSetting("tolerances.violation_margin"));
    }
    if !nonneg(t.rank) || t.rank >= 1.0 {
        return Err(BuildError::BadSetting("tolerances.rank"));
    }
    if !nonneg(s.task_damping) {
        return Err(BuildError::BadSetting("task_damping"));
    }
    if let crate::JointLimitForm::Damper { gain, speed_gain } = s.joint_limits
        && (!pos(gain) || speed_gain.is_some_and(|k| !(k > 0.0)))
    {
        return Err(BuildError::BadSetting("joint_limits.gain"));
    }
    if !pos(s.torque_scale) {
        return Err(BuildError::BadSetting("torque_scale"));
    }
    if s.solver.time_limit.is_nan() || s.solver.time_limit < 0.0 {
        return Err(BuildError::BadSetting("solver.time_limit"));
    }
    Ok(())
}

impl QpController {
    /// Builds the controller for `n` joints and a task of dimension `task_dim` (3 or 6; any
    /// value ≥ 1 works), with every Clarabel solver and every buffer allocated here, once.
    pub fn new(n: usize, task_dim: usize, settings: QpSettings) -> Result<Self, BuildError> {
        if n == 0 || task_dim == 0 {
            return Err(BuildError::BadDimension);
        }
        check_settings(&settings)?;
        let mt = task_dim;
        let cs = clarabel_settings(&settings.solver);
        // Rows of levels 2-4: box, level-1 rows, the one-sided safety row.
        let nn = 4 * n + 2;
        let full = |i: usize, j: usize| i < n && j < n;
        let oneside = settings.safety_axes == SafetyAxes::OneSided;
        let ks = if oneside { 0 } else { NS };
        let sv = usize::from(oneside);
        // Level 1: variables (u, s), s = n joint slacks + 1 barrier slack.
        let l1 = DenseQp::new(
            2 * n + 1,
            5 * n + 2,
            &|i, j| i == j && j >= n,
            &|i, j| {
                if i < 2 * n {
                    j == i % n
                } else if i < 4 * n + 1 {
                    let r = i - 2 * n;
                    let slack = if r < 2 * n { n + r % n } else { 2 * n };
                    j < n || j == slack
                } else {
                    j == n + (i - (4 * n + 1))
                }
            },
            &[NonnegativeConeT(5 * n + 2)],
            cs.clone(),
        )?;
        // Level 2: over u (objective, equality modes) or over (u, s₂) (one-sided: ½s₂² + s₂).
        let l2 = if oneside {
            DenseQp::new(
                n + 1,
                nn + 1,
                &|i, j| i == n && j == n,
                &level_nn_mask(n, 0, true),
                &[NonnegativeConeT(nn + 1)],
                cs.clone(),
            )?
        } else {
            DenseQp::new(
                n,
                nn,
                &full,
                &level_nn_mask(n, 0, false),
                &[NonnegativeConeT(nn)],
                cs.clone(),
            )?
        };
        let kept = |k: usize| -> Vec<clarabel::solver::SupportedConeT<f64>> {
            if k > 0 {
                vec![ZeroConeT(k), NonnegativeConeT(nn)]
            } else {
                vec![NonnegativeConeT(nn)]
            }
        };
        let l3 = DenseQp::new(
            n,
            ks + nn,
            &full,
            &level_nn_mask(n, ks, false),
            &kept(ks),
            cs.clone(),
        )?;
        let l4 = DenseQp::new(
            n,
            ks + mt + nn,
            &full,
            &level_nn_mask(n, ks + mt, false),
            &kept(ks + mt),
            cs.clone(),
        )?;
        let w = DenseQp::new(
            n + sv,
            nn + sv,
            &|i, j| (i < n && j < n) || (i == n && j == n),
            &level_nn_mask(n, 0, oneside),
            &[NonnegativeConeT(nn + sv)],
            cs,
        )?;
        let k = n.max(mt).max(NS);
        Ok(Self {
            settings,
            faults: FaultInjection::default(),
            pr: Prepared::new(n, mt),
            qp: Solvers { l1, l2, l3, l4, w },
            sc: Scratch {
                x: vec![0.0; n],
                y: vec![0.0; k],
                z: vec![0.0; n],
                tau: vec![0.0; n],
                tau_c: vec![0.0; n],
                u: vec![0.0; n],
                u1: vec![0.0; n],
                u_anchor: vec![0.0; n],
                viol: vec![0.0; n + 1],
            },
            tau_out: DVector::zeros(n),
            tel: Telemetry::default(),
            ks,
            w_slack: oneside,
        })
    }

    /// Number of joints.
    pub fn n(&self) -> usize {
        self.pr.n
    }

    /// Task dimension.
    pub fn task_dim(&self) -> usize {
        self.pr.mt
    }

    /// The settings.
    pub fn settings(&self) -> &QpSettings {
        &self.settings
    }

    /// Switches between strict and weighted resolution (both are built; no allocation).
    pub fn set_resolution(&mut self, r: Resolution) {
        self.settings.resolution = r;
    }

    /// Sets the lowest level solved (see [`QpSettings::lowest_level`]).
    pub fn set_lowest_level(&mut self, l: Level) {
        self.settings.lowest_level = l;
    }

    /// Turns the fast paths on or off.
    pub fn set_fast_paths(&mut self, on: bool) {
        self.settings.fast_paths = on;
    }

    /// Sets the weights of the weighted resolution (validated like at construction).
    pub fn set_weights(&mut self, w: crate::Weights) -> Result<(), BuildError> {
        let mut s = self.settings.clone();
        s.weights = w;
        check_settings(&s)?;
        self.settings = s;
        Ok(())
    }

    /// Injects faults for tests (allocates; not meant for the control loop).
    pub fn set_fault_injection(&mut self, f: FaultInjection) {
        self.faults = f;
        let mut cs = clarabel_settings(&self.settings.solver);
        if f.force_timeout {
            cs.time_limit = 0.0;
        }
        for qp in [
            &mut self.qp.l1,
            &mut self.qp.l2,
            &mut self.qp.l3,
            &mut self.qp.l4,
            &mut self.qp.w,
        ] {
            // Only mutable settings change, so this cannot be refused.
            let _ = qp.set_settings(cs.clone());
            qp.set_fail_callback(f.force_solver_failure);
        }
    }

    /// Telemetry of the last cycle and cumulative counters.
    pub fn telemetry(&self) -> &Telemetry {
        &self.tel
    }

    /// The torque of the last cycle [N·m].
    pub fn torque(&self) -> &DVector<f64> {
        &self.tau_out
    }

    /// Sizes (variables, constraint rows, stored entries of P and A) of the five Clarabel
    /// problems: level 1, 2, 3, 4, weighted.
    pub fn problem_sizes(&self) -> [(usize, usize, usize, usize); 5] {
        let f = |q: &DenseQp| {
            let (p, a) = q.nnz();
            (q.nv, q.m, p, a)
        };
        [
            f(&self.qp.l1),
            f(&self.qp.l2),
            f(&self.qp.l3),
            f(&self.qp.l4),
            f(&self.qp.w),
        ]
    }

    /// Runs one control cycle and returns the joint torque [N·m] to apply. Never panics on any
    /// input and never returns a non-finite torque; see [`Telemetry`] for what happened.
    pub fn solve(&mut self, input: &CycleInput) -> &DVector<f64> {
        let t0 = Instant::now();
        let tel = &mut self.tel;
        tel.cycles += 1;
        tel.resolution = Some(self.settings.resolution);
        tel.levels = [LevelTelemetry::default(); 4];
        tel.weighted = LevelTelemetry::default();
        tel.hard_violation = 0.0;
        tel.safety_violation = 0.0;
        tel.unconstrained = false;
        tel.rate_limit_relaxed = false;
        tel.solver_calls = 0;
        tel.solver_time = 0.0;
        let res = match self.prepare(input) {
            Ok(()) => match self.settings.resolution {
                Resolution::Strict => self.solve_strict(),
                Resolution::Weighted => self.solve_weighted(),
            },
            Err(k) => Err(k),
        };
        if self.pr.oneside {
            self.tel.safety_violation = self.pr.s2_star * self.pr.snorm;
        }
        let res = res.and_then(|()| self.finish());
        match res {
            Ok(()) => self.tel.outcome = Outcome::Optimal,
            Err(kind) => {
                self.tel.outcome = Outcome::Fallback(kind);
                self.tel.fallbacks.bump(kind);
                safe_torque(input, self.pr.n, &mut self.tau_out);
            }
        }
        self.tel.cycle_time = t0.elapsed().as_secs_f64();
        &self.tau_out
    }

    /// Clamps the solution (in `sc.tau`) onto the exact box and checks it.
    fn finish(&mut self) -> Result<(), FallbackKind> {
        let pr = &self.pr;
        if self.faults.force_nan_output {
            self.sc.tau[0] = f64::NAN;
        }
        for i in 0..pr.n {
            let t = self.sc.tau[i];
            if !t.is_finite() {
                return Err(FallbackKind::NonFiniteOutput);
            }
            self.tau_out[i] = t.max(pr.lo[i]).min(pr.hi[i]);
        }
        Ok(())
    }

    fn fast(&self) -> bool {
        self.settings.fast_paths && !self.faults.any()
    }

    // ------------------------------------------------------------------------------------------
    // Per-cycle preparation
    // ------------------------------------------------------------------------------------------

    fn prepare(&mut self, inp: &CycleInput) -> Result<(), FallbackKind> {
        let s = &self.settings;
        let pr = &mut self.pr;
        let (n, mt) = (pr.n, pr.mt);
        pr.oneside = false;
        pr.s2_star = 0.0;
        pr.kappa_per_sigma = s.tolerances.violation_margin / s.tolerances.soft_margin;
        if !inp.has_shape(n, mt) {
            return Err(FallbackKind::InvalidInput);
        }
        let fv = |v: &DVector<f64>| v.iter().all(|x| x.is_finite());
        let fm = |v: &DMatrix<f64>| v.iter().all(|x| x.is_finite());
        let nn = |v: &DVector<f64>| v.iter().all(|x| !x.is_nan());
        let finite = inp.dt.is_finite()
            && fm(&inp.mass)
            && fv(&inp.bias)
            && fv(&inp.q)
            && fv(&inp.qdot)
            && fv(&inp.tau_prev)
            && nn(&inp.tau_min)
            && nn(&inp.tau_max)
            && nn(&inp.dtau_max)
            && nn(&inp.q_min)
            && nn(&inp.q_max)
            && nn(&inp.qdot_max)
            && fm(&inp.task.jacobian)
            && fv(&inp.task.jdot_qdot)
            && fv(&inp.task.acc_des)
            && fm(&inp.task.weight)
            && fm(&inp.safety.jacobian)
            && fv(&inp.safety.jdot_qdot)
            && fv(&inp.safety.acc_des)
            && fv(&inp.safety.direction)
            && inp.safety.activity.is_finite()
            && fv(&inp.posture.q_rest)
            && fv(&inp.posture.stiffness)
            && fv(&inp.posture.damping);
        let b = &inp.barrier;
        let bfinite = !b.enabled
            || (b.distance.is_finite()
                && fv(&b.normal)
                && b.d_min.is_finite()
                && b.k0.is_finite()
                && b.k1.is_finite()
                && fv(&b.head_velocity));
        if !finite || !bfinite {
            return Err(FallbackKind::NonFiniteInput);
        }
        let bad = FallbackKind::InvalidInput;
        if inp.dt <= 0.0 {
            return Err(bad);
        }
        for i in 0..n {
            let (tmin, tmax) = (inp.tau_min[i], inp.tau_max[i]);
            let (qmin, qmax) = (inp.q_min[i], inp.q_max[i]);
            if tmin == f64::INFINITY || tmax == f64::NEG_INFINITY || tmin > tmax {
                return Err(bad);
            }
            if qmin == f64::INFINITY || qmax == f64::NEG_INFINITY || qmin > qmax {
                return Err(bad);
            }
            if inp.qdot_max[i] < 0.0 || inp.dtau_max[i] < 0.0 {
                return Err(bad);
            }
        }
        // Dynamics: M = L Lᵀ, M⁻¹.
        let mscale = (0..n).fold(0.0f64, |a, i| a.max(inp.mass[(i, i)].abs()));
        if !is_symmetric(&inp.mass, n, 1e-8) || mscale <= 0.0 {
            return Err(bad);
        }
        pr.chol_m.copy_from(&inp.mass);
        if !cholesky(&mut pr.chol_m, n) {
            return Err(bad);
        }
        pr.minv.fill(0.0);
        for j in 0..n {
            pr.minv[(j, j)] = 1.0;
            let col = &mut pr.minv.as_mut_slice()[j * n..(j + 1) * n];
            cholesky_solve(&pr.chol_m, n, col);
        }
        // Task weight W_T = L Lᵀ.
        if !is_symmetric(&inp.task.weight, mt, 1e-8) {
            return Err(bad);
        }
        pr.lw.copy_from(&inp.task.weight);
        if !cholesky(&mut pr.lw, mt) {
            return Err(bad);
        }
        // Torque box ∩ rate box, and the scaling τ = c + w u.
        for i in 0..n {
            let (tmin, tmax) = (inp.tau_min[i], inp.tau_max[i]);
            let (tp, d) = (inp.tau_prev[i], inp.dtau_max[i]);
            let (mut lo, mut hi) = (tmin.max(tp - d), tmax.min(tp + d));
            if lo > hi {
                // τ_prev is outside the torque box by more than Δτ_max: the torque box wins.
                self.tel.rate_limit_relaxed = true;
                if tp > tmax {
                    (lo, hi) = (tmax, tmax);
                } else {
                    (lo, hi) = (tmin, tmin);
                }
            }
            pr.lo[i] = lo;
            pr.hi[i] = hi;
            match (lo.is_finite(), hi.is_finite()) {
                (true, true) => {
                    pr.c[i] = 0.5 * (lo + hi);
                    pr.w[i] = 0.5 * (hi - lo);
                    pr.ulb[i] = -1.0;
                    pr.uub[i] = 1.0;
                }
                (true, false) => {
                    pr.c[i] = lo;
                    pr.w[i] = s.torque_scale;
                    pr.ulb[i] = 0.0;
                    pr.uub[i] = f64::INFINITY;
                }
                (false, true) => {
                    pr.c[i] = hi;
                    pr.w[i] = s.torque_scale;
                    pr.ulb[i] = f64::NEG_INFINITY;
                    pr.uub[i] = 0.0;
                }
                (false, false) => {
                    pr.c[i] = inp.bias[i];
                    pr.w[i] = s.torque_scale;
                    pr.ulb[i] = f64::NEG_INFINITY;
                    pr.uub[i] = f64::INFINITY;
                }
            }
        }
        for i in 0..n {
            for j in 0..n {
                pr.t[(i, j)] = pr.minv[(i, j)] * pr.w[j];
            }
        }
        for i in 0..n {
            let mut acc = 0.0;
            for j in 0..n {
                acc += pr.minv[(i, j)] * (pr.c[j] - inp.bias[j]);
            }
            pr.d0[i] = acc;
        }
        // Next-step joint limits on q̈: q̇⁺ = q̇ + q̈ dt, q⁺ = q + q̇⁺ dt (and the damper).
        let dt = inp.dt;
        let (damper, speed_damper) = match s.joint_limits {
            JointLimitForm::NextStep => (None, None),
            JointLimitForm::Damper { gain, speed_gain } => (Some(gain), Some(speed_gain)),
        };
        for i in 0..n {
            let (q, qd, vmax) = (inp.q[i], inp.qdot[i], inp.qdot_max[i]);
            let mut lo = f64::NEG_INFINITY;
            let mut hi = f64::INFINITY;
            if vmax.is_finite() {
                lo = lo.max((-vmax - qd) / dt);
                hi = hi.min((vmax - qd) / dt);
                let kv = match speed_damper {
                    Some(Some(k)) => k,
                    // √(j / (2 q̇_max)), j = Δτ_max (M⁻¹)_ii / dt.
                    Some(None) if vmax > 0.0 => {
                        (inp.dtau_max[i] * pr.minv[(i, i)] / dt / (2.0 * vmax)).sqrt()
                    }
                    _ => f64::INFINITY,
                };
                if kv.is_finite() {
                    // q̈ ≤ k_v (q̇_max − q̇): the speed limit is approached exponentially.
                    lo = lo.max(kv * (-vmax - qd));
                    hi = hi.min(kv * (vmax - qd));
                }
            }
            if inp.q_min[i].is_finite() {
                lo = lo.max((inp.q_min[i] - q - qd * dt) / (dt * dt));
                if let Some(k) = damper {
                    // q̇⁺ ≥ −k (q⁺ − q_min), q⁺ = q + q̇⁺ dt.
                    lo = lo.max((-k * (q + qd * dt - inp.q_min[i]) - qd) / (dt * (1.0 + k * dt)));
                }
            }
            if inp.q_max[i].is_finite() {
                hi = hi.min((inp.q_max[i] - q - qd * dt) / (dt * dt));
                if let Some(k) = damper {
                    // q̇⁺ ≤ k (q_max − q⁺).
                    hi = hi.min((k * (inp.q_max[i] - q - qd * dt) - qd) / (dt * (1.0 + k * dt)));
                }
            }
            pr.acc_lo[i] = lo;
            pr.acc_hi[i] = hi;
        }
        // Level-1 rows over u, normalised, with the rows the box makes redundant dropped.
        // Extreme values of a row a·u over the box.
        let range = |pr: &Prepared, row: &dyn Fn(usize) -> f64| -> (f64, f64) {
            let (mut mn, mut mx) = (0.0, 0.0);
            for j in 0..pr.n {
                let a = row(j);
                if a > 0.0 {
                    mx += a * pr.uub[j];
                    mn += a * pr.ulb[j];
                } else if a < 0.0 {
                    mx += a * pr.ulb[j];
                    mn += a * pr.uub[j];
                }
            }
            (mn, mx)
        };
        for i in 0..n {
            let nu = (0..n).map(|j| pr.t[(i, j)].powi(2)).sum::<f64>().sqrt();
            let (mn, mx) = range(pr, &|j| pr.t[(i, j)]);
            let up_b = pr.acc_hi[i] - pr.d0[i];
            let lo_b = pr.acc_lo[i] - pr.d0[i];
            let up_on = nu > 0.0 && up_b.is_finite() && !(mx <= up_b);
            let lo_on = nu > 0.0 && lo_b.is_finite() && !(mn >= lo_b);
            pr.soft_on[i] = up_on;
            pr.soft_on[n + i] = lo_on;
            for j in 0..n {
                pr.soft_a[(i, j)] = if up_on { pr.t[(i, j)] / nu } else { 0.0 };
                pr.soft_a[(n + i, j)] = if lo_on { -pr.t[(i, j)] / nu } else { 0.0 };
            }
            pr.soft_b[i] = if up_on { up_b / nu } else { 1.0 };
            pr.soft_b[n + i] = if lo_on { -lo_b / nu } else { 1.0 };
        }
        // Barrier: h = d − d_min, ḣ = nᵀ(J_O q̇ − ẋ_U), ḧ ≈ nᵀ(J_O q̈ + J̇_O q̇) ≥ −k1 ḣ − k0 h.
        let rb = 2 * n;
        pr.soft_on[rb] = false;
        pr.soft_b[rb] = 1.0;
        for j in 0..n {
            pr.soft_a[(rb, j)] = 0.0;
        }
        if b.enabled {
            let nn2 = b.normal.norm();
            if !(nn2 > 1e-9) || b.k0 < 0.0 || b.k1 < 0.0 {
                return Err(bad);
            }
            let nrm = [b.normal[0] / nn2, b.normal[1] / nn2, b.normal[2] / nn2];
            let jo = &inp.safety.jacobian;
            for j in 0..n {
                pr.bar_a[j] = (0..NS).map(|k| nrm[k] * jo[(k, j)]).sum();
            }
            let mut hdot = 0.0;
            for k in 0..NS {
                let mut v = -b.head_velocity[k];
                for j in 0..n {
                    v += jo[(k, j)] * inp.qdot[j];
                }
                hdot += nrm[k] * v;
            }
            let ndj: f64 = (0..NS).map(|k| nrm[k] * inp.safety.jdot_qdot[k]).sum();
            let beta = -(ndj + b.k1 * hdot + b.k0 * (b.distance - b.d_min));
            // a·q̈ ≥ β  ⇔  −(a T) u ≤ −(β − a·d0).
            let a_d0: f64 = (0..n).map(|j| pr.bar_a[j] * pr.d0[j]).sum();
            let bound = beta - a_d0;
            let mut nu: f64 = 0.0;
            for j in 0..n {
                let v: f64 = (0..n).map(|i| pr.bar_a[i] * pr.t[(i, j)]).sum();
                pr.soft_a[(rb, j)] = v;
                nu += v * v;
            }
            let nu = nu.sqrt();
            let (mn, _) = range(pr, &|j| pr.soft_a[(rb, j)]);
            if nu > 0.0 && !(mn >= bound) {
                pr.soft_on[rb] = true;
                for j in 0..n {
                    pr.soft_a[(rb, j)] /= -nu;
                }
                pr.soft_b[rb] = -bound / nu;
            } else {
                for j in 0..n {
                    pr.soft_a[(rb, j)] = 0.0;
                }
            }
        }
        // Levels over q̈.
        let r = inp.safety.activity.clamp(0.0, 1.0);
        pr.activity = r;
        let jo = &inp.safety.jacobian;
        pr.a2.fill(0.0);
        pr.c2.iter_mut().for_each(|v| *v = 0.0);
        let mut safety_on = r > s.safety_activation && s.lowest_level >= Level::Safety;
        // The direction â: the input's, else a_O*'s.
        let dir = if inp.safety.direction.norm() > 0.0 {
            &inp.safety.direction
        } else {
            &inp.safety.acc_des
        };
        let dn = dir.norm();
        match s.safety_axes {
            SafetyAxes::Full => {
                for k in 0..NS {
                    for j in 0..n {
                        pr.a2[(k, j)] = jo[(k, j)];
                    }
                    pr.c2[k] = inp.safety.acc_des[k] - inp.safety.jdot_qdot[k];
                }
            }
            SafetyAxes::Normal | SafetyAxes::OneSided => {
                if dn > 0.0 {
                    let e = [dir[0] / dn, dir[1] / dn, dir[2] / dn];
                    for j in 0..n {
                        pr.a2[(0, j)] = (0..NS).map(|k| e[k] * jo[(k, j)]).sum();
                    }
                    pr.c2[0] = (0..NS)
                        .map(|k| e[k] * (inp.safety.acc_des[k] - inp.safety.jdot_qdot[k]))
                        .sum::<f64>();
                } else {
                    safety_on = false;
                }
            }
        }
        if !(pr.a2.norm() > 0.0) {
            safety_on = false;
        }
        pr.safety_on = safety_on;
        // Task: residual Lᵀ(J q̈ + J̇q̇ − ẍ*), W = L Lᵀ.
        let jt = &inp.task.jacobian;
        for i in 0..mt {
            for j in 0..n {
                let mut v = 0.0;
                for k in i..mt {
                    v += pr.lw[(k, i)] * jt[(k, j)];
                }
                pr.a3[(i, j)] = v;
            }
            let mut v = 0.0;
            for k in i..mt {
                v += pr.lw[(k, i)] * (inp.task.acc_des[k] - inp.task.jdot_qdot[k]);
            }
            pr.c3[i] = v;
        }
        for j in 0..n {
            pr.c4[j] = inp.posture.stiffness[j] * (inp.posture.q_rest[j] - inp.q[j])
                - inp.posture.damping[j] * inp.qdot[j];
        }
        // The same over u.
        let rows_u = |a: &DMatrix<f64>,
                      c: &[f64],
                      r: &mut DMatrix<f64>,
                      t: &mut [f64],
                      k: usize,
                      pr_t: &DMatrix<f64>,
                      d0: &[f64]| {
            for i in 0..k {
                let mut ad0 = 0.0;
                for j in 0..n {
                    let mut v = 0.0;
                    for l in 0..n {
                        v += a[(i, l)] * pr_t[(l, j)];
                    }
                    r[(i, j)] = v;
                    ad0 += a[(i, j)] * d0[j];
                }
                t[i] = c[i] - ad0;
            }
        };
        rows_u(&pr.a2, &pr.c2, &mut pr.r2, &mut pr.t2, NS, &pr.t, &pr.d0);
        // The one-sided row over u, normalised: a2 q̈ ≥ c2 with q̈ = d0 + T u.
        pr.oneside = false;
        pr.s2_star = 0.0;
        if safety_on && s.safety_axes == SafetyAxes::OneSided {
            let nu = (0..n).map(|j| pr.r2[(0, j)].powi(2)).sum::<f64>().sqrt();
            if nu > 0.0 && nu.is_finite() {
                pr.oneside = true;
                pr.snorm = nu;
                for j in 0..n {
                    pr.srow[j] = pr.r2[(0, j)] / nu;
                }
                pr.sbound = pr.t2[0] / nu;
            } else {
                // x_O cannot be moved along â by any torque: nothing to prescribe.
                pr.safety_on = false;
            }
        }
        rows_u(&pr.a3, &pr.c3, &mut pr.r3, &mut pr.t3, mt, &pr.t, &pr.d0);
        for j in 0..n {
            pr.t4[j] = pr.c4[j] - pr.d0[j];
        }
        pr.posture_inertia = s.posture_metric == PostureMetric::Inertia;
        pr.mass.copy_from(&inp.mass);
        pr.rho = s.task_damping;
        pr.hreg_ok = false;
        if pr.rho > 0.0 {
            for i in 0..n {
                for j in 0..n {
                    let mut v = 0.0;
                    for k in i..n {
                        v += pr.chol_m[(k, i)] * pr.t[(k, j)];
                    }
                    pr.rreg[(i, j)] = v;
                }
            }
        }
        if pr.posture_inertia {
            // ½‖Lᵀ(q̈ − c4)‖², M = L Lᵀ: rows Lᵀ T, targets Lᵀ t4.
            for i in 0..n {
                for j in 0..n {
                    let mut v = 0.0;
                    for k in i..n {
                        v += pr.chol_m[(k, i)] * pr.t[(k, j)];
                    }
                    pr.r4[(i, j)] = v;
                }
                let mut v = 0.0;
                for k in i..n {
                    v += pr.chol_m[(k, i)] * pr.t4[k];
                }
                pr.t4w[i] = v;
            }
        } else {
            pr.r4.copy_from(&pr.t);
            pr.t4w.copy_from_slice(&pr.t4);
        }
        pr.s_star.iter_mut().for_each(|v| *v = 0.0);
        pr.tau_prev.copy_from_slice(inp.tau_prev.as_slice());
        pr.bias.copy_from_slice(inp.bias.as_slice());
        Ok(())
    }

    // ------------------------------------------------------------------------------------------
    // Level 1 (shared by both resolutions)
    // ------------------------------------------------------------------------------------------

    /// Finds the minimal violation s* of the level-1 rows under the box shrunk by `shrink`.
    /// `sc.tau` holds a candidate torque on entry; on return `sc.u` holds a level-1 solution.
    fn level1(&mut self, shrink: f64) -> Result<(), FallbackKind> {
        self.level1_with(shrink, true).map(|_| ())
    }

    /// [`Self::level1`]; with `solve` false, returns `Ok(false)` instead of calling Clarabel
    /// when no candidate meets every row (the caller then tries something else first).
    fn level1_with(&mut self, shrink: f64, solve: bool) -> Result<bool, FallbackKind> {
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

    // ------------------------------------------------------------------------------------------
    // Strict
    // ------------------------------------------------------------------------------------------

    fn solve_strict(&mut self) -> Result<(), FallbackKind> {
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

    /// `sc.x` = the closed-form hierarchy (current chain) from q̈ = 0, down to `last`.
    fn closed_form(&mut self, last: Level) {
        let sc = &mut self.sc;
        sc.x.iter_mut().for_each(|v| *v = 0.0);
        self.pr
            .cascade(Level::Safety, last, &mut sc.x, &mut sc.y, &mut sc.z);
    }

    /// The zero-violation candidates of [`Self::level2_oneside`] alone (true: one meets the row and
    /// every level-1 constraint; `sc.u_anchor` holds it). Marks nothing.
    fn level2_oneside_candidates(&mut self, shrink: f64) -> bool {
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

    /// The strict hierarchy in one exact active-set solve of the damped task level, with every
    /// level-1 row at level 1's own bound, the box at level 1's (shrunk by `shrink`) and the
    /// one-sided safety row unrelaxed (s* = s₂* = 0): if it has a KKT point, that point meets
    /// levels 1 and 2 with zero violation, which certifies s* = s₂* = 0; the task level's own
    /// problem (with its margins) is then solved from that working set, so the result is the
    /// level's optimum as Clarabel would compute it. The posture acts through q̈⁰. False: nothing
    /// is changed but the guess.
    fn optimistic_strict(&mut self, shrink: f64, last: Level) -> bool {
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
    fn level2_oneside(&mut self, shrink: f64, sig: f64) -> Result<(), FallbackKind> {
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

    fn mark_fast(&mut self, from: Level, last: Level) {
        for l in [Level::Task, Level::Posture] {
            if l >= from && l <= last {
                self.tel.levels[l.index()].status = LevelStatus::FastPath;
            }
        }
    }

    // ------------------------------------------------------------------------------------------
    // Weighted
    // ------------------------------------------------------------------------------------------

    fn solve_weighted(&mut self) -> Result<(), FallbackKind> {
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
    fn fill_weighted(&mut self, shrink: f64, extra: f64, w: (f64, f64, f64), oneside: bool) {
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
    fn weighted_closed_form(&mut self, ws: f64, wtk: f64, wp: f64, with_safety: bool) {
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
    fn weights_now(&self, w: &crate::Weights, last: Level) -> (f64, f64, f64) {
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

    // ------------------------------------------------------------------------------------------
    // Helpers
    // ------------------------------------------------------------------------------------------

    /// sc.tau = M sc.x + h, through the Cholesky factor M = L Lᵀ.
    fn tau_from_x(&mut self) {
        let (pr, sc) = (&self.pr, &mut self.sc);
        let n = pr.n;
        // τ − c = M (q̈ − d0)  since q̈ = M⁻¹(τ − h) and d0 = M⁻¹(c − h).
        for i in 0..n {
            sc.z[i] = sc.x[i] - pr.d0[i];
        }
        // y = Lᵀ z, then τ − c = L y.
        for i in 0..n {
            let mut s = 0.0;
            for k in i..n {
                s += pr.chol_m[(k, i)] * sc.z[k];
            }
            sc.y[i] = s;
        }
        for i in 0..n {
            let mut s = 0.0;
            for k in 0..=i {
                s += pr.chol_m[(i, k)] * sc.y[k];
            }
            sc.tau[i] = pr.c[i] + s;
        }
    }

    /// Is `sc.tau` feasible for a level with box shrink `shrink`, with the level-1 rows relaxed by
    /// s* only (tighter than any level's own rows, which add a margin: a candidate that passes is
    /// feasible, hence optimal, for the level, and the margin is never used up by a fast path)?
    ///
    /// With `safety` (strict levels below the safety level) a one-sided safety row must hold
    /// too, relaxed by s₂* + σ/2 (levels 3 and 4 relax it by s₂* + σ and s₂* + 2σ).
    fn check_tau(&mut self, shrink: f64, safety: bool) -> bool {
        let half_sigma = 0.5 * self.settings.tolerances.soft_margin;
        let (pr, sc) = (&self.pr, &mut self.sc);
        let s = safety.then_some(half_sigma);
        pr.u_of_tau(&sc.tau, &mut sc.u) && pr.feasible(&sc.u, shrink, true, 0.0, s)
    }
}

impl QpController {
    /// Read-only view for `crate::export`: the five Clarabel problems (levels 1-4, weighted) and
    /// the torque scaling τ = c + w ∘ u of the last cycle.
    pub(crate) fn export_view(&self) -> ([&DenseQp; 5], &[f64], &[f64]) {
        let qp = &self.qp;
        (
            [&qp.l1, &qp.l2, &qp.l3, &qp.l4, &qp.w],
            &self.pr.c,
            &self.pr.w,
        )
    }
}

/// A strictly convex level (P positive definite: the damped task level, the posture level, the
/// weighted QP): first the exact active-set path from the last optimum's active rows (when the
/// fast paths are on), else Clarabel, whose active rows become the next guess.
fn solve_level(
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

/// Working-set changes the active-set path may make before it leaves the level to Clarabel.
const ACTIVE_SET_STEPS: usize = 8;

/// Runs one Clarabel solve and records it.
fn run_qp(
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

/// Box rows at `row0` (2n rows): u ≤ ub − shrink, −u ≤ −(lb + shrink); vacuous (0 ≤ 1) where
/// the side is unbounded.
fn fill_box(pr: &Prepared, a: &mut DMatrix<f64>, b: &mut [f64], row0: usize, shrink: f64) {
    let n = pr.n;
    for i in 0..n {
        if pr.uub[i].is_finite() {
            a[(row0 + i, i)] = 1.0;
            b[row0 + i] = pr.uub[i] - shrink;
        } else {
            a[(row0 + i, i)] = 0.0;
            b[row0 + i] = 1.0;
        }
        if pr.ulb[i].is_finite() {
            a[(row0 + n + i, i)] = -1.0;
            b[row0 + n + i] = -(pr.ulb[i] + shrink);
        } else {
            a[(row0 + n + i, i)] = 0.0;
            b[row0 + n + i] = 1.0;
        }
    }
}

/// The inequality block of levels 2-4 and of the weighted QP at `row0`: box (shrunk), then the
/// level-1 rows relaxed by s* + `extra`, then the one-sided safety row relaxed by s₂* +
/// `safety` (vacuous when `safety` is `None` or the row is off).
fn fill_level_rows(
    pr: &Prepared,
    a: &mut DMatrix<f64>,
    b: &mut [f64],
    row0: usize,
    shrink: f64,
    extra: f64,
    safety: Option<f64>,
) {
    let n = pr.n;
    fill_box(pr, a, b, row0, shrink);
    for r in 0..(2 * n + 1) {
        let row = row0 + 2 * n + r;
        if pr.soft_on[r] {
            for j in 0..n {
                a[(row, j)] = pr.soft_a[(r, j)];
            }
            let sv = pr.s_star[pr.slack_of(r)];
            b[row] = pr.soft_b[r] + pr.row_shift + sv * (1.0 + pr.kappa_per_sigma * extra) + extra;
        } else {
            for j in 0..n {
                a[(row, j)] = 0.0;
            }
            b[row] = 1.0;
        }
    }
    let row = row0 + 4 * n + 1;
    match safety {
        Some(relax) if pr.oneside => {
            // srow·u ≥ sbound − s₂* − relax  ⇔  −srow·u ≤ −sbound + s₂* + relax.
            for j in 0..n {
                a[(row, j)] = -pr.srow[j];
            }
            b[row] = -pr.sbound + pr.s2_star * (1.0 + pr.kappa_per_sigma * relax) + relax;
        }
        _ => {
            for j in 0..n {
                a[(row, j)] = 0.0;
            }
            b[row] = 1.0;
        }
    }
}

/// The one-sided safety row with its slack s = `scale`·s' (variable n: s') at `row`,
/// srow·u + s ≥ sbound, and s' ≥ 0 at `row + 1`.
fn fill_slack_safety_row(
    pr: &Prepared,
    a: &mut DMatrix<f64>,
    b: &mut [f64],
    row: usize,
    scale: f64,
) {
    let n = pr.n;
    for j in 0..n {
        a[(row, j)] = -pr.srow[j];
    }
    a[(row, n)] = -scale;
    b[row] = -pr.sbound;
    a[(row + 1, n)] = -1.0;
    b[row + 1] = 0.0;
}

/// Kept-optimum rows (ZeroCone) at `row0`, `rows` of them: for each basis column g of
/// `pr.keep[.., cols]` (q̈-space), gᵀ T u = gᵀ T u*, normalised; the remaining rows are 0 = 0.
fn fill_kept(
    pr: &Prepared,
    a: &mut DMatrix<f64>,
    b: &mut [f64],
    row0: usize,
    rows: usize,
    cols: std::ops::Range<usize>,
    u_star: &[f64],
) {
    let n = pr.n;
    for i in 0..rows {
        let row = row0 + i;
        for j in 0..n {
            a[(row, j)] = 0.0;
        }
        b[row] = 0.0;
    }
    for (i, col) in cols.enumerate() {
        let row = row0 + i;
        let mut nu = 0.0;
        for j in 0..n {
            let mut v = 0.0;
            for l in 0..n {
                v += pr.keep[(l, col)] * pr.t[(l, j)];
            }
            a[(row, j)] = v;
            nu += v * v;
        }
        let nu: f64 = nu.sqrt();
        if nu > 0.0 {
            let mut v = 0.0;
            for j in 0..n {
                a[(row, j)] /= nu;
                v += a[(row, j)] * u_star[j];
            }
            b[row] = v;
        }
    }
}

/// P += w RᵀR, q −= w Rᵀt (rows 0..k of R; the columns of R are the first variables).
fn accumulate(qp: &mut DenseQp, r: &DMatrix<f64>, t: &[f64], k: usize, w: f64) {
    let n = r.ncols();
    for j in 0..n {
        for i in 0..=j {
            let mut s = 0.0;
            for l in 0..k {
                s += r[(l, i)] * r[(l, j)];
            }
            qp.p[(i, j)] += w * s;
        }
        let mut s = 0.0;
        for l in 0..k {
            s += r[(l, j)] * t[l];
        }
        qp.q[j] -= w * s;
    }
}

/// Divides P and q by P's largest diagonal entry (the argmin is unchanged).
fn scale_objective(qp: &mut DenseQp) {
    let n = qp.nv;
    let mut d: f64 = 0.0;
    for i in 0..n {
        d = d.max(qp.p[(i, i)]);
    }
    if d > 0.0 && d.is_finite() {
        let s = 1.0 / d;
        for j in 0..n {
            for i in 0..=j {
                qp.p[(i, j)] *= s;
            }
            qp.q[j] *= s;
        }
    }
}

/// Objective of one strict level over u.
fn fill_objective(pr: &Prepared, qp: &mut DenseQp, level: Level) {
    let w = 1.0;
    qp.p.fill(0.0);
    qp.q.iter_mut().for_each(|v| *v = 0.0);
    match level {
        Level::Safety => accumulate(qp, &pr.r2, &pr.t2, NS, w),
        Level::Task => {
            accumulate(qp, &pr.r3, &pr.t3, pr.mt, w);
            if pr.rho > 0.0 {
                accumulate(qp, &pr.rreg, &pr.treg, pr.n, pr.rho);
            }
        }
        Level::Posture => accumulate(qp, &pr.r4, &pr.t4w, pr.n, w),
        Level::Hard => {}
    }
    scale_objective(qp);
}

/// The safe torque: the caller's fallback torque (else τ_prev, else h, else 0, the first that
/// is finite per joint), saturated to the torque box and then, where the rate box meets the
/// torque box, rate-limited around τ_prev. NaN bounds are ignored. Works on any input, including
/// buffers of the wrong size.
fn safe_torque(inp: &CycleInput, n: usize, out: &mut DVector<f64>) {
    let g = |v: &DVector<f64>, i: usize| v.get(i).copied().unwrap_or(f64::NAN);
    for i in 0..n {
        let base = [
            g(&inp.tau_fallback, i),
            g(&inp.tau_prev, i),
            g(&inp.bias, i),
            0.0,
        ]
        .into_iter()
        .find(|v| v.is_finite())
        .unwrap_or(0.0);
        let mut tmin = g(&inp.tau_min, i);
        let mut tmax = g(&inp.tau_max, i);
        if tmin.is_nan() || tmin == f64::INFINITY {
            tmin = f64::NEG_INFINITY;
        }
        if tmax.is_nan() || tmax == f64::NEG_INFINITY {
            tmax = f64::INFINITY;
        }
        if tmin > tmax {
            tmin = f64::NEG_INFINITY;
            tmax = f64::INFINITY;
        }
        let mut t = base.max(tmin).min(tmax);
        let tp = g(&inp.tau_prev, i);
        let d = g(&inp.dtau_max, i);
        if tp.is_finite() && d >= 0.0 {
            let lo = tmin.max(tp - d);
            let hi = tmax.min(tp + d);
            if lo <= hi {
                t = t.max(lo).min(hi);
            }
        }
        out[i] = if t.is_finite() { t } else { 0.0 };
    }
}
