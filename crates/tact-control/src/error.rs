//! Errors of building a controller.

/// Why a controller could not be built.
///
/// A variant that wraps another crate's error names the step that refused; the wrapped error is its
/// [`std::error::Error::source`] and says what was expected (print the chain, e.g. with anyhow's `{:#}`).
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
    /// Mode (b)'s QP controller refused its problem or settings.
    #[error("mode (b): the QP controller refused its problem or settings")]
    Qp(#[from] tact_qp::BuildError),
    /// A parameter set given as a tree ([`crate::schema`]) was refused: the field's path and what was
    /// expected.
    #[error("parameter {0}")]
    Params(#[from] crate::schema::ParamError),
    /// The risk monitor's settings were refused.
    #[error("the risk monitor refused its settings (ControllerParams::monitor)")]
    Risk(#[from] tact_risk::SettingsError),
}
