//! The Franka Emika Panda in simulation: its description ([`tact_robot::panda`]: the URDF, the armature,
//! the flange, the torque-rate limit, the ready pose) and what only the simulation adds, its joint damping.
pub use tact_robot::panda::{ARMATURE, READY, TOOL_LINK, TORQUE_RATE_LIMIT, URDF};

use crate::robot::SimError;

/// Viscous joint damping in simulation [N·m·s/rad]: Menagerie's `damping="1"` on every joint. Unmodelled
/// by the controllers, as the WAM's is.
pub const JOINT_DAMPING: [f64; 7] = [1.0; 7];

/// Dry joint friction in simulation [N·m]: none (Menagerie and franka_description give none).
pub const JOINT_FRICTION: [f64; 7] = [0.0; 7];

/// The Panda's tact-robot model with its armature.
pub fn model() -> Result<tact_robot::RobotModel, SimError> {
    crate::RobotSpec::panda().load()
}
