//! Control mode (b): prioritised quadratic programs over joint torques, answered by exact fast paths
//! with Clarabel behind them (docs/method.md §4).
//!
//! # Use
//! ```
//! use tact_qp::{CycleInput, QpController, QpProblem, QpSettings, Outcome};
//! let mut problem = QpProblem::new(7, 6);        // the constants: built once, kept by the controller
//! problem.dt = 1e-3;                             // control period \[s\] (1 kHz)
//! for i in 0..7 {
//!     problem.tau_min[i] = -20.0;
//!     problem.tau_max[i] = 20.0;
//!     problem.tau_rate_max[i] = 1000.0;          // N·m/s: 1 N·m per 1 ms cycle
//! }
//! let mut ctrl = QpController::new(problem, QpSettings::default()).unwrap(); // solvers built once
//! let mut input = CycleInput::new(7, 6);         // per-cycle buffers, allocated once
//! // every cycle: write M, h, q, q̇, τ_prev, task, safety, barrier state, rest posture, fallback ...
//! let tau = ctrl.solve(&input).clone();
//! assert_eq!(ctrl.telemetry().outcome, Outcome::Optimal);
//! assert!(tau.iter().all(|t| t.abs() <= 1.0));
//! ```
//!
//! # Problem and cycle input
//! As tact-robot splits its immutable `RobotModel` from the per-cycle `RobotData`, a
//! [`QpProblem`] holds what is fixed for a controller's lifetime: the dimensions, the control
//! period dt, the torque, position and speed limits, the torque-rate limit, the barrier's d_min,
//! k0, k1 and the posture gains; it is checked once by [`QpController::new`]
//! ([`BuildError::BadProblem`] names a bad field) and kept. A [`CycleInput`] holds only what
//! changes each cycle. The torque-rate limit is a rate per second, τ̇_max [N·m/s]: each cycle
//! allows Δτ_max = τ̇_max·dt, so a limit means the same at every control period (at 1 kHz,
//! 0.05 of the effort per cycle is τ̇_max = 50 × the effort per second).
//!
//! With the feature `serde`, [`QpProblem`], [`CycleInput`] and their parts are `Serialize` and
//! `Deserialize`, field by field, matrices as rows and ±∞ as `"inf"` / `"-inf"` (the module
//! `serde_form` documents the form), so that a cycle can be recorded and solved again.
//!
//! # Formulation
//! Decision variable τ (n); q̈ = M⁻¹(τ − h) with M = L Lᵀ factored once per cycle. Clarabel works
//! on scaled torques τ = c + w∘u (c, w: centre and half-width of the box, so the box is u ∈ [−1, 1];
//! a side without bound uses [`QpSettings::torque_scale`]); every inequality row is divided by its
//! 2-norm; P and q are divided by P's largest diagonal. Clarabel's own equilibration is off (it is
//! computed once at set-up and would be stale), so is presolve (data updates need it off).
//!
//! * **Level 1 (hard).** Torque box ∩ rate box [max(τ_min, τ_prev − Δτ), min(τ_max, τ_prev + Δτ)]
//!   with Δτ = τ̇_max·dt is always hard (if they do not meet, τ_prev lying outside the torque box
//!   by more than Δτ, the torque box wins; telemetry `rate_limit_relaxed`). Joint limits on the next step,
//!   q̇⁺ = q̇ + q̈ dt, q⁺ = q + q̇⁺ dt, give per joint a q̈ interval, narrowed by velocity dampers
//!   with [`JointLimitForm::Damper`] (q̇⁺ ≤ k(q_max − q⁺), and the speed limit approached as
//!   q̈ ≤ k_v(q̇_max − q̇) with k_v automatic from the rate limit τ̇_max and (M⁻¹)_ii); the barrier
//!   h = d − d_min, ḣ = nᵀ(J_O q̇ − ẋ_U), ḧ ≈ nᵀ(J_O q̈ + J̇_O q̇) (the rate of the normal n and
//!   the head's acceleration are neglected) gives ḧ + k1 ḣ + k0 h ≥ 0. These rows (rows the box
//!   makes redundant are dropped) get one slack per joint and one per barrier row (x_O's and each
//!   further [`BarrierPoint`]'s, [`QpProblem::with_barrier_points`]); level 1
//!   minimises Σ(½s² + s) under the hard box (always feasible; should Clarabel fail on it, it is
//!   retried once with the slacks scaled by the largest violation) and the minimal violation s*
//!   is kept below.
//! * **Level 2 (safety).** [`SafetyAxes::Full`]: ½‖J_O q̈ + J̇_O q̇ − a_O*‖²;
//!   [`SafetyAxes::Normal`]: its component along â; [`SafetyAxes::OneSided`]: the row
//!   âᵀ(J_O q̈ + J̇_O q̇) ≥ âᵀa_O*, whose minimal violation s₂* (½s₂² + s₂ with one slack) is kept
//!   as an inequality below (s₂* + (k − 2)σ at level k). Inactive when r ≤
//!   [`QpSettings::safety_activation`].
//! * **Level 3 (task).** ½‖Lᵀ(J_T q̈ + J̇_T q̇ − ẍ_T*)‖², W_T = L Lᵀ; with
//!   [`QpSettings::task_damping`] ρ > 0 plus ½ρ‖q̈ − q̈⁰‖²_M, q̈⁰ the closed-form hierarchy of levels
//!   2-4 without inequalities (exact when nothing binds; strictly convex, so the posture acts
//!   through q̈⁰ and level 4 has nothing left).
//! * **Level 4 (posture).** ½‖q̈ − (K_post(q_rest − q) − D_post q̇)‖², in the metric I or M
//!   ([`PostureMetric`]): strictly convex, so the strict result is unique.
//!
//! **Strict**: level k is solved with the optimum of the levels above kept: their residuals stay
//! equal (ZeroCone rows on an orthonormal basis of the row space of the levels above, so the kept
//! rows are independent), the level-1 rows stay within s*(1 + (k − 1)κ) + (k − 1)σ of the rows
//! tightened by 3σ ([`Tolerances::violation_margin`] κ, default 0), a one-sided safety row within
//! s₂* + (k − 2)σ, and level k sees the torque box shrunk by (4 − k)ε of its half-width
//! ([`Tolerances`]); so each level's optimum is strictly feasible for the next, the final torque
//! meets the exact box and the exact level-1 rows within s*. **Weighted**: level 1, then one QP
//! minimising w_s·r·safety + w_t·task + w_p·posture ([`Weights`]; one-sided: w_s·r·½s₂² with a
//! slack) under the same rows.
//!
//! # The cascade: checkpoints, then the primary solver
//! Both resolutions run as one loop over their levels (strict: 1-4; weighted: 1 and the weighted
//! QP): a level is answered by the first of its [`Checkpoint`]s that certifies it, else its QP is
//! solved by the primary solver, [`QpSettings::level_solver`] ([`LevelSolverKind::ActiveSet`], the
//! default: the exact active-set method, with Clarabel where it does not settle; or
//! [`LevelSolverKind::Clarabel`] on every level, taking no checkpoint), and its optimum is kept
//! for the levels below. The checkpoints and the active-set method, all exact:
//!
//! * **Closed forms.** The strict closed-form hierarchy (null-space projections through small
//!   Jacobi SVDs started from the last cycle's V, or for the task rows a Householder QR where it
//!   proves full row rank above the rank threshold; with a one-sided safety row: without it, and
//!   if that violates it, with it on top as an equality, or one rank-one step of the damped task
//!   level) or the weighted closed form
//!   (Cholesky; one-sided: the piece of the piecewise-quadratic objective that is consistent) is
//!   computed first; if it satisfies every inequality of a level (tighter than the level's own),
//!   it is that level's optimum and Clarabel is skipped for it and the levels below; after a
//!   Clarabel level the cascade restarts from its optimum.
//! * **Minimal violations.** Level 1 is answered when any point (closed-form torque, it clamped or
//!   projected, τ_prev or h clamped) meets every row: s* = 0 ([`Checkpoint::HardCandidate`]); the
//!   one-sided level 2 likewise ([`Checkpoint::SafetyCandidate`]: the level-1 point, moved onto
//!   the row, the closed form projected). Else the active-set method solves the level: its KKT
//!   conditions on the working set that an active-set solve with a small proximal term finds
//!   certify s* (the vertex certificate, every condition to 1e-9); s₂* likewise. After a Clarabel solve of level 1 its point is polished
//!   to the exact KKT point of its working set where that certifies, so s* is the same to
//!   round-off whichever way it was found.
//! * **Active set.** A strictly convex level (P positive definite: the damped task level, the
//!   posture level, the weighted QP) is first solved as the equality-constrained QP of the rows
//!   that were active at its last optimum, with at most three working-set changes per variable
//!   (3·nv: 21 on a 7-joint level, 24 on the weighted QP with its safety slack; a vertex from an
//!   empty start takes nv), once more from the equality rows alone when the last optimum's rows
//!   do not lead there (add the most violated row, drop the most negative multiplier, a violated
//!   row that depends on the working rows taking the place of the one a dual ratio test picks);
//!   the result is accepted only when the KKT conditions of the whole QP hold (every working row
//!   met, multipliers ≥ 0, every other row met, to 1e-9), which makes it the unique optimum. Else
//!   Clarabel, whose active rows are the next guess.
//! * **Optimistic hierarchy.** With the task damped and nothing but inequalities kept above it,
//!   when no candidate shows s* = 0 (or s₂* = 0), the task level (weighted: the weighted QP) is
//!   solved by the active-set method with every level-1 row at level 1's own bound and the one-sided
//!   row unrelaxed: a KKT point certifies s* = s₂* = 0, and the level is then solved on its own
//!   rows from that working set ([`Checkpoint::Optimistic`]).
//!
//! Each checkpoint is justified by a number solver-bench prints (section "Checkpoints": its hit
//! rate on the recordings and the cycle's time with it left out).
//!
//! Clarabel is the fallback behind every fast path: it answers a level only where none proves the
//! optimum. Tested against plain Clarabel solves of the same QPs (`tests/qp.rs`, and
//! `tests/agreement.rs`: `fast_paths_agree_with_clarabel_level_by_level` compares every level's
//! objective, s* and s₂*, and the torque where the optimum is unique, with Clarabel's at 1e-12 on
//! 3000 seeded random and closed-loop cycles in each of four configurations, within the fast
//! paths' 1e-9 KKT tolerance carried to the objective, and level 1 with Clarabel at the
//! controller's own settings).
//!
//! # Infinite bounds
//! Clarabel 0.11 with presolve off caps +∞ in `b` at its global infinity (1e20) at set-up only,
//! and `update_b` copies values verbatim: an ∞ sent through `update_b` ends in `NumericalError`,
//! and a 1e20 row at set-up made a small QP end in `InsufficientProgress` (both measured). So no
//! infinite or large number is ever sent: an absent bound becomes the vacuous row 0·u ≤ 1 (its
//! stored entries are explicit zeros, the pattern is fixed).
//!
//! # Allocation and timing
//! Every buffer and the five Clarabel solvers (levels 1-4 and the weighted QP, dense blocks stored
//! with every entry) are allocated in [`QpController::new`]. A cycle allocates nothing in this
//! crate's code; Clarabel allocates **one block of 404 bytes per `solve()`** (its timer map),
//! measured by `tests/alloc.rs` (each solver solves its placeholder problem once at construction:
//! a solver's first solve allocates one map more). Clarabel 0.11 adds its "setup" and never-reset
//! "post-process" timers into `solve_time` and the `time_limit` check; the crate resets both
//! before each solve.
//!
//! # Deadline
//! A cycle has a time budget ([`QpSettings::budget`], half the control period by default, counted
//! from [`QpController::solve`] or the instant given to [`QpController::solve_from`]). The clock
//! is read before every Clarabel solve and, through Clarabel's termination callback (boxed once at
//! construction; arming it per cycle stores two atomics), at every interior-point iteration. When
//! the budget is spent the cycle returns the optimum of the last level it finished, which meets
//! level 1 and the exact torque and rate boxes ([`Outcome::Deadline`]), or, when level 1 itself
//! did not finish, the safe torque below ([`FallbackKind::Deadline`]); either way
//! [`Telemetry::deadline`] says where ([`DeadlineCause`]) and [`Telemetry::deadline_events`]
//! counts it by cause. The deadline path allocates nothing. The budget is off while
//! [`SolverSettings::time_limit`] is infinite (the simulator's setting: results independent of
//! the machine's load).
//!
//! # Fallback
//! Any Clarabel status other than `Solved` (`AlmostSolved` too unless
//! [`SolverSettings::accept_almost_solved`]), a non-finite input, an invalid input or a
//! non-finite solution gives the safe torque: per joint the first finite of (τ_fallback, τ_prev,
//! h, 0), saturated to the torque box and then rate-limited around τ_prev where the rate box
//! meets the torque box. It is counted by [`FallbackKind`] in [`Telemetry::fallbacks`].
#![warn(missing_docs)]
// Dense kernels index several arrays by the same loop variable; `!(a <= b)` is used on purpose
// so that a NaN fails the test.
#![allow(clippy::needless_range_loop, clippy::neg_cmp_op_on_partial_ord)]

mod active;
mod controller;
mod deadline;
mod dense;
mod export;
/// Small allocation-free dense kernels (in-place Cholesky factorisation and solve) that the
/// crate uses itself, exported for callers that build a cycle's input without allocating.
pub mod linalg {
    pub use crate::dense::{cholesky, cholesky_solve};
}
mod input;
mod kkt;
mod problem;
mod qp;
#[cfg(feature = "serde")]
pub mod serde_form;
mod settings;
mod telemetry;

pub use controller::QpController;
pub use export::{ClarabelProblem, Cone, Csc, ExportedQp, TorqueScaling};
pub use input::{BarrierInput, BarrierPoint, CycleInput, PostureInput, SafetyInput, TaskInput};
pub use problem::{BarrierParams, MAX_BARRIER_POINTS, PostureGains, QpProblem};
pub use qp::BuildError;
pub use settings::{
    Checkpoint, Checkpoints, FaultInjection, JointLimitForm, Level, LevelSolverKind, PostureMetric,
    QpSettings, Resolution, SafetyAxes, SolverSettings, Tolerances, Weights, setting_range,
};
pub use telemetry::{
    CheckpointCounts, DeadlineCause, DeadlineCounts, DeadlineEvent, FallbackCounts, FallbackKind,
    LevelStatus, LevelTelemetry, Outcome, SolverStatus, Telemetry,
};
