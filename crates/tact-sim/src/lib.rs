//! Closed-loop validation in MuJoCo (docs/method.md §6): the simulated robot, built from the same URDF that
//! the project's own dynamics read (`models/wam7.urdf` by default; any serial robot with primitive collision
//! shapes through [`RobotSpec`] and [`TaskSetup::synthetic_for`]), its scene, the scenarios, the closed loop
//! at its control rate (1 kHz by default; MuJoCo steps once per control cycle) and the metrics of a run.
//!
//! | module | concept |
//! | --- | --- |
//! | [`robot`] | the URDF in MuJoCo, armature added; [`RobotSpec`]: which robot, its tool link |
//! | [`panda`] | the Franka Emika Panda's constants beyond its URDF |
//! | [`scene`] | table, task object, the user's head (mocap), torque motors |
//! | [`mocap`] | head poses at 30 Hz with latency, jitter, dropouts and a scenario's faults |
//! | [`scenario`] | scenario files ([`scenario::ScenarioSpec`]) and the presets `none`, `intrude`, `walk-through`, `push`, `tracking-dropout` |
//! | [`setup`] | a task placed on a robot: the skill, the IK start, the scene, the control rate |
//! | [`run`] | the closed loop |
//! | [`metrics`] | `metrics.json` |
//! | [`nearest`] | the deviation's nearest-point query on the undisturbed path |
//! | [`quality`] | task quality: the Mahalanobis deviation, the tasks' success criteria |
//! | [`hold`] | gravity compensation alone, the first check |
//!
//! MuJoCo's native library comes from PyPI's `mujoco` wheel (`scripts/fetch-mujoco`), at exactly the
//! version that mujoco-rs binds.
pub mod agreement;
pub mod controllers;
pub mod hold;
pub mod metrics;
pub mod mocap;
pub mod nearest;
pub mod panda;
pub mod quality;
pub mod robot;
pub mod run;
pub mod scenario;
pub mod scene;
pub mod setup;

pub use hold::{HoldReport, hold_pose};
pub use mujoco_rs;
pub use robot::{RobotSpec, SimError, load_robot, load_wam};
pub use run::TaskSetup;
