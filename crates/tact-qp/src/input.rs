//! The per-cycle input, filled by the controller from the robot model, the learned skill and the
//! risk indicator: only what changes every cycle (the state, the dynamics, the levels' Jacobians
//! and targets, the barrier's geometry); the constants (control period, limits, rate limit, gains)
//! are the controller's [`crate::QpProblem`]. Every buffer is allocated once by
//! [`CycleInput::new`]; writing into the buffers (element-wise, `copy_from`, `fill`, ...) never
//! allocates. Replacing a buffer by one of another size makes the cycle fall back
//! ([`crate::FallbackKind::InvalidInput`]).
//!
//! Conventions: joint space has n joints (fixed at construction); Cartesian quantities are in the
//! world frame; a Jacobian maps joint velocities [rad/s] to the point's linear velocity [m/s]
//! (rows 0..3) and, for a 6-row task, then to the angular velocity [rad/s] (rows 3..6).

use nalgebra::{DMatrix, DVector};

/// Task level input (level 3): the learned reproduction at the tool.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct TaskInput {
    /// Tool Jacobian J_T (m×n, world frame, linear rows first), m = 3 or 6.
    #[cfg_attr(feature = "serde", serde(with = "crate::serde_form::matrix"))]
    pub jacobian: DMatrix<f64>,
    /// J̇_T q̇ (m): linear [m/s²] then angular [rad/s²].
    #[cfg_attr(feature = "serde", serde(with = "crate::serde_form::vector"))]
    pub jdot_qdot: DVector<f64>,
    /// Desired task acceleration ẍ_T* (m): linear [m/s²] then angular [rad/s²].
    #[cfg_attr(feature = "serde", serde(with = "crate::serde_form::vector"))]
    pub acc_des: DVector<f64>,
    /// Task weight W_T (m×m, symmetric positive definite): the learned precision, e.g. K̂(t)
    /// normalised, so the task yields where the demonstrations varied. Its lower triangle is used.
    #[cfg_attr(feature = "serde", serde(with = "crate::serde_form::matrix"))]
    pub weight: DMatrix<f64>,
}

/// Safety level input (level 2): the repulsion at the closest robot point x_O.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct SafetyInput {
    /// Point Jacobian J_O (3×n, world frame) of x_O on its link.
    #[cfg_attr(feature = "serde", serde(with = "crate::serde_form::matrix"))]
    pub jacobian: DMatrix<f64>,
    /// J̇_O q̇ (3) [m/s²].
    #[cfg_attr(feature = "serde", serde(with = "crate::serde_form::vector"))]
    pub jdot_qdot: DVector<f64>,
    /// Reference acceleration a_O* of x_O (3) [m/s²], world frame: the target of
    /// [`crate::SafetyAxes::Full`], and along the direction â the target of
    /// [`crate::SafetyAxes::Normal`] and the lower bound of [`crate::SafetyAxes::OneSided`]
    /// (e.g. f_O/m_T, or the acceleration x_O gets under mode (a)).
    #[cfg_attr(feature = "serde", serde(with = "crate::serde_form::vector"))]
    pub acc_des: DVector<f64>,
    /// Repulsion direction â (3), from the user towards x_O, world frame (normalised internally).
    /// Zero: â = a_O*/|a_O*| (and the level is inactive when both are zero). Used by
    /// [`crate::SafetyAxes::Normal`] and [`crate::SafetyAxes::OneSided`].
    #[cfg_attr(feature = "serde", serde(with = "crate::serde_form::vector"))]
    pub direction: DVector<f64>,
    /// Activity r ∈ [0, 1] (the risk indicator; values outside are clamped). The level is
    /// inactive at or below [`crate::QpSettings::safety_activation`].
    #[cfg_attr(feature = "serde", serde(with = "crate::serde_form::number"))]
    pub activity: f64,
}

/// Distance barrier input (optional part of level 1): a second-order control barrier function
/// on h = d − d_min (see the crate docs for the approximation made; d_min and the gains are
/// [`crate::BarrierParams`]).
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct BarrierInput {
    /// Whether the barrier row is imposed this cycle. Default false.
    pub enabled: bool,
    /// Distance d = |x_O − x_U| \[m\] from the head to the closest robot point.
    #[cfg_attr(feature = "serde", serde(with = "crate::serde_form::number"))]
    pub distance: f64,
    /// Unit normal n (3), from the head towards the robot point, world frame (normalised
    /// internally; a zero vector is invalid while enabled).
    #[cfg_attr(feature = "serde", serde(with = "crate::serde_form::vector"))]
    pub normal: DVector<f64>,
    /// Velocity of the head ẋ_U (3) [m/s], world frame, entering ḣ = nᵀ(J_O q̇ − ẋ_U). Default 0.
    #[cfg_attr(feature = "serde", serde(with = "crate::serde_form::vector"))]
    pub head_velocity: DVector<f64>,
    /// Further barrier points, one level-1 row each, as many as [`crate::QpProblem::barrier_points`]:
    /// other links near the head (x_O's row covers only the nearest), or points of a carried
    /// object above a static obstacle. Each row is imposed while both it and the barrier are
    /// enabled.
    #[cfg_attr(feature = "serde", serde(default))]
    pub points: Vec<BarrierPoint>,
}

/// A further barrier row (level 1): h = d − d_min on a robot point x_P of its own, ḣ = nᵀ(J_P q̇ −
/// v), ḧ ≈ nᵀ(J_P q̈ + J̇_P q̇) ≥ −k1 ḣ − k0 h, with the problem's k0 and k1 and this point's d_min.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct BarrierPoint {
    /// Whether the row is imposed this cycle. Default false.
    pub enabled: bool,
    /// Distance d from the obstacle to x_P \[m\].
    #[cfg_attr(feature = "serde", serde(with = "crate::serde_form::number"))]
    pub distance: f64,
    /// The row's own minimum distance d_min \[m\] (e.g. the problem's d_min for a head, 0 for a
    /// table's top).
    #[cfg_attr(feature = "serde", serde(with = "crate::serde_form::number"))]
    pub min_distance: f64,
    /// Unit normal n (3), from the obstacle towards x_P, world frame (normalised internally; a
    /// zero vector is invalid while enabled).
    #[cfg_attr(feature = "serde", serde(with = "crate::serde_form::vector"))]
    pub normal: DVector<f64>,
    /// Point Jacobian J_P (3×n, world frame) of x_P on its link.
    #[cfg_attr(feature = "serde", serde(with = "crate::serde_form::matrix"))]
    pub jacobian: DMatrix<f64>,
    /// J̇_P q̇ (3) [m/s²].
    #[cfg_attr(feature = "serde", serde(with = "crate::serde_form::vector"))]
    pub jdot_qdot: DVector<f64>,
    /// The obstacle's velocity v (3) [m/s], world frame (a head's ẋ_U; 0 for a static obstacle).
    #[cfg_attr(feature = "serde", serde(with = "crate::serde_form::vector"))]
    pub obstacle_velocity: DVector<f64>,
}

impl BarrierPoint {
    /// A disabled point for `n` joints (d = 1 m, d_min = 0, n = x̂, J_P = 0).
    pub fn new(n: usize) -> Self {
        Self {
            enabled: false,
            distance: 1.0,
            min_distance: 0.0,
            normal: DVector::from_column_slice(&[1.0, 0.0, 0.0]),
            jacobian: DMatrix::zeros(3, n),
            jdot_qdot: DVector::zeros(3),
            obstacle_velocity: DVector::zeros(3),
        }
    }

    fn has_shape(&self, n: usize) -> bool {
        self.normal.len() == 3
            && self.jacobian.nrows() == 3
            && self.jacobian.ncols() == n
            && self.jdot_qdot.len() == 3
            && self.obstacle_velocity.len() == 3
    }
}

/// Posture level input (level 4): q̈_post* = K_post (q_rest − q) − D_post q̇, per joint (the gains
/// are [`crate::PostureGains`]).
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct PostureInput {
    /// Rest posture q_rest (n) \[rad\].
    #[cfg_attr(feature = "serde", serde(with = "crate::serde_form::vector"))]
    pub q_rest: DVector<f64>,
}

/// Everything that changes from one control cycle to the next. The dynamics are
/// M(q) q̈ + h(q, q̇) = τ; the control period, the limits and the gains are the controller's
/// [`crate::QpProblem`].
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct CycleInput {
    /// Joint-space inertia M(q) (n×n) [kg·m²], including the rotor inertias (armature); symmetric
    /// positive definite (symmetry is checked, the lower triangle is used).
    #[cfg_attr(feature = "serde", serde(with = "crate::serde_form::matrix"))]
    pub mass: DMatrix<f64>,
    /// h(q, q̇) (n) [N·m]: Coriolis, centrifugal and gravity torques.
    #[cfg_attr(feature = "serde", serde(with = "crate::serde_form::vector"))]
    pub bias: DVector<f64>,
    /// Joint positions q (n) \[rad\].
    #[cfg_attr(feature = "serde", serde(with = "crate::serde_form::vector"))]
    pub q: DVector<f64>,
    /// Joint velocities q̇ (n) [rad/s].
    #[cfg_attr(feature = "serde", serde(with = "crate::serde_form::vector"))]
    pub qdot: DVector<f64>,
    /// Torque commanded in the previous cycle τ_prev (n) [N·m] (the rate limit's reference).
    #[cfg_attr(feature = "serde", serde(with = "crate::serde_form::vector"))]
    pub tau_prev: DVector<f64>,
    /// Task (level 3).
    pub task: TaskInput,
    /// Safety (level 2).
    pub safety: SafetyInput,
    /// Distance barrier (level 1, optional).
    pub barrier: BarrierInput,
    /// Posture (level 4).
    pub posture: PostureInput,
    /// The caller's fallback torque (n) [N·m], mode (a)'s torque. On a fallback it is saturated
    /// to the torque box and rate-limited (see the crate docs).
    #[cfg_attr(feature = "serde", serde(with = "crate::serde_form::vector"))]
    pub tau_fallback: DVector<f64>,
}

impl CycleInput {
    /// Allocates an input for `n` joints and a task of dimension `task_dim` (3: position, 6:
    /// position and orientation; any value ≥ 1 is accepted), the dimensions of the controller's
    /// [`crate::QpProblem`], without further barrier points (a problem with them takes
    /// [`CycleInput::for_problem`]). Matrices start at zero except M = I and W_T = I.
    pub fn new(n: usize, task_dim: usize) -> Self {
        Self {
            mass: DMatrix::identity(n, n),
            bias: DVector::zeros(n),
            q: DVector::zeros(n),
            qdot: DVector::zeros(n),
            tau_prev: DVector::zeros(n),
            task: TaskInput {
                jacobian: DMatrix::zeros(task_dim, n),
                jdot_qdot: DVector::zeros(task_dim),
                acc_des: DVector::zeros(task_dim),
                weight: DMatrix::identity(task_dim, task_dim),
            },
            safety: SafetyInput {
                jacobian: DMatrix::zeros(3, n),
                jdot_qdot: DVector::zeros(3),
                acc_des: DVector::zeros(3),
                direction: DVector::zeros(3),
                activity: 0.0,
            },
            barrier: BarrierInput {
                enabled: false,
                distance: 1.0,
                normal: DVector::from_column_slice(&[1.0, 0.0, 0.0]),
                head_velocity: DVector::zeros(3),
                points: Vec::new(),
            },
            posture: PostureInput {
                q_rest: DVector::zeros(n),
            },
            tau_fallback: DVector::zeros(n),
        }
    }

    /// Allocates an input with the dimensions of `problem`, its further barrier points included
    /// (disabled).
    pub fn for_problem(problem: &crate::QpProblem) -> Self {
        let n = problem.n();
        let mut input = Self::new(n, problem.task_dim());
        // A problem beyond MAX_BARRIER_POINTS is refused by QpController::new; its input is not built.
        input.barrier.points = (0..problem.barrier_points().min(crate::MAX_BARRIER_POINTS))
            .map(|_| BarrierPoint::new(n))
            .collect();
        input
    }

    /// Number of joints n.
    pub fn n(&self) -> usize {
        self.q.len()
    }

    /// Task dimension m.
    pub fn task_dim(&self) -> usize {
        self.task.acc_des.len()
    }

    /// True when every buffer has the shape `new(n, task_dim)` gave it (and every further barrier
    /// point the shape of `BarrierPoint::new(n)`; their number is checked against the problem's).
    pub fn has_shape(&self, n: usize, m: usize) -> bool {
        let v = |x: &DVector<f64>, k: usize| x.len() == k;
        let mm = |x: &DMatrix<f64>, r: usize, c: usize| x.nrows() == r && x.ncols() == c;
        mm(&self.mass, n, n)
            && v(&self.bias, n)
            && v(&self.q, n)
            && v(&self.qdot, n)
            && v(&self.tau_prev, n)
            && mm(&self.task.jacobian, m, n)
            && v(&self.task.jdot_qdot, m)
            && v(&self.task.acc_des, m)
            && mm(&self.task.weight, m, m)
            && mm(&self.safety.jacobian, 3, n)
            && v(&self.safety.jdot_qdot, 3)
            && v(&self.safety.acc_des, 3)
            && v(&self.safety.direction, 3)
            && v(&self.barrier.normal, 3)
            && v(&self.barrier.head_velocity, 3)
            && v(&self.posture.q_rest, n)
            && v(&self.tau_fallback, n)
            && self.barrier.points.iter().all(|p| p.has_shape(n))
    }
}
