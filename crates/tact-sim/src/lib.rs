//! Closed-loop validation in MuJoCo (SPEC.md section 5): the simulated robot, built from the same
//! `models/wam7.urdf` that the project's own dynamics read.
//!
//! MuJoCo's native library comes from PyPI's `mujoco` wheel (`scripts/fetch-mujoco`), at exactly the
//! version that mujoco-rs binds.
pub mod hold;
pub mod robot;
pub mod scene;

pub use hold::{HoldReport, hold_pose};
pub use mujoco_rs;
pub use robot::{SimError, load_robot, load_wam};
