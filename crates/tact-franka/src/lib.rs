//! tact's controllers in a Franka arm's 1 kHz torque loop, over franka-rs (a pure-Rust client of the
//! Franka Control Interface): the FR3 (FCI v10) and the Panda (FCI v5).
//!
//! - [`cycle`]: what runs in the robot's callback (tact's controller, τ − g(q), the torque-rate limit,
//!   the record), without allocating, locking or waiting;
//! - [`slot`]: the lock-free single-slot exchange the head arrives through;
//! - [`head`]: the scenario's head as a source beside the loop;
//! - [`model_check`]: the robot's served URDF against tact's model;
//! - [`link`]: connecting, the model check, the joint motion to the start pose and the torque loop;
//! - [`record`]: the run's cycles as tact-sim's metrics and log.
//! - [`session`]: one movement: the checks, the joint motion to the start, the run.
pub mod cycle;
pub mod head;
pub mod link;
pub mod model_check;
pub mod record;
pub mod session;
pub mod slot;

pub use cycle::{CycleCounts, CycleSample, TorqueCycle};
pub use link::{Arm, Link, LinkError};
pub use slot::{HeadSlot, SharedClock};
