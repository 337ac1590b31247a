//! tact: a toolkit for safe physical human-robot interaction.
//!
//! A robot learns a skill from a few demonstrations and, from how they vary, a stiffness per phase of
//! the movement ([`skill`]); it turns the user's head, distance and gaze into a collision risk
//! ([`risk`]); and its controllers ([`control`]: mode (a), the paper's force superposition; mode (b),
//! prioritised QPs over joint torques through [`qp`]) bend the movement away and slow it down only where
//! the task allows. [`robot`] is the rigid-body model (kinematics, RNEA, CRBA, forward dynamics,
//! collision geometry, the shipped robots' descriptions); [`sim`] the closed loop in MuJoCo; [`study`]
//! comparison studies, campaigns and their reports.
//!
//! The layers, each crate using only those above it: `tact-robot` → `tact-skill`, `tact-risk` →
//! `tact-qp` → `tact-control` → `tact-sim` (MuJoCo) → `tact-study`. A controller in a user's own loop
//! needs nothing below `tact-control`: no simulator.
//!
//! ```
//! use std::sync::Arc;
//! use tact::control::{Controller, ControllerParams, CycleInput, RobotDescription, Superposition};
//! use tact::skill::{LearnParams, Task, learn, synthetic};
//!
//! // A robot, with every per-robot value (m_T, f_max, tool link, torque-rate limit) from its description.
//! let panda = RobotDescription::panda();
//! let model = Arc::new(panda.model()?);
//! // A skill from demonstrations (synthetic here; `tact::skill::demos_io` reads files).
//! let demos = synthetic::generate(Task::Tray, 7, 1)?;
//! let skill = Arc::new(learn(&demos, &LearnParams::with_states(6))?);
//! // Mode (a), stepped once at the ready pose: the torques go into the caller's buffer.
//! let mut controller = Superposition::new(model, skill, ControllerParams::for_robot(&panda))?;
//! let mut tau = [0.0; 7];
//! let input = CycleInput { time: 0.0, q: &tact::robot::panda::READY, qd: &[0.0; 7], head: None };
//! controller.step(&input, &mut tau);
//! assert!(tau.iter().all(|t| t.is_finite()));
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! `examples/quickstart.rs` runs both modes through a whole movement in a loop of its own, and the book
//! (`docs/`, `mdbook build docs`) has a tutorial per use.
pub use tact_control as control;
pub use tact_franka as franka;
pub use tact_qp as qp;
pub use tact_render as render;
pub use tact_risk as risk;
pub use tact_robot as robot;
pub use tact_sim as sim;
pub use tact_skill as skill;
pub use tact_study as study;
