//! The 7-DOF Barrett WAM of `models/wam7.urdf` (written from the parameter reference), with its rotor
//! inertias, which URDF cannot carry.
use crate::description::RobotDescription;
use crate::error::ModelError;
use crate::model::RobotModel;
use crate::urdf::ModelOptions;

/// The text of `models/wam7.urdf`, embedded at build time.
pub const URDF: &str = include_str!("../../../models/wam7.urdf");

/// Rotor inertia reflected to joints J1…J7 [kg·m²]: j2mpᵀ·diag(J_rotor)·j2mp, section 3 of the reference.
pub const ARMATURE: [f64; 7] = [0.1639, 0.1483, 0.0526, 0.0301, 0.00277, 0.00277, 0.000301];

/// libbarrett's home pose (folded, J2 and J4 on their stops) \[rad\].
pub const HOME: [f64; 7] = [0.0, -2.0, 0.0, 3.13, 0.0, 0.0, 0.0];

/// Name of the tool link (the tool plate, DH frame 7).
pub const TOOL_LINK: &str = "wam_tool";

/// The model options of the WAM: its armature and standard gravity.
pub fn options() -> ModelOptions {
    RobotDescription::wam().options()
}

/// The WAM model with its armature, from the embedded URDF ([`RobotDescription::wam`]).
pub fn model() -> Result<RobotModel, ModelError> {
    RobotDescription::wam().model()
}
