//! The Franka Emika Panda of `models/panda.urdf` (written from Franka's published kinematics and limits and
//! MuJoCo Menagerie's dynamic model, both Apache-2.0; the URDF's header cites each), with what URDF cannot
//! carry: its rotor inertias, its torque-rate limit and its joint damping in simulation.
use std::path::PathBuf;

use crate::robot::SimError;

/// Rotor inertia reflected to each joint [kg·m²]: MuJoCo Menagerie's `armature="0.1"` on every joint of
/// `franka_emika_panda` (Franka publishes none for the Panda).
pub const ARMATURE: [f64; 7] = [0.1; 7];

/// The flange (Franka's frame F, 0.107 m along link 7's z).
pub const TOOL_LINK: &str = "panda_flange";

/// The torque-rate limit of every joint [N·m/s]: libfranka's `kMaxTorqueRate` (the FCI documentation's
/// τ̇_max), which the robot's controller checks on every commanded torque.
pub const TORQUE_RATE_LIMIT: f64 = 1000.0;

/// Viscous joint damping in simulation [N·m·s/rad]: Menagerie's `damping="1"` on every joint. Unmodelled
/// by the controllers, as the WAM's is.
pub const JOINT_DAMPING: [f64; 7] = [1.0; 7];

/// Dry joint friction in simulation [N·m]: none (Menagerie and franka_description give none).
pub const JOINT_FRICTION: [f64; 7] = [0.0; 7];

/// Franka's "ready" pose (libfranka's examples, Menagerie's keyframe up to J2 and J4): elbow up, the
/// flange pointing down \[rad\].
pub const READY: [f64; 7] = [
    0.0,
    -std::f64::consts::FRAC_PI_4,
    0.0,
    -3.0 * std::f64::consts::FRAC_PI_4,
    0.0,
    std::f64::consts::FRAC_PI_2,
    std::f64::consts::FRAC_PI_4,
];

/// The path of `models/panda.urdf` in this source tree (tact-robot and MuJoCo read the same file).
pub fn urdf_path() -> PathBuf {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../models/panda.urdf");
    path.canonicalize().unwrap_or(path)
}

/// The Panda's tact-robot model with its armature.
pub fn model() -> Result<tact_robot::RobotModel, SimError> {
    crate::RobotSpec::panda().load()
}
