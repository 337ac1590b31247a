//! The controller interface and control mode (a), force superposition (docs/method.md §3).
//!
//! | module | concept |
//! | --- | --- |
//! | [`interface`] | [`Controller`] (step, reset: the whole contract), [`Instrumented`] ([`Telemetry`]: what tact's modes report) |
//! | [`observed`] | [`Observed`]: a controller with a per-cycle observer (recording, checks) |
//! | [`params`] | [`ControllerParams`]: m_T, κ^V, orientation gains, margin, risk settings |
//! | [`task`] | [`TaskSpace`]: tool state, head → x_O → r, f_O, α, phase time, x̂̈ of eq. (1), F_T |
//! | [`orientation`] | M_T, the orientation PD toward the demonstrated orientation |
//! | [`superposition`] | mode (a): τ = h + J_Tᵀ F_T + J_Oᵀ F_O through RNEA with external wrenches |
//! | [`baselines`] | the strategies a study compares with: impedance, distance-only, ssm, task-only |
//! | [`prioritized`] | mode (b): the task and the repulsion as prioritised QPs over torques (tact-qp) |
//! | [`protective`] | mode (b)'s protective reaction when its barrier cannot be met: retreat, hold, stop |
//! | [`schema`] | [`ParamSet`]: the parameters' one serde tree, overlays from the CLI, Python and scenario files, range checks |
//! | [`sizing`] | m_T, f_max and the stiffness range from the robot's operational inertia |
pub mod baselines;
pub mod error;
pub mod interface;
pub mod observed;
pub mod orientation;
pub mod params;
pub mod prioritized;
pub mod protective;
pub mod schema;
pub use tact_robot::sizing;
pub mod superposition;
pub mod task;

pub use baselines::{Baseline, BaselineController};
pub use error::ControlError;
pub use interface::{
    Controller, CycleInput, CycleOutcome, InputFault, Instrumented, InstrumentedController,
    ModeValue, Telemetry,
};
pub use observed::{CycleObserver, Observed};
pub use params::{ControllerParams, DEFAULT_CONTROL_PERIOD};
pub use prioritized::{Prioritized, PrioritizedParams, TaskWeight};
pub use protective::{ProtectiveCounters, ProtectiveParams, ProtectiveState, TableTop};
pub use schema::{ParamError, ParamSet};
pub use superposition::Superposition;
pub use tact_risk::{HeadPose, HeadSample, MonitorSettings, NeverSeenPolicy, TrackingStatus};
pub use tact_robot::{RobotDescription, RobotModel, nalgebra};
pub use task::TaskSpace;
