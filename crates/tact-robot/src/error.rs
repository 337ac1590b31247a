//! Errors of model loading.
use std::fmt;
use std::path::PathBuf;

/// Why a URDF could not become a [`crate::RobotModel`].
///
/// Every error names the file (or `<string>`), the element (`link 'x'`, `joint 'y'`) and, where the
/// element can be found in the text, its line.
#[derive(Debug, Clone, PartialEq)]
pub struct ModelError {
    /// The file that was read, or `None` for a URDF given as a string.
    pub file: Option<PathBuf>,
    /// The element at fault, e.g. `joint 'wam_joint3'`.
    pub element: String,
    /// The 1-based line of that element, where it could be located.
    pub line: Option<usize>,
    /// What is wrong, and what was expected.
    pub kind: ModelErrorKind,
}

/// The kinds of [`ModelError`].
#[derive(Debug, Clone, PartialEq)]
pub enum ModelErrorKind {
    /// The file could not be read.
    Io(String),
    /// The XML is not a URDF that urdf-rs can parse.
    Parse(String),
    /// A joint names a parent or child link that does not exist.
    MissingLink { link: String },
    /// A link is the child of two joints, or the joints form a cycle.
    KinematicLoop { detail: String },
    /// There is no root link, or more than one.
    Root { detail: String },
    /// A joint type the serial-chain model does not support (floating, planar, spherical).
    UnsupportedJoint { joint_type: String },
    /// A number is NaN or infinite where a finite one is required.
    NotFinite { field: String },
    /// A length, mass or inertia beyond ±[`crate::urdf::LARGEST`], where the dynamics' products
    /// overflow.
    TooLarge { field: String, value: f64 },
    /// A mass is negative, or an inertia tensor is not symmetric positive definite.
    BadInertia { detail: String },
    /// A joint axis of zero length.
    BadAxis,
    /// A limit with lower > upper, or a negative velocity or effort limit.
    BadLimit { detail: String },
    /// A geometry the collision model cannot represent.
    UnsupportedGeometry { detail: String },
    /// A name that the caller asked for is not in the model.
    UnknownName { name: String },
    /// An option does not fit the model (for example an armature vector of the wrong length).
    BadOption { detail: String },
}

impl fmt::Display for ModelErrorKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Io(e) => write!(f, "cannot read the file: {e}"),
            Self::Parse(e) => write!(f, "not a valid URDF: {e}"),
            Self::MissingLink { link } => {
                write!(f, "refers to link '{link}', which is not defined")
            }
            Self::KinematicLoop { detail } => write!(f, "kinematic loop: {detail}"),
            Self::Root { detail } => write!(f, "{detail}"),
            Self::UnsupportedJoint { joint_type } => write!(
                f,
                "joint type '{joint_type}' is not supported; expected revolute, continuous, prismatic or fixed"
            ),
            Self::NotFinite { field } => write!(f, "{field} is not a finite number"),
            Self::TooLarge { field, value } => write!(
                f,
                "{field} is {value:e}, beyond ±{:e}, the largest length, mass or inertia a model takes",
                crate::urdf::LARGEST
            ),
            Self::BadInertia { detail } => write!(f, "{detail}"),
            Self::BadAxis => write!(f, "the joint axis has zero length"),
            Self::BadLimit { detail } => write!(f, "{detail}"),
            Self::UnsupportedGeometry { detail } => write!(f, "{detail}"),
            Self::UnknownName { name } => write!(f, "no element named '{name}'"),
            Self::BadOption { detail } => write!(f, "{detail}"),
        }
    }
}

impl fmt::Display for ModelError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match &self.file {
            Some(p) => write!(f, "{}", p.display())?,
            None => write!(f, "<string>")?,
        }
        if let Some(line) = self.line {
            write!(f, ":{line}")?;
        }
        write!(f, ": {}: {}", self.element, self.kind)
    }
}

impl std::error::Error for ModelError {}
