//! Levels 2-4 as least-squares residuals A q̈ − c, and the same over u (R u − t with R = A T,
//! t = c − A d0), which is what the QPs minimise.
//!
//! The closed forms ([`super::hierarchy`], [`super::weighted`]) work over q̈, where the levels
//! are plain Jacobians; the QPs work over u, where the box is simple. The task residual is
//! weighted, Lᵀ(J_T q̈ + J̇_T q̇ − ẍ_T*) with W_T = L Lᵀ, so that ½‖residual‖² is the task objective.
//! The one-sided safety level is kept as a row (normalised like the level-1 rows) instead.
//! The strict task level with damping ρ > 0 adds ½ρ‖q̈ − q̈⁰‖²_M ([`TaskDamping`]: its rows over u,
//! its reference q̈⁰ once the closed form is known, and the rank-one step that imposes the
//! one-sided safety row on its optimum). This module also writes the objectives into a level's
//! QP.

use nalgebra::DMatrix;

use super::Prepared;
use super::SAFETY_ROWS;
use super::scaling::Scaling;
use crate::dense::{cholesky, cholesky_solve, is_symmetric};
use crate::input::CycleInput;
use crate::problem::QpProblem;
use crate::qp::DenseQp;
use crate::settings::{Level, PostureMetric, QpSettings, SafetyAxes};

/// The residuals of levels 2-4 (the task's already weighted).
pub(super) struct Objectives {
    /// The safety level is active this cycle.
    pub(super) safety_on: bool,
    /// The user's activity r, clamped to [0, 1] (scales the safety weight of the weighted QP).
    pub(super) activity: f64,
    /// Safety residual over q̈ (3 rows; with one axis, row 0 along â and the others zero).
    pub(super) safety_rows: DMatrix<f64>,
    pub(super) safety_target: Vec<f64>,
    /// Cholesky factor L of the task weight W_T.
    task_weight_factor: DMatrix<f64>,
    /// Task residual over q̈, Lᵀ J_T q̈ − Lᵀ(ẍ_T* − J̇_T q̇).
    pub(super) task_rows: DMatrix<f64>,
    pub(super) task_target: Vec<f64>,
    /// Posture reference acceleration K_post(q_rest − q) − D_post q̇ (the rows are the identity).
    pub(super) posture_target: Vec<f64>,
    /// The posture level's metric: the identity, or M (kinetic energy).
    pub(super) posture_metric: PostureMetric,
    /// The same residuals over u.
    safety_rows_u: DMatrix<f64>,
    safety_target_u: Vec<f64>,
    task_rows_u: DMatrix<f64>,
    task_target_u: Vec<f64>,
    /// Posture reference minus d0 (the posture target over u in the identity metric).
    posture_offset: Vec<f64>,
    /// Posture residual over u in its metric: T and `posture_offset`, or Lᵀ T and
    /// Lᵀ `posture_offset` with M = L Lᵀ.
    posture_rows_u: DMatrix<f64>,
    posture_target_u: Vec<f64>,
}

/// The one-sided safety row over u, normalised: `coeffs`·u ≥ `bound`.
pub(super) struct OneSidedRow {
    /// The safety level is one-sided and active.
    pub(super) on: bool,
    pub(super) coeffs: Vec<f64>,
    pub(super) bound: f64,
    /// Norm of the row before normalisation (m/s² per unit of u).
    pub(super) norm: f64,
    /// Its minimal violation s₂* (normalised units), kept for the levels below level 2.
    pub(super) min_violation: f64,
}

impl Objectives {
    pub(super) fn new(n: usize, task_dim: usize) -> Self {
        let m = |r, c| DMatrix::zeros(r, c);
        let v = |k| vec![0.0; k];
        Self {
            safety_on: false,
            activity: 0.0,
            safety_rows: m(SAFETY_ROWS, n),
            safety_target: v(SAFETY_ROWS),
            task_weight_factor: m(task_dim, task_dim),
            task_rows: m(task_dim, n),
            task_target: v(task_dim),
            posture_target: v(n),
            posture_metric: PostureMetric::Joint,
            safety_rows_u: m(SAFETY_ROWS, n),
            safety_target_u: v(SAFETY_ROWS),
            task_rows_u: m(task_dim, n),
            task_target_u: v(task_dim),
            posture_offset: v(n),
            posture_rows_u: m(n, n),
            posture_target_u: v(n),
        }
    }

    /// W_T = L Lᵀ; false when W_T is not symmetric positive definite.
    pub(super) fn factor_task_weight(&mut self, weight: &DMatrix<f64>, task_dim: usize) -> bool {
        if !is_symmetric(weight, task_dim, 1e-8) {
            return false;
        }
        self.task_weight_factor.copy_from(weight);
        cholesky(&mut self.task_weight_factor, task_dim)
    }
}

impl OneSidedRow {
    pub(super) fn new(n: usize) -> Self {
        Self {
            on: false,
            coeffs: vec![0.0; n],
            bound: 0.0,
            norm: 0.0,
            min_violation: 0.0,
        }
    }

    /// `coeffs`·u − `bound`: ≥ 0 when u meets the row.
    pub(super) fn margin(&self, u: &[f64]) -> f64 {
        let mut v = -self.bound;
        for j in 0..self.coeffs.len() {
            v += self.coeffs[j] * u[j];
        }
        v
    }
}

/// The damped task level ½‖e‖²_W + ½ρ‖q̈ − q̈⁰‖²_M (strict), q̈⁰ the closed form.
pub(super) struct TaskDamping {
    /// ρ.
    pub(super) weight: f64,
    /// q̈⁰.
    reference: Vec<f64>,
    /// Cholesky factor of A3ᵀA3 + ρM (the level's Hessian over q̈), valid when `hessian_ok`.
    hessian_factor: DMatrix<f64>,
    hessian_ok: bool,
    /// The damping residual over u: Lᵀ T u − Lᵀ(q̈⁰ − d0), M = L Lᵀ.
    rows_u: DMatrix<f64>,
    target_u: Vec<f64>,
}

impl TaskDamping {
    pub(super) fn new(n: usize) -> Self {
        Self {
            weight: 0.0,
            reference: vec![0.0; n],
            hessian_factor: DMatrix::zeros(n, n),
            hessian_ok: false,
            rows_u: DMatrix::zeros(n, n),
            target_u: vec![0.0; n],
        }
    }
}

/// R = A T and t = c − A d0 for the first `rows` rows (residual A q̈ − c = R u − t).
fn rows_over_u(
    a: &DMatrix<f64>,
    c: &[f64],
    r: &mut DMatrix<f64>,
    t: &mut [f64],
    rows: usize,
    scaling: &Scaling,
) {
    let qdd_at_centre = &scaling.qdd_at_centre;
    let n = qdd_at_centre.len();
    for i in 0..rows {
        let mut a_d0 = 0.0;
        for j in 0..n {
            r[(i, j)] = scaling.row_over_u(|l| a[(i, l)], j);
            a_d0 += a[(i, j)] * qdd_at_centre[j];
        }
        t[i] = c[i] - a_d0;
    }
}

impl Prepared {
    /// The residuals of levels 2-4 over q̈ and over u, the one-sided safety row, and the
    /// damping rows of the task level.
    pub(super) fn set_objectives(
        &mut self,
        problem: &QpProblem,
        input: &CycleInput,
        settings: &QpSettings,
    ) {
        let (n, task_dim) = (self.n, self.task_dim);
        let (scaling, obj) = (&self.scaling, &mut self.objectives);
        let (qdd_per_u, qdd_at_centre) = (&scaling.qdd_per_u, &scaling.qdd_at_centre);
        // Safety over q̈.
        let activity = input.safety.activity.clamp(0.0, 1.0);
        obj.activity = activity;
        let safety_jacobian = &input.safety.jacobian;
        obj.safety_rows.fill(0.0);
        obj.safety_target.iter_mut().for_each(|v| *v = 0.0);
        let mut safety_on =
            activity > settings.safety_activation && settings.lowest_level >= Level::Safety;
        // The direction â: the input's, else a_O*'s.
        let dir = if input.safety.direction.norm() > 0.0 {
            &input.safety.direction
        } else {
            &input.safety.acc_des
        };
        let dir_norm = dir.norm();
        match settings.safety_axes {
            SafetyAxes::Full => {
                for k in 0..SAFETY_ROWS {
                    for j in 0..n {
                        obj.safety_rows[(k, j)] = safety_jacobian[(k, j)];
                    }
                    obj.safety_target[k] = input.safety.acc_des[k] - input.safety.jdot_qdot[k];
                }
            }
            SafetyAxes::Normal | SafetyAxes::OneSided => {
                if dir_norm > 0.0 {
                    let e = [dir[0] / dir_norm, dir[1] / dir_norm, dir[2] / dir_norm];
                    for j in 0..n {
                        obj.safety_rows[(0, j)] = (0..SAFETY_ROWS)
                            .map(|k| e[k] * safety_jacobian[(k, j)])
                            .sum();
                    }
                    obj.safety_target[0] = (0..SAFETY_ROWS)
                        .map(|k| e[k] * (input.safety.acc_des[k] - input.safety.jdot_qdot[k]))
                        .sum::<f64>();
                } else {
                    safety_on = false;
                }
            }
        }
        if !(obj.safety_rows.norm() > 0.0) {
            safety_on = false;
        }
        obj.safety_on = safety_on;
        // Task over q̈: Lᵀ(J q̈ + J̇q̇ − ẍ*), W = L Lᵀ.
        let task_jacobian = &input.task.jacobian;
        let weight_factor = &obj.task_weight_factor;
        for i in 0..task_dim {
            for j in 0..n {
                let mut v = 0.0;
                for k in i..task_dim {
                    v += weight_factor[(k, i)] * task_jacobian[(k, j)];
                }
                obj.task_rows[(i, j)] = v;
            }
            let mut v = 0.0;
            for k in i..task_dim {
                v += weight_factor[(k, i)] * (input.task.acc_des[k] - input.task.jdot_qdot[k]);
            }
            obj.task_target[i] = v;
        }
        let gains = &problem.posture;
        for j in 0..n {
            obj.posture_target[j] = gains.stiffness[j] * (input.posture.q_rest[j] - input.q[j])
                - gains.damping[j] * input.qdot[j];
        }
        // The same over u.
        rows_over_u(
            &obj.safety_rows,
            &obj.safety_target,
            &mut obj.safety_rows_u,
            &mut obj.safety_target_u,
            SAFETY_ROWS,
            scaling,
        );
        // The one-sided row over u, normalised: a q̈ ≥ c with q̈ = d0 + T u.
        if safety_on && settings.safety_axes == SafetyAxes::OneSided {
            let row = &mut self.one_sided;
            let norm = (0..n)
                .map(|j| obj.safety_rows_u[(0, j)].powi(2))
                .sum::<f64>()
                .sqrt();
            if norm > 0.0 && norm.is_finite() {
                row.on = true;
                row.norm = norm;
                for j in 0..n {
                    row.coeffs[j] = obj.safety_rows_u[(0, j)] / norm;
                }
                row.bound = obj.safety_target_u[0] / norm;
            } else {
                // x_O cannot be moved along â by any torque: nothing to prescribe.
                obj.safety_on = false;
            }
        }
        rows_over_u(
            &obj.task_rows,
            &obj.task_target,
            &mut obj.task_rows_u,
            &mut obj.task_target_u,
            task_dim,
            scaling,
        );
        for j in 0..n {
            obj.posture_offset[j] = obj.posture_target[j] - qdd_at_centre[j];
        }
        obj.posture_metric = settings.posture_metric;
        let factor = &self.dynamics.mass_factor;
        let damping = &mut self.damping;
        damping.weight = settings.task_damping;
        damping.hessian_ok = false;
        if damping.weight > 0.0 {
            // ½ρ‖Lᵀ(q̈ − q̈⁰)‖², M = L Lᵀ: rows Lᵀ T (the target follows once q̈⁰ is known).
            for i in 0..n {
                for j in 0..n {
                    let mut v = 0.0;
                    for k in i..n {
                        v += factor[(k, i)] * qdd_per_u[(k, j)];
                    }
                    damping.rows_u[(i, j)] = v;
                }
            }
        }
        if obj.posture_metric == PostureMetric::Inertia {
            // ½‖Lᵀ(q̈ − c4)‖², M = L Lᵀ: rows Lᵀ T, targets Lᵀ(c4 − d0).
            for i in 0..n {
                for j in 0..n {
                    let mut v = 0.0;
                    for k in i..n {
                        v += factor[(k, i)] * qdd_per_u[(k, j)];
                    }
                    obj.posture_rows_u[(i, j)] = v;
                }
                let mut v = 0.0;
                for k in i..n {
                    v += factor[(k, i)] * obj.posture_offset[k];
                }
                obj.posture_target_u[i] = v;
            }
        } else {
            obj.posture_rows_u.copy_from(qdd_per_u);
            obj.posture_target_u.copy_from_slice(&obj.posture_offset);
        }
    }

    /// The one-sided safety row's margin at a q̈ in m/s²: a q̈ − c (≥ 0 when it holds; +∞ when
    /// the row is off).
    pub(super) fn qdd_safety_margin(&self, qdd: &[f64]) -> f64 {
        if !self.one_sided.on {
            return f64::INFINITY;
        }
        let obj = &self.objectives;
        let mut v = -obj.safety_target[0];
        for j in 0..self.n {
            v += obj.safety_rows[(0, j)] * qdd[j];
        }
        v
    }

    /// Records q̈⁰ = `qdd` (the closed-form hierarchy without inequalities) for the damped task
    /// level: its target over u, and the factor of A3ᵀA3 + ρM.
    pub(super) fn set_damping_reference(&mut self, qdd: &[f64]) {
        let n = self.n;
        let (factor, mass) = (&self.dynamics.mass_factor, &self.dynamics.mass);
        let (d0, task_rows) = (&self.scaling.qdd_at_centre, &self.objectives.task_rows);
        let damping = &mut self.damping;
        damping.reference.copy_from_slice(qdd);
        for i in 0..n {
            let mut v = 0.0;
            for k in i..n {
                v += factor[(k, i)] * (qdd[k] - d0[k]);
            }
            damping.target_u[i] = v;
        }
        for i in 0..n {
            for j in 0..n {
                let mut h = damping.weight * mass[(i, j)];
                for k in 0..self.task_dim {
                    h += task_rows[(k, i)] * task_rows[(k, j)];
                }
                damping.hessian_factor[(i, j)] = h;
            }
        }
        damping.hessian_ok = cholesky(&mut damping.hessian_factor, n);
    }

    /// The damped task level's optimum with the one-sided safety row a q̈ ≥ c as an equality,
    /// from its unconstrained optimum q̈⁰ = `qdd`: q̈⁰ + λ H⁻¹aᵀ with a q̈ = c (a rank-one step;
    /// `work` is scratch). False when H could not be factored.
    pub(super) fn damped_row_step(&self, qdd: &mut [f64], work: &mut [f64]) -> bool {
        let n = self.n;
        let (damping, safety_rows) = (&self.damping, &self.objectives.safety_rows);
        if !damping.hessian_ok {
            return false;
        }
        for j in 0..n {
            work[j] = safety_rows[(0, j)];
        }
        cholesky_solve(&damping.hessian_factor, n, work);
        let curvature: f64 = (0..n).map(|j| safety_rows[(0, j)] * work[j]).sum();
        if !(curvature > 0.0) {
            return false;
        }
        let lambda = -self.qdd_safety_margin(qdd) / curvature;
        for j in 0..n {
            qdd[j] += lambda * work[j];
        }
        true
    }
}

/// P += w RᵀR, q −= w Rᵀt (rows 0..`rows` of R; the columns of R are the first variables): adds
/// w·½‖R u − t‖² to the objective, up to a constant.
fn add_least_squares(qp: &mut DenseQp, r: &nalgebra::DMatrix<f64>, t: &[f64], rows: usize, w: f64) {
    let n = r.ncols();
    for j in 0..n {
        for i in 0..=j {
            let mut s = 0.0;
            for l in 0..rows {
                s += r[(l, i)] * r[(l, j)];
            }
            qp.p[(i, j)] += w * s;
        }
        let mut s = 0.0;
        for l in 0..rows {
            s += r[(l, j)] * t[l];
        }
        qp.q[j] -= w * s;
    }
}

/// Divides P and q by P's largest diagonal entry: the argmin is unchanged, and Clarabel's gap
/// tolerances then mean the same whatever the level's units.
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
pub(super) fn fill_objective(prep: &Prepared, qp: &mut DenseQp, level: Level) {
    let (obj, damping) = (&prep.objectives, &prep.damping);
    let w = 1.0;
    qp.p.fill(0.0);
    qp.q.iter_mut().for_each(|v| *v = 0.0);
    match level {
        Level::Safety => {
            add_least_squares(qp, &obj.safety_rows_u, &obj.safety_target_u, SAFETY_ROWS, w)
        }
        Level::Task => {
            add_least_squares(qp, &obj.task_rows_u, &obj.task_target_u, prep.task_dim, w);
            if damping.weight > 0.0 {
                add_least_squares(
                    qp,
                    &damping.rows_u,
                    &damping.target_u,
                    prep.n,
                    damping.weight,
                );
            }
        }
        Level::Posture => {
            add_least_squares(qp, &obj.posture_rows_u, &obj.posture_target_u, prep.n, w)
        }
        Level::Hard => {}
    }
    scale_objective(qp);
}

/// The weighted QP's objective: w_s·r·safety (unless one-sided) + w_t·task + w_p·posture over u,
/// with `slack` the P entry of the one-sided safety slack (variable n) when the QP carries it.
pub(super) fn fill_weighted_objective(
    prep: &Prepared,
    qp: &mut DenseQp,
    (safety, task, posture): (f64, f64, f64),
    slack: Option<f64>,
) {
    let n = prep.n;
    let obj = &prep.objectives;
    qp.p.fill(0.0);
    qp.q.iter_mut().for_each(|v| *v = 0.0);
    if safety > 0.0 && !prep.one_sided.on {
        add_least_squares(
            qp,
            &obj.safety_rows_u,
            &obj.safety_target_u,
            SAFETY_ROWS,
            safety,
        );
    }
    add_least_squares(
        qp,
        &obj.task_rows_u,
        &obj.task_target_u,
        prep.task_dim,
        task,
    );
    add_least_squares(qp, &obj.posture_rows_u, &obj.posture_target_u, n, posture);
    if let Some(p) = slack {
        qp.p[(n, n)] = p;
    }
    scale_objective(qp);
}
