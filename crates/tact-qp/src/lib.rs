//! Control mode (b): prioritised quadratic programs over joint torques, solved with Clarabel (SPEC.md section 4).
#![warn(missing_docs)]
// Dense kernels index several arrays by the same loop variable; `!(a <= b)` is used on purpose
// so that a NaN fails the test.
#![allow(clippy::needless_range_loop, clippy::neg_cmp_op_on_partial_ord)]

mod controller;
mod dense;
mod input;
mod qp;
mod settings;
mod telemetry;

pub use controller::QpController;
pub use input::{BarrierInput, CycleInput, PostureInput, SafetyInput, TaskInput};
pub use qp::BuildError;
pub use settings::{
    FaultInjection, Level, QpSettings, Resolution, SafetyAxes, SolverSettings, Tolerances, Weights,
};
pub use telemetry::{
    FallbackCounts, FallbackKind, LevelStatus, LevelTelemetry, Outcome, SolverStatus, Telemetry,
};
