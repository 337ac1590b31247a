//! The crate's typed error. Every failure of reading, learning or loading is one of these variants; none of the
//! public functions panics on bad input.
//!
//! Errors about input files carry the file (as given by the caller), the 1-based line and, where one column is at
//! fault, the column name and its 1-based position. Demonstrations built in memory report the file as
//! `<memory>` and the line as 0.

use thiserror::Error;

/// Where a demonstration came from: the file and the 1-based line of its first sample (0 when built in memory).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Origin {
    /// The file as the caller named it, or `<memory>`.
    pub file: String,
    /// 1-based line of the demonstration's first sample, 0 when unknown.
    pub line: usize,
}

impl Origin {
    /// The origin of a demonstration built in memory.
    pub fn memory() -> Self {
        Origin {
            file: "<memory>".to_string(),
            line: 0,
        }
    }
}

impl Default for Origin {
    fn default() -> Self {
        Self::memory()
    }
}

/// Everything that can go wrong in this crate.
#[derive(Debug, Error)]
pub enum SkillError {
    /// The file could not be read or written.
    #[error("{file}: {source}")]
    Io {
        file: String,
        #[source]
        source: std::io::Error,
    },
    /// The file has no header line at all.
    #[error("{file}:1: the file is empty (expected a header `demo,t,x,y[,z]`)")]
    EmptyFile { file: String },
    /// A header but no sample rows.
    #[error("{file}:{line}: no samples after the header")]
    NoSamples { file: String, line: usize },
    /// A header column that is not one of the known names.
    #[error(
        "{file}:{line}: unknown column `{column}` at position {position} (known: demo,t,x,y,z,vx,vy,vz,ax,ay,az,qw,qx,qy,qz)"
    )]
    UnknownColumn {
        file: String,
        line: usize,
        column: String,
        position: usize,
    },
    /// A header column given twice.
    #[error("{file}:{line}: column `{column}` appears twice (position {position})")]
    DuplicateColumn {
        file: String,
        line: usize,
        column: String,
        position: usize,
    },
    /// A required column (or one of a group such as `vx,vy,vz`) is missing.
    #[error("{file}:{line}: missing column `{column}`: {reason}")]
    MissingColumn {
        file: String,
        line: usize,
        column: String,
        reason: String,
    },
    /// A row whose number of fields differs from the header's (e.g. a 2-D row in a 3-D file).
    #[error("{file}:{line}: the row has {found} fields but the header has {expected}")]
    FieldCount {
        file: String,
        line: usize,
        expected: usize,
        found: usize,
    },
    /// A field that is not a number.
    #[error("{file}:{line}: column `{column}` (position {position}): `{text}` is not a number")]
    NotANumber {
        file: String,
        line: usize,
        column: String,
        position: usize,
        text: String,
    },
    /// NaN or ±Inf in the input.
    #[error(
        "{file}:{line}: column `{column}` (position {position}): the value {value} is not finite"
    )]
    NonFinite {
        file: String,
        line: usize,
        column: String,
        position: usize,
        value: f64,
    },
    /// Time that does not strictly increase within a demonstration.
    #[error(
        "{file}:{line}: demo `{demo}`: time does not increase (t = {t} after {previous}); rows of a demo must be in time order"
    )]
    NonIncreasingTime {
        file: String,
        line: usize,
        demo: String,
        t: f64,
        previous: f64,
    },
    /// A step of a demonstration far from its median step.
    #[error(
        "{file}:{line}: demo `{demo}`: irregular sampling (step {step} s, the demo's median step is {dt} s; steps must lie within ±50% of it)"
    )]
    IrregularSampling {
        file: String,
        line: usize,
        demo: String,
        step: f64,
        dt: f64,
    },
    /// Demonstrations whose sample periods differ by more than 1 %.
    #[error(
        "{file}:{line}: demo `{demo}`: sample period {dt} s differs from the other demos' {expected} s by more than 1%"
    )]
    InconsistentSamplePeriod {
        file: String,
        line: usize,
        demo: String,
        dt: f64,
        expected: f64,
    },
    /// The rows of one demo are interrupted by another demo.
    #[error(
        "{file}:{line}: demo `{demo}` appears again after other demos; the rows of a demo must be contiguous"
    )]
    DemoNotContiguous {
        file: String,
        line: usize,
        demo: String,
    },
    /// A demonstration with fewer than two samples.
    #[error("{file}:{line}: demo `{demo}` has a single sample; at least 2 are needed")]
    SingleSample {
        file: String,
        line: usize,
        demo: String,
    },
    /// Demonstrations of different dimensions (2-D and 3-D mixed), or data of the wrong dimension.
    #[error("{file}:{line}: demo `{demo}` has dimension {found}, expected {expected}")]
    DimensionMismatch {
        file: String,
        line: usize,
        demo: String,
        expected: usize,
        found: usize,
    },
    /// Some demonstrations carry orientations and some do not.
    #[error("{file}:{line}: demo `{demo}` {reason}")]
    OrientationMismatch {
        file: String,
        line: usize,
        demo: String,
        reason: String,
    },
    /// A quaternion far from unit norm (|‖q‖ − 1| > 0.01).
    #[error(
        "{file}:{line}: the quaternion (qw,qx,qy,qz) has norm {norm}, expected 1 (within 0.01)"
    )]
    NotUnitQuaternion {
        file: String,
        line: usize,
        norm: f64,
    },
    /// No demonstrations at all.
    #[error("no demonstrations to learn from")]
    NoDemonstrations,
    /// K < 1.
    #[error("{file}: K = {states}: at least 1 state is needed")]
    TooFewStates { file: String, states: usize },
    /// K larger than the number of samples of a demonstration.
    #[error("{file}:{line}: K = {states} states but demo `{demo}` has only {samples} samples")]
    TooManyStates {
        file: String,
        line: usize,
        demo: String,
        states: usize,
        samples: usize,
    },
    /// A learning or reproduction parameter out of its domain.
    #[error("invalid parameter {name} = {value}: {reason}")]
    InvalidParameter {
        name: &'static str,
        value: f64,
        reason: &'static str,
    },
    /// With ρ = 0 a residual covariance is singular, so W_i = Σ_i^{-1} does not exist.
    #[error(
        "the residual covariance of state {state} is singular (smallest eigenvalue {eigenvalue:e}); use a regularisation ρ > 0"
    )]
    SingularCovariance { state: usize, eigenvalue: f64 },
    /// A numerical routine failed (non-convergence or non-finite numbers).
    #[error("numerical failure: {0}")]
    Numerical(String),
    /// The model file is not valid JSON for a model.
    #[error("{file}: not a valid model: {source}")]
    ModelJson {
        file: String,
        #[source]
        source: serde_json::Error,
    },
    /// A model field has the wrong shape.
    #[error("{file}: field `{field}`: expected {expected}, found {found}")]
    ModelShape {
        file: String,
        field: String,
        expected: String,
        found: String,
    },
    /// A non-finite number in a model field.
    #[error("{file}: field `{field}`: non-finite value")]
    ModelNonFinite { file: String, field: String },
    /// A model matrix that must be symmetric is not.
    #[error("{file}: field `{field}`: state {state} is not symmetric (|A - Aᵀ| = {asymmetry:e})")]
    ModelNotSymmetric {
        file: String,
        field: String,
        state: usize,
        asymmetry: f64,
    },
    /// A model field with an invalid value (e.g. a negative variance).
    #[error("{file}: field `{field}`: {reason}")]
    ModelInvalid {
        file: String,
        field: String,
        reason: String,
    },
}

/// The error type of the no-allocation evaluation API: a buffer of the wrong length.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Error)]
#[error("buffer `{buffer}` has length {found}, expected {expected}")]
pub struct BufferLengthError {
    pub buffer: &'static str,
    pub expected: usize,
    pub found: usize,
}

pub type Result<T, E = SkillError> = std::result::Result<T, E>;
