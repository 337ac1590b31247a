//! Rigid-body model of a robot read from URDF: kinematics, Jacobians, dynamics and collision geometry
//! (docs/method.md §6, and the inverse dynamics of section 3).
//!
//! As in Pinocchio and MuJoCo, a [`RobotModel`] never changes after loading, and a [`RobotData`] owns
//! every buffer that the algorithms write, one module per algorithm:
//! [`kinematics`], [`jacobian`], [`rnea`], [`crba`], [`factor`], [`forward`] (q̈ from τ), [`collision`]. A
//! load on a link ([`Payload`]) makes a new model ([`RobotModel::with_payload`]). After
//! [`RobotData::new`] none of them allocates. A control cycle runs its kinematics once
//! ([`kinematics::forward_velocities`]) and every other call of the cycle reuses them (see
//! [`RobotData`]).
//!
//! Frames: the world frame is the root link's frame (for the WAM, the base mounting surface, z up).
//! Jacobians are 6×n in the world frame, linear rows first.
//!
//! ```
//! use tact_robot::{crba, rnea, wam, RobotData};
//! let model = wam::model().unwrap();
//! let mut data = RobotData::new(&model);
//! let g = rnea::gravity_torques(&model, &mut data, &wam::HOME).clone();
//! assert!((g[1] - 17.335).abs() < 1e-3); // reference section 8
//! let m = crba::mass_matrix(&model, &mut data, &wam::HOME);
//! assert!(m[(0, 0)] > wam::ARMATURE[0]);
//! ```
pub mod collision;
pub mod crba;
mod data;
pub mod description;
mod error;
pub mod factor;
pub mod forward;
pub mod fr3;
pub mod ik;
pub mod jacobian;
pub mod kinematics;
mod model;
pub mod panda;
mod payload;
pub mod payload_estimate;
pub mod rnea;
pub mod sizing;
mod trig;
pub mod urdf;
pub mod wam;

/// The linear algebra of every interface (vectors, isometries, quaternions), for callers' own use.
pub use nalgebra;

pub use collision::{ClosestPoint, CollisionShape, ShapeGeometry};
pub use data::{RobotData, Wrench};
pub use description::{RobotDescription, UrdfSource};
pub use error::{ModelError, ModelErrorKind};
pub use model::{DofLimits, JointKind, Link, LinkInertia, RobotModel};
pub use payload::{MAX_PAYLOAD_MASS, MAX_PAYLOAD_OFFSET, Payload};
pub use urdf::{MeshCollision, ModelOptions};
