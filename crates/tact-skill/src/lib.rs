//! Learning the task constraints from demonstrations (docs/method.md §1; Calinon, Sardellitti and Caldwell,
//! IROS 2010, section II.A).
//!
//! From M demonstrations of an end-effector path, learn K attractors μ_i^x, their residual covariances Σ_i^x
//! and stiffness matrices K_i^P, and reproduce the movement with the mixture of PD systems of eq. (1),
//! x̂̈ = Σ_i h_i(t)[K_i^P(μ_i^x − x) − κ^V ẋ].
//!
//! | module | concept |
//! | --- | --- |
//! | [`phase`] | the canonical system s and the phase time t = −ln(s)/α, training and reproduction clocks |
//! | [`basis`] | the K time Gaussians and the weights h_i(t) |
//! | [`derivatives`] | ẋ and ẍ as numpy's `gradient` |
//! | [`demonstration`] | one demonstration |
//! | [`params`] | κ^P, κ^V, κ_min, κ_max, α, ρ, the normalisation of eq. (3) |
//! | [`mod@learn`] | batch learning: Y, μ^x = H^†Y, eq. (3), eq. (4), orientation per state |
//! | [`incremental`] | demonstrations one at a time |
//! | [`model`] | [`SkillModel`], Σ̂(t), K̂(t), JSON |
//! | [`reproduce`] | eq. (1) in the control loop (no allocation), kinematic and stochastic reproduction |
//! | [`demos_io`] | demonstrations and trajectories as CSV |
//! | [`synthetic`] | the synthetic tray, ironing and 2-D Fig. 1 demonstrations (how they are made is documented there) |
//!
//! The demonstrations that [`synthetic`] generates are **synthetic**: no recordings of the paper's
//! demonstrations exist. They are smooth minimum-jerk paths with smooth, seeded per-demonstration perturbations
//! whose size has the structure the paper describes (tray: several cm in transport, about 1 mm at the end; iron:
//! 1.5 to 2.5 cm in the table plane, 0.3 mm vertically); [`synthetic`] gives every number.

// Index loops over the D ≤ 3 coordinates and the K states mirror the equations; iterator chains would not.
#![allow(clippy::needless_range_loop)]

pub mod basis;
pub mod demonstration;
pub mod demos_io;
pub mod derivatives;
pub mod error;
pub mod incremental;
pub mod learn;
pub mod model;
pub mod params;
pub mod phase;
pub mod reproduce;
pub mod synthetic;
pub mod uniform;

pub use basis::TimeBasis;
pub use demonstration::Demonstration;
pub use error::{BufferLengthError, Origin, SkillError};
pub use incremental::IncrementalLearner;
pub use learn::learn;
pub use model::{ModelParts, SkillModel};
pub use params::{CovarianceNormalisation, LearnParams, RegScale};
pub use phase::PhaseClock;
pub use reproduce::{Blend, ReproduceOptions, Trajectory};
pub use synthetic::Task;
