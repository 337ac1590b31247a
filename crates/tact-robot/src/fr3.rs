//! The Franka Research 3 of `models/fr3.urdf` (written from Franka's franka_description kinematics, MuJoCo
//! Menagerie's inertias and Franka's documented limits, all Apache-2.0 or published; the URDF's header cites
//! each), with what URDF cannot carry: its rotor inertias and its torque-rate limit.
use crate::description::RobotDescription;
use crate::error::ModelError;
use crate::model::RobotModel;

/// The text of `models/fr3.urdf`, embedded at build time.
pub const URDF: &str = include_str!("../../../models/fr3.urdf");

/// Rotor inertia reflected to each joint [kg·m²]: MuJoCo Menagerie's `franka_fr3` (`armature="0.195"` on
/// J1-J4, `0.074` on J5-J7).
pub const ARMATURE: [f64; 7] = [0.195, 0.195, 0.195, 0.195, 0.074, 0.074, 0.074];

/// The flange (Franka's frame F, 0.107 m along link 7's z).
pub const TOOL_LINK: &str = "fr3_flange";

/// The torque-rate limit of every joint [N·m/s]: τ̇_max of Franka's "Limits for Franka Research 3"
/// (libfranka's `kMaxTorqueRate`), which the robot checks on every commanded torque.
pub const TORQUE_RATE_LIMIT: f64 = 1000.0;

/// Franka's "ready" pose, the same as the Panda's ([`crate::panda::READY`]), within the FR3's joint
/// ranges \[rad\].
pub const READY: [f64; 7] = crate::panda::READY;

/// The FR3 model with its armature, from the embedded URDF ([`RobotDescription::fr3`]).
pub fn model() -> Result<RobotModel, ModelError> {
    RobotDescription::fr3().model()
}
