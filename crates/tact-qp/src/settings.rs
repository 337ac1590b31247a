//! Settings of the prioritised QP controller, each with a documented default (Clarabel.rs style:
//! plain structs with public fields and a `Default` implementation).

use crate::qp::BuildError;

/// How the priority levels are resolved.
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(rename_all = "kebab-case")
)]
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Resolution {
    /// Lexicographic: each level is solved with the optimum of the levels above it kept as a
    /// constraint (see the crate docs for the exact tolerance).
    Strict,
    /// One QP whose objective is the weighted sum of the safety, task and posture objectives
    /// ([`Weights`]); the hard level is still resolved first and kept (it is never traded).
    Weighted,
}

/// The priority levels, highest first.
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(rename_all = "kebab-case")
)]
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Level {
    /// Level 1: torque box ∩ torque-rate box (always hard), next-step joint position and velocity
    /// limits and the optional distance barrier (made always feasible by minimising their
    /// violation).
    Hard = 0,
    /// Level 2: the repulsion objective at the closest robot point x_O.
    Safety = 1,
    /// Level 3: the learned task acceleration at the tool, weighted by the task weight (the learned stiffness
    /// or precision).
    Task = 2,
    /// Level 4: damping and rest posture, in what is left.
    Posture = 3,
}

impl Level {
    /// All levels, highest priority first.
    pub const ALL: [Level; 4] = [Level::Hard, Level::Safety, Level::Task, Level::Posture];

    /// Index 0..4 of the level (0 = [`Level::Hard`]).
    pub fn index(self) -> usize {
        self as usize
    }
}

/// What the safety level prescribes at the closest point x_O. â is the repulsion direction
/// ([`crate::SafetyInput::direction`], or a_O*/|a_O*| when that is zero) and a_O* the reference
/// acceleration ([`crate::SafetyInput::acc_des`]).
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(rename_all = "kebab-case")
)]
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum SafetyAxes {
    /// All three components, as an objective: J_O q̈ + J̇_O q̇ = a_O* (the crate's default). In
    /// strict mode this uses up to 3 degrees of freedom of the arm whenever the level is active.
    Full,
    /// Only the component along â, as an objective: âᵀ(J_O q̈ + J̇_O q̇) = âᵀa_O*; tangential
    /// motion of x_O is left to the task. Uses at most one degree of freedom, and pins it.
    Normal,
    /// One-sided, along â: âᵀ(J_O q̈ + J̇_O q̇) ≥ âᵀa_O* (x_O accelerates away from the user at
    /// least as much as asked, and may move away faster). The level minimises the violation
    /// s₂ = max(0, âᵀa_O* − âᵀ(J_O q̈ + J̇_O q̇)); strict: its minimum s₂* is kept as an
    /// inequality for the levels below (which keep every other freedom); weighted: the objective
    /// is ½ s₂². Inactive when â = 0.
    OneSided,
}

/// How the joint position limits enter level 1 (the speed limits are always |q̇ + q̈ dt| ≤ q̇_max).
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(rename_all = "kebab-case")
)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum JointLimitForm {
    /// Next step only: q_min ≤ q + (q̇ + q̈ dt) dt ≤ q_max (the crate's default). Looks one cycle
    /// ahead: with a torque-rate limit a fast joint can reach its limit with more speed than it
    /// can shed in one cycle, and then overshoots it.
    NextStep,
    /// Next step and dampers: also q̇⁺ ≤ k (q_max − q⁺) and q̇⁺ ≥ −k (q⁺ − q_min) with
    /// q̇⁺ = q̇ + q̈ dt, q⁺ = q + q̇⁺ dt, so a joint approaches its position limit no faster than
    /// exponentially with rate k [1/s] (at most k·q̇_max of braking is ever asked, spread over the
    /// approach instead of one cycle; a joint beyond a limit is driven back at speed k·excess); and
    /// k_v (−q̇_max − q̇) ≤ q̈ ≤ k_v (q̇_max − q̇), so the speed limit too is approached
    /// exponentially: with a torque-rate limit, a joint accelerating hard cannot otherwise shed
    /// its acceleration in the last cycle before its speed limit, and overshoots it.
    Damper {
        /// k [1/s]. Must be > 0.
        gain: f64,
        /// k_v [1/s] for every joint (> 0; +∞ leaves the speed limit to the next step alone), or
        /// `None` (automatic, per joint and cycle): the fastest exponential approach that the
        /// rate-limited torque can follow, k_v = √(j / (2 q̇_max)) with j = τ̇_max (M⁻¹)_ii
        /// (= Δτ_max (M⁻¹)_ii / dt) the joint's acceleration rate [rad/s³] (from rest at full
        /// speed, q̈ decays as k_v q̈ ≤ j); no damper where τ̇_max is infinite.
        speed_gain: Option<f64>,
    },
}

/// The metric of the posture objective q̈ − q̈_post*.
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(rename_all = "kebab-case")
)]
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum PostureMetric {
    /// ½‖q̈ − q̈_post*‖² (the crate's default).
    Joint,
    /// ½‖q̈ − q̈_post*‖²_M, the kinetic-energy metric (M the joint-space inertia): in strict mode
    /// the posture then acts in the dynamically consistent null space of the levels above, and
    /// with q̈_post* = 0 the arm's redundancy is resolved as the minimum of ‖q̈‖_M, the way a task
    /// wrench Jᵀ F resolves it (mode (a)). Light joints (the wrist) are then cheap to move, heavy
    /// ones dear.
    Inertia,
}

/// Level weights of the [`Resolution::Weighted`] mode. Each objective is ½‖residual‖² in its
/// own units (see the crate docs); the weighted QP minimises Σ weight · objective.
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(default, deny_unknown_fields)
)]
#[derive(Debug, Clone, PartialEq)]
pub struct Weights {
    /// Weight of the safety objective, multiplied by the activity r ∈ [0, 1] of the input.
    /// Default 100.
    pub safety: f64,
    /// Weight of the task objective (already shaped by the task weight matrix W_T). Default 1.
    pub task: f64,
    /// Weight of the posture objective (rad/s² residual). Must be > 0 (it makes the weighted QP
    /// strictly convex). Default 1e-3.
    pub posture: f64,
}

impl Default for Weights {
    fn default() -> Self {
        Self {
            safety: 100.0,
            task: 1.0,
            posture: 1e-3,
        }
    }
}

/// Tolerances of the strict resolution and of the fast paths.
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(default, deny_unknown_fields)
)]
#[derive(Debug, Clone, PartialEq)]
pub struct Tolerances {
    /// Nested torque-box margin ε, relative to the box half-width: priority level k sees the
    /// torque box shrunk by (4 − k)·ε·halfwidth on each finite side (level 1 by 3ε, the posture
    /// level and the weighted QP by 0), so that the optimum of a level is strictly inside the box
    /// of the level below it. The final torque always satisfies the exact box. Default 1e-6.
    pub box_margin: f64,
    /// Margin σ of the level-1 rows (joint limits, barrier), in the rows' normalised units (a row
    /// is divided by the 2-norm of its coefficients over the scaled torques, whose box is
    /// [−1, 1]). The hard level finds the minimal violation s* of the rows tightened by Lσ
    /// (L = 3 strict, 1 weighted); level k = 2..4 keeps them within s* + (k − 1)σ of the
    /// tightened rows and the weighted QP within s* + σ, so the final torque meets the exact rows
    /// within s* (exactly when s* = 0) while each level's optimum is strictly feasible for the
    /// level below. Default 1e-6.
    pub soft_margin: f64,
    /// Relative margin κ on a kept violation: where level 1 (or the one-sided safety level) could
    /// not meet a row and kept its minimal violation s* > 0, level k keeps it within
    /// s*·(1 + (k − 1)κ) + (k − 1)σ instead of s* + (k − 1)σ (weighted: k = 2). With κ = 0 an
    /// infeasible row pins the levels below to a sliver of width ~σ around the minimal-violation
    /// point, on which Clarabel often ends in `AlmostSolved`; a small κ gives them room, at the cost
    /// of a violation up to (1 + 3κ) s* instead of s*. Default 0.
    pub violation_margin: f64,
    /// Relative rank threshold of the closed-form hierarchy (singular values below
    /// `rank · ‖A‖_F` are treated as zero) and of the kept-optimum equality rows. Default 1e-10.
    pub rank: f64,
}

impl Default for Tolerances {
    fn default() -> Self {
        Self {
            box_margin: 1e-6,
            soft_margin: 1e-6,
            violation_margin: 0.0,
            rank: 1e-10,
        }
    }
}

/// Settings passed to every Clarabel solver (fixed at construction; see
/// [`crate::QpController::new`]). Presolve, Clarabel's own equilibration and structural-zero
/// dropping are always off (the crate scales each cycle's data itself), whatever these say.
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(default, deny_unknown_fields)
)]
#[derive(Debug, Clone, PartialEq)]
pub struct SolverSettings {
    /// Iteration limit of one solve. Default 50.
    pub max_iter: u32,
    /// Time limit of one solve, in seconds (Clarabel's `time_limit`). A strict cycle runs at most
    /// four solves. Default 250e-6 s; `inf` for none (written `"inf"` where the format has no
    /// infinity, as [`crate::serde_form::number`] writes it).
    #[cfg_attr(feature = "serde", serde(with = "crate::serde_form::number"))]
    pub time_limit: f64,
    /// Clarabel `tol_gap_abs`. Default 1e-8.
    pub tol_gap_abs: f64,
    /// Clarabel `tol_gap_rel`. Default 1e-8.
    pub tol_gap_rel: f64,
    /// Clarabel `tol_feas`. Default 1e-8.
    pub tol_feas: f64,
    /// Clarabel `tol_ktratio`. Default 1e-6.
    pub tol_ktratio: f64,
    /// Clarabel `static_regularization_constant`. Default 1e-10 (Clarabel's own default, 1e-8,
    /// stalls the kept-optimum equality rows of the strict levels at a primal residual of about
    /// 1e-8 and ends in `AlmostSolved`; the crate's data are normalised, so the smaller constant
    /// is safe).
    pub static_regularization: f64,
    /// Clarabel `iterative_refinement_enable`. Default false: without it a solve takes about
    /// 25 % less time on the recorded closed-loop QPs (solver-bench), every one of which still
    /// ends `Solved`, with torques within 1e-5 N·m of the refined solve's (solver-bench's
    /// accuracy check). On rare states a solve without refinement ends in `AlmostSolved` (about
    /// 1 in 1000 of the crate's stress states, mostly level 1, whose objective ignores the
    /// torques): any solve that ends neither `Solved` nor stopped by a time limit is then
    /// repeated once by a twin solver with refinement on, built alongside.
    pub iterative_refinement: bool,
    /// Accept `AlmostSolved` (reduced accuracy) as success. Default false: it counts as a solver
    /// failure and the cycle falls back.
    pub accept_almost_solved: bool,
}

impl Default for SolverSettings {
    fn default() -> Self {
        Self {
            max_iter: 50,
            time_limit: 250e-6,
            tol_gap_abs: 1e-8,
            tol_gap_rel: 1e-8,
            tol_feas: 1e-8,
            tol_ktratio: 1e-6,
            static_regularization: 1e-10,
            iterative_refinement: false,
            accept_almost_solved: false,
        }
    }
}

/// The solver of every level's QP: the primary solver of the cascade (both resolutions).
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(rename_all = "kebab-case")
)]
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum LevelSolverKind {
    /// The exact active-set method (`crate::active`, `crate::kkt`) after the level's
    /// [`Checkpoint`]s; Clarabel where the method does not settle within its step budget or does
    /// not apply (a level whose P is singular and that is not a minimal-violation level). The
    /// default.
    #[default]
    ActiveSet,
    /// Clarabel on every active level, with no checkpoint: the reference the active-set cascade
    /// is tested against (same QPs, same margins).
    Clarabel,
}

/// The named shortcuts of the cascade: each certifies a level's optimum (and, for some, the
/// optimum of every level below) without solving the level's QP. Each is exact: a candidate is
/// accepted only by a test against rows tighter than the level's own.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Checkpoint {
    /// A cheap point meets every level-1 row in the level's box (the closed-form torque, it or
    /// τ_prev or h clamped into the box, the closed form moved onto the rows it violates):
    /// s* = 0.
    HardCandidate = 0,
    /// The damped task level (weighted: the weighted QP) by the active-set method with every
    /// level-1 row and the one-sided safety row at their unrelaxed bounds: a KKT point certifies
    /// s* = s₂* = 0 and answers every level at once.
    Optimistic = 1,
    /// A point meets the one-sided safety row and every level-1 row relaxed by s*: s₂* = 0.
    SafetyCandidate = 2,
    /// The closed-form hierarchy from the optimum of the level above meets this level's rows: it
    /// is the optimum of this level and of every level below.
    ClosedForm = 3,
}

impl Checkpoint {
    /// Every checkpoint, in the order of [`Checkpoint::index`].
    pub const ALL: [Checkpoint; 4] = [
        Checkpoint::HardCandidate,
        Checkpoint::Optimistic,
        Checkpoint::SafetyCandidate,
        Checkpoint::ClosedForm,
    ];

    /// Index 0..4 of the checkpoint.
    pub fn index(self) -> usize {
        self as usize
    }

    /// A short name (`hard-candidate`, ...).
    pub fn name(self) -> &'static str {
        match self {
            Checkpoint::HardCandidate => "hard-candidate",
            Checkpoint::Optimistic => "optimistic",
            Checkpoint::SafetyCandidate => "safety-candidate",
            Checkpoint::ClosedForm => "closed-form",
        }
    }
}

/// A set of [`Checkpoint`]s (which ones the cascade may take).
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Checkpoints(u8);

impl Checkpoints {
    /// Every checkpoint.
    pub const ALL: Checkpoints = Checkpoints((1 << Checkpoint::ALL.len()) - 1);
    /// None.
    pub const NONE: Checkpoints = Checkpoints(0);

    /// Whether `c` is in the set.
    pub fn contains(self, c: Checkpoint) -> bool {
        self.0 & (1 << c.index()) != 0
    }

    /// The set without `c`.
    pub fn without(self, c: Checkpoint) -> Checkpoints {
        Checkpoints(self.0 & !(1 << c.index()))
    }
}

impl Default for Checkpoints {
    fn default() -> Self {
        Self::ALL
    }
}

/// All settings of a [`crate::QpController`].
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(default, deny_unknown_fields)
)]
#[derive(Debug, Clone, PartialEq)]
pub struct QpSettings {
    /// Strict or weighted resolution. Default [`Resolution::Strict`]. Can be changed between
    /// cycles with [`crate::QpController::set_resolution`] (both are built at construction).
    pub resolution: Resolution,
    /// The lowest level that is solved (levels below it are left out). Default
    /// [`Level::Posture`] (all levels). With a lower level left out the torque is no longer
    /// unique; this is meant for studies and for checking strictness ("solve the higher levels
    /// alone").
    pub lowest_level: Level,
    /// Weights of the weighted resolution.
    pub weights: Weights,
    /// What the safety level prescribes at x_O. Default [`SafetyAxes::Full`] (the robot controller
    /// of tact-control uses [`SafetyAxes::OneSided`]). Fixed at construction (the Clarabel
    /// problems are shaped by it).
    pub safety_axes: SafetyAxes,
    /// Damping ρ ≥ 0 of the strict task level: it minimises ½‖e‖²_{W_T} + ½ρ‖q̈ − q̈⁰‖²_M, where
    /// q̈⁰ is the closed-form hierarchy of the levels 2-4 without any inequality (M in kg·m², q̈ in
    /// rad/s²). When no inequality binds the result is exactly that hierarchy (q̈ = q̈⁰: the task
    /// met, the posture in what is left). When one binds, the task yields as little as it can
    /// while the arm's acceleration stays near q̈⁰: without damping a constraint that a nearly
    /// degenerate direction can satisfy for the task (an algorithmic singularity, e.g. a
    /// one-sided safety row met through the arm's null space) is met there at any cost, up to
    /// the torque limits. With ρ > 0 the strict task level is strictly convex and the posture
    /// level has nothing left (it acts through q̈⁰). Default 0 (pure lexicographic).
    pub task_damping: f64,
    /// Metric of the posture level. Default [`PostureMetric::Joint`] (the robot controller of
    /// tact-control uses [`PostureMetric::Inertia`]).
    pub posture_metric: PostureMetric,
    /// How the joint position limits enter level 1. Default [`JointLimitForm::NextStep`] (the
    /// robot controller of tact-control uses a damper).
    pub joint_limits: JointLimitForm,
    /// The safety level is inactive (no objective, no kept optimum) when the activity r is at or
    /// below this value. In strict mode r only switches the level (a lexicographic level has no
    /// weight); in weighted mode it also scales the safety weight. Default 1e-3.
    pub safety_activation: f64,
    /// Tolerances.
    pub tolerances: Tolerances,
    /// Clarabel settings.
    pub solver: SolverSettings,
    /// The primary solver of every level (both resolutions). Default
    /// [`LevelSolverKind::ActiveSet`]; [`LevelSolverKind::Clarabel`] solves every active level
    /// with Clarabel and takes no checkpoint.
    pub level_solver: LevelSolverKind,
    /// The checkpoints the active-set cascade may take (with [`LevelSolverKind::Clarabel`] none
    /// is taken). Default all; solver-bench measures each one's worth by leaving it out.
    pub checkpoints: Checkpoints,
    /// Scale [N·m] of a scaled torque variable whose torque box is unbounded on a side (with both
    /// sides finite the scale is the box half-width). Default 10 N·m.
    pub torque_scale: f64,
    /// Time budget of one cycle, as a fraction of the control period [`crate::QpProblem::dt`],
    /// counted from the start of [`crate::QpController::solve`] (or the instant given to
    /// [`crate::QpController::solve_from`]); `None`: no budget. Default 0.5 (500 µs at 1 kHz).
    ///
    /// The clock is read before every Clarabel solve and at every Clarabel iteration; when the
    /// budget is spent the cycle returns the optimum of the last level it finished (it meets
    /// level 1 and the exact torque and rate boxes), or the safe fallback torque when level 1
    /// itself did not finish, and counts a [`crate::DeadlineEvent`]. The stated bound: a cycle
    /// returns no later than the budget plus the longest stretch between two clock reads, which
    /// is either one Clarabel iteration (5-10 µs on these problems) or the work before the first
    /// solve (the preparation and the exact fast paths, a fast-path cycle's own time: its p99.9
    /// in solver-bench), plus the clamp onto the box; solver-bench's "Cycle budget" section
    /// measures the overshoot. Like Clarabel's own time limit this is a wall-clock limit: it is
    /// off while [`SolverSettings::time_limit`] is infinite (a simulation whose result must not
    /// depend on the machine's load turns every wall-clock limit off that way).
    pub budget: Option<f64>,
}

impl Default for QpSettings {
    fn default() -> Self {
        Self {
            resolution: Resolution::Strict,
            lowest_level: Level::Posture,
            weights: Weights::default(),
            safety_axes: SafetyAxes::Full,
            joint_limits: JointLimitForm::NextStep,
            posture_metric: PostureMetric::Joint,
            task_damping: 0.0,
            safety_activation: 1e-3,
            tolerances: Tolerances::default(),
            solver: SolverSettings::default(),
            level_solver: LevelSolverKind::ActiveSet,
            checkpoints: Checkpoints::ALL,
            torque_scale: 10.0,
            budget: Some(0.5),
        }
    }
}

impl QpSettings {
    /// Checks every setting against its documented range (at construction and in
    /// [`crate::QpController::set_weights`]); [`setting_range`] says each one's range.
    pub fn validate(&self) -> Result<(), BuildError> {
        let s = self;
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
        if let JointLimitForm::Damper { gain, speed_gain } = s.joint_limits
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
        if s.budget.is_some_and(|b| !pos(b)) {
            return Err(BuildError::BadSetting("budget"));
        }
        Ok(())
    }
}

/// The range of the setting [`QpSettings::validate`] names (`BuildError::BadSetting`).
pub fn setting_range(name: &str) -> &'static str {
    match name {
        "weights" => "safety and task finite and >= 0, posture finite and > 0",
        "safety_activation" | "tolerances.violation_margin" | "task_damping" => {
            "a finite number >= 0"
        }
        "tolerances.box_margin" => "a number in (0, 0.1]",
        "tolerances.rank" => "a number in [0, 1)",
        "joint_limits.gain" => "gain and speed_gain finite and > 0",
        "solver.time_limit" => "a number >= 0 (inf for none)",
        _ => "a finite number > 0",
    }
}

/// Fault-injection hooks for tests (set with [`crate::QpController::set_fault_injection`]).
/// While any is set, the fast paths are bypassed so that every level reaches Clarabel.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct FaultInjection {
    /// Every Clarabel solve is stopped by a termination callback at its first check (status
    /// `CallbackTerminated`), a genuine solver failure.
    pub force_solver_failure: bool,
    /// Every Clarabel solve gets a time limit of 0 s (status `MaxTime`), a genuine timeout.
    pub force_timeout: bool,
    /// The computed torque is replaced by NaN before the final finiteness check.
    pub force_nan_output: bool,
}

impl FaultInjection {
    /// True when any fault is injected.
    pub fn any(&self) -> bool {
        self.force_solver_failure || self.force_timeout || self.force_nan_output
    }
}
