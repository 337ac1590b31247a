//! The risk indicator, the repulsion and the phase clock (paper II.B, docs/method.md §2).
//!
//! From the user's head pose (x_U, R_U), tracked by a motion-capture system, and the robot's point x_O
//! closest to the head (computed by the robot model and passed in), this crate computes every control
//! cycle:
//!
//! - v = x_O − x_U (from the head to the robot), d = |v|, the gaze u = R_U e_1 and
//!   ω = arccos(u·v/|v|) ∈ [0, π];
//! - the risk r = exp(−d²/(2σ_d²)) exp(−(ω − π)²/(2σ_ω²)) ∈ [0, 1];
//! - the repulsive force f_O = r f_max v/|v| to apply to the robot at x_O;
//! - the phase rate α = (1 − r) α_max, and the phase time t = −ln(s)/α_max of the canonical system
//!   ṡ = −α s, at which the learned skill is evaluated.
//!
//! Modules, one concept each: [`pose`] (x_U, R_U, u), [`indicator`] (r, f_O, α), [`clock`] (s, t),
//! [`tracking`] (30 Hz samples with dropouts at a 1 kHz control rate), [`lost`] (the head no longer
//! seen), [`prediction`] (the head
//! now, from delayed samples), [`policy`] (the paper's reaction or a baseline's), [`separation`]
//! (ISO/TS 15066 speed and separation monitoring), [`source`] (where head samples come from: the
//! network for a motion-capture bridge) and [`monitor`] (all of them in one per-cycle call). Nothing on the per-cycle path allocates, panics or returns NaN.
//!
//! # Per-cycle use
//!
//! ```
//! use nalgebra::{UnitQuaternion, Vector3};
//! use tact_risk::{ClosestPoint, HeadSample, HeadPose, MonitorSettings, RiskMonitor};
//!
//! let mut monitor = RiskMonitor::new(MonitorSettings::default()).unwrap();
//! let head = HeadPose::new(Vector3::new(1.0, 0.0, 0.0), UnitQuaternion::identity());
//! let output = monitor.update_with(0.0, Some(HeadSample::new(0.0, head)), |x_u| {
//!     // Ask the robot model for its point closest to x_u (here: a fixed point) and an outward
//!     // normal there, used only if the head is inside the geometry.
//!     ClosestPoint::new(Vector3::new(1.5, 0.0, 0.0), Vector3::x())
//! });
//! // The user looks straight at the robot 0.5 m away: r = exp(-0.5²/(2·0.25²)) exp(-π²/2).
//! let expected = (-2.0f64).exp() * (-std::f64::consts::PI.powi(2) / 2.0).exp();
//! assert!((output.risk.risk - expected).abs() < 1e-15);
//! // f_O pushes the robot away from the user, along +x.
//! assert!(output.risk.force.x > 0.0);
//! // Evaluate the skill at output.phase_time; apply output.risk.force at x_O.
//! assert_eq!(output.phase_time, 0.0);
//! ```
#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod clock;
mod error;
pub mod indicator;
pub mod lost;
pub mod monitor;
mod numeric;
pub mod policy;
pub mod pose;
pub mod prediction;
pub mod separation;
pub mod source;
pub mod tracking;

pub use clock::{ClockSettings, ClockStatus, PhaseClock};
pub use error::SettingsError;
pub use indicator::{
    ClosestPoint, DirectionSource, Geometry, RiskBasis, RiskIndicator, RiskParams, RiskState,
};
pub use lost::{LostRamp, LostTracking, LostTrackingSettings};
pub use monitor::{MonitorSettings, RiskMonitor, RiskOutput};
pub use policy::SafetyPolicy;
pub use pose::HeadPose;
pub use prediction::{HeadPrediction, HeadPredictor, PredictorCounters, PredictorSettings};
pub use separation::{HumanSpeed, SeparationParams};
pub use source::{HeadSource, UdpHeadSource, UdpSettings};
pub use tracking::{
    HeadEstimate, HeadSample, HeadTracker, NeverSeenPolicy, STALE_PAST_LATENCY, TrackerCounters,
    TrackerSettings, TrackingStatus,
};
