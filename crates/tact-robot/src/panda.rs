//! The Franka Emika Panda of `models/panda.urdf` (written from Franka's published kinematics and limits and
//! MuJoCo Menagerie's dynamic model, both Apache-2.0; the URDF's header cites each), with what URDF cannot
//! carry: its rotor inertias and its torque-rate limit.
use crate::description::RobotDescription;
use crate::error::ModelError;
use crate::model::RobotModel;
use crate::urdf::ModelOptions;

/// The text of `models/panda.urdf`, embedded at build time.
pub const URDF: &str = include_str!("../../../models/panda.urdf");

/// Rotor inertia reflected to each joint [kg·m²]: MuJoCo Menagerie's `armature="0.1"` on every joint of
/// `franka_emika_panda` (Franka publishes none for the Panda).
pub const ARMATURE: [f64; 7] = [0.1; 7];

/// The flange (Franka's frame F, 0.107 m along link 7's z).
pub const TOOL_LINK: &str = "panda_flange";

/// The torque-rate limit of every joint [N·m/s]: libfranka's `kMaxTorqueRate` (the FCI documentation's
/// τ̇_max), which the robot's controller checks on every commanded torque.
pub const TORQUE_RATE_LIMIT: f64 = 1000.0;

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

/// The model options of the Panda: its armature and standard gravity.
pub fn options() -> ModelOptions {
    RobotDescription::panda().options()
}

/// The Panda model with its armature, from the embedded URDF ([`RobotDescription::panda`]).
pub fn model() -> Result<RobotModel, ModelError> {
    RobotDescription::panda().model()
}
