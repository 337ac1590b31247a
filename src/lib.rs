//! tact: a toolkit for safe physical human-robot interaction.
//!
//! This crate re-exports the library crates, one per section of the specification.
pub use tact_control as control;
pub use tact_qp as qp;
pub use tact_render as render;
pub use tact_risk as risk;
pub use tact_robot as robot;
pub use tact_sim as sim;
pub use tact_skill as skill;
pub use tact_study as study;
