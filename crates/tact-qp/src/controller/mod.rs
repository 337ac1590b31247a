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

mod assemble;
mod candidates;
mod fallback;
mod hard;
mod hierarchy;
mod layout;
mod prepare;
mod run;
mod scaling;
mod strict;
mod weighted;

use assemble::*;
use fallback::*;
use layout::*;
use run::*;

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

/// Working-set changes the active-set path may make before it leaves the level to Clarabel.
const ACTIVE_SET_STEPS: usize = 8;
