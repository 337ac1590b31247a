//! Errors of building a controller.

/// Why a controller could not be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ControlError {
    /// The robot controllers need a skill learned on 3-D positions.
    #[error("the skill has {found}-D positions; a robot controller needs 3-D ones")]
    SkillDimension { found: usize },
    /// The tool link is not in the robot model.
    #[error("the robot has no link named '{name}' (ControllerParams::tool_link)")]
    UnknownLink { name: String },
    /// A parameter out of its range.
    #[error("ControllerParams::{name} = {value} is out of range")]
    Parameter { name: &'static str, value: f64 },
    /// The QP controller could not be built.
    #[error("mode (b): {0}")]
    Qp(String),
    /// The risk monitor's settings were refused.
    #[error("risk settings: {0}")]
    Risk(String),
}
