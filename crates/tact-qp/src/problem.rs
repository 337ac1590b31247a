//! The immutable description of the control problem: dimensions, control period, limits, the
//! torque-rate limit, the barrier's and the posture's constants. Built once, given to
//! [`crate::QpController::new`], which checks it and keeps it for its lifetime (as tact-robot's
//! `RobotModel` is built once and each cycle's `RobotData` changes); what changes every cycle is in
//! [`crate::CycleInput`].
//!
//! Conventions as in [`crate::CycleInput`]: n joints, bounds ±∞ where absent (never NaN).

use nalgebra::DVector;

use crate::qp::BuildError;

/// The distance barrier's constants (the barrier's per-cycle state is [`crate::BarrierInput`]).
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct BarrierParams {
    /// Minimum distance d_min \[m\] (finite). Default 0.15 m.
    #[cfg_attr(feature = "serde", serde(with = "crate::serde_form::number"))]
    pub d_min: f64,
    /// Barrier gain k0 [1/s²] (finite, ≥ 0). Default 100.
    #[cfg_attr(feature = "serde", serde(with = "crate::serde_form::number"))]
    pub k0: f64,
    /// Barrier gain k1 [1/s] (finite, ≥ 0). Default 20 (critically damped with k0 = 100).
    #[cfg_attr(feature = "serde", serde(with = "crate::serde_form::number"))]
    pub k1: f64,
}

impl Default for BarrierParams {
    fn default() -> Self {
        Self {
            d_min: 0.15,
            k0: 100.0,
            k1: 20.0,
        }
    }
}

/// The largest number of further barrier points a problem takes ([`QpProblem::with_barrier_points`]):
/// more than a serial arm's links, and few enough that level 1 stays a small QP.
pub const MAX_BARRIER_POINTS: usize = 16;

/// The posture level's gains: q̈_post* = K_post (q_rest − q) − D_post q̇, per joint (the rest
/// posture q_rest is per cycle, [`crate::PostureInput`]).
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct PostureGains {
    /// Diagonal stiffness K_post (n) [1/s²] (finite). Default 25.
    #[cfg_attr(feature = "serde", serde(with = "crate::serde_form::vector"))]
    pub stiffness: DVector<f64>,
    /// Diagonal damping D_post (n) [1/s] (finite). Default 10.
    #[cfg_attr(feature = "serde", serde(with = "crate::serde_form::vector"))]
    pub damping: DVector<f64>,
}

/// The control problem, fixed for a controller's lifetime. The dynamics are
/// M(q) q̈ + h(q, q̇) = τ, sampled every `dt`.
///
/// ```
/// use tact_qp::QpProblem;
/// let mut p = QpProblem::new(7, 6);
/// p.dt = 2e-3; // 500 Hz
/// for i in 0..7 {
///     p.tau_min[i] = -20.0;
///     p.tau_max[i] = 20.0;
///     p.tau_rate_max[i] = 1000.0; // N·m/s: at most 2 N·m per 2 ms cycle
/// }
/// assert_eq!(p.dtau_max(0), 2.0);
/// ```
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct QpProblem {
    n: usize,
    task_dim: usize,
    /// Number of further barrier points, each its own level-1 row besides x_O's
    /// ([`crate::BarrierInput::points`]); fixed with the dimensions. Default 0.
    #[cfg_attr(feature = "serde", serde(default))]
    barrier_points: usize,
    /// Control period dt \[s\] (finite, > 0): the step of the next-step joint limits and the
    /// period over which the torque-rate limit allows Δτ_max = τ̇_max·dt. Default 1e-3 (1 kHz).
    #[cfg_attr(feature = "serde", serde(with = "crate::serde_form::number"))]
    pub dt: f64,
    /// Lower torque limits (n) [N·m], −∞ if absent. Default −∞.
    #[cfg_attr(feature = "serde", serde(with = "crate::serde_form::vector"))]
    pub tau_min: DVector<f64>,
    /// Upper torque limits (n) [N·m], +∞ if absent. Default +∞. τ_min ≤ τ_max.
    #[cfg_attr(feature = "serde", serde(with = "crate::serde_form::vector"))]
    pub tau_max: DVector<f64>,
    /// Torque-rate limit τ̇_max (n) [N·m/s], a rate per second (≥ 0; +∞ if absent): each cycle
    /// |τ − τ_prev| ≤ Δτ_max = τ̇_max·dt, so the limit means the same at any control period.
    /// Default +∞.
    #[cfg_attr(feature = "serde", serde(with = "crate::serde_form::vector"))]
    pub tau_rate_max: DVector<f64>,
    /// Lower joint position limits (n) \[rad\], −∞ if absent. Default −∞.
    #[cfg_attr(feature = "serde", serde(with = "crate::serde_form::vector"))]
    pub q_min: DVector<f64>,
    /// Upper joint position limits (n) \[rad\], +∞ if absent. Default +∞. q_min ≤ q_max.
    #[cfg_attr(feature = "serde", serde(with = "crate::serde_form::vector"))]
    pub q_max: DVector<f64>,
    /// Joint speed limits (n) [rad/s] (≥ 0): |q̇| ≤ q̇_max; +∞ if absent. Default +∞.
    #[cfg_attr(feature = "serde", serde(with = "crate::serde_form::vector"))]
    pub qdot_max: DVector<f64>,
    /// The distance barrier's constants.
    pub barrier: BarrierParams,
    /// The posture level's gains.
    pub posture: PostureGains,
}

impl QpProblem {
    /// A problem for `n` joints and a task of dimension `task_dim` (3: position, 6: position and
    /// orientation; any value ≥ 1 is accepted), sampled at 1 kHz, with every limit absent (±∞)
    /// and the gains at their documented defaults.
    pub fn new(n: usize, task_dim: usize) -> Self {
        Self {
            n,
            task_dim,
            barrier_points: 0,
            dt: 1e-3,
            tau_min: DVector::from_element(n, f64::NEG_INFINITY),
            tau_max: DVector::from_element(n, f64::INFINITY),
            tau_rate_max: DVector::from_element(n, f64::INFINITY),
            q_min: DVector::from_element(n, f64::NEG_INFINITY),
            q_max: DVector::from_element(n, f64::INFINITY),
            qdot_max: DVector::from_element(n, f64::INFINITY),
            barrier: BarrierParams::default(),
            posture: PostureGains {
                stiffness: DVector::from_element(n, 25.0),
                damping: DVector::from_element(n, 10.0),
            },
        }
    }

    /// Number of joints n.
    pub fn n(&self) -> usize {
        self.n
    }

    /// Task dimension m.
    pub fn task_dim(&self) -> usize {
        self.task_dim
    }

    /// The problem with `k` further barrier points (at most [`MAX_BARRIER_POINTS`]): level 1 then
    /// has one row per point besides x_O's, each with its own slack, and a [`crate::CycleInput`]
    /// for it comes from [`crate::CycleInput::for_problem`].
    pub fn with_barrier_points(mut self, k: usize) -> Self {
        self.barrier_points = k;
        self
    }

    /// Number of further barrier points (see [`QpProblem::with_barrier_points`]).
    pub fn barrier_points(&self) -> usize {
        self.barrier_points
    }

    /// The torque-rate limit per cycle of joint `i`, Δτ_max = τ̇_max·dt [N·m] (+∞ where the rate
    /// is unlimited; NaN for a joint i ≥ n).
    pub fn dtau_max(&self, i: usize) -> f64 {
        let rate = self.tau_rate_max.get(i).copied().unwrap_or(f64::NAN);
        if rate == f64::INFINITY {
            f64::INFINITY
        } else {
            rate * self.dt
        }
    }

    /// Checks the problem against its documented ranges (in [`crate::QpController::new`]).
    pub(crate) fn validate(&self) -> Result<(), BuildError> {
        let (n, m) = (self.n, self.task_dim);
        if n == 0 || m == 0 {
            return Err(BuildError::BadDimension);
        }
        let bad = |name| Err(BuildError::BadProblem(name));
        if self.barrier_points > MAX_BARRIER_POINTS {
            return bad("barrier_points");
        }
        let vectors = [
            (&self.tau_min, "tau_min"),
            (&self.tau_max, "tau_max"),
            (&self.tau_rate_max, "tau_rate_max"),
            (&self.q_min, "q_min"),
            (&self.q_max, "q_max"),
            (&self.qdot_max, "qdot_max"),
            (&self.posture.stiffness, "posture.stiffness"),
            (&self.posture.damping, "posture.damping"),
        ];
        for (v, name) in vectors {
            if v.len() != n || v.iter().any(|x| x.is_nan()) {
                return bad(name);
            }
        }
        if !(self.dt.is_finite() && self.dt > 0.0) {
            return bad("dt");
        }
        for i in 0..n {
            let (tmin, tmax) = (self.tau_min[i], self.tau_max[i]);
            if tmin == f64::INFINITY || tmax == f64::NEG_INFINITY || tmin > tmax {
                return bad("tau_min, tau_max");
            }
            let (qmin, qmax) = (self.q_min[i], self.q_max[i]);
            if qmin == f64::INFINITY || qmax == f64::NEG_INFINITY || qmin > qmax {
                return bad("q_min, q_max");
            }
            if self.qdot_max[i] < 0.0 {
                return bad("qdot_max");
            }
            if self.tau_rate_max[i] < 0.0 {
                return bad("tau_rate_max");
            }
            if !self.posture.stiffness[i].is_finite() {
                return bad("posture.stiffness");
            }
            if !self.posture.damping[i].is_finite() {
                return bad("posture.damping");
            }
        }
        let b = &self.barrier;
        if !b.d_min.is_finite() {
            return bad("barrier.d_min");
        }
        if !(b.k0.is_finite() && b.k0 >= 0.0) {
            return bad("barrier.k0");
        }
        if !(b.k1.is_finite() && b.k1 >= 0.0) {
            return bad("barrier.k1");
        }
        Ok(())
    }
}
