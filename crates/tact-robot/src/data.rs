//! The workspace: every buffer the algorithms write, sized once from a model.
use nalgebra::{DMatrix, DVector, Isometry3, Matrix3, Matrix6, Point3, Vector3};

use crate::model::RobotModel;

/// A wrench that the environment applies to a link, in world coordinates, about the link's centre of
/// mass (MuJoCo's `xfrc_applied` convention).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Wrench {
    /// Force f \[N\], world frame.
    pub force: Vector3<f64>,
    /// Moment about the link's centre of mass [N·m], world frame.
    pub torque: Vector3<f64>,
}

impl Wrench {
    /// No force, no moment.
    pub fn zero() -> Self {
        Self {
            force: Vector3::zeros(),
            torque: Vector3::zeros(),
        }
    }
}

/// One link's RNEA quantities in world coordinates.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct WorldLink {
    /// Position stage: joint axis, centre of mass − origin, inertia about the centre of mass, origin −
    /// parent's origin.
    pub(crate) axis: Vector3<f64>,
    pub(crate) com_offset: Vector3<f64>,
    pub(crate) inertia: Matrix3<f64>,
    pub(crate) from_parent: Vector3<f64>,
    /// Recursions: angular velocity and acceleration, acceleration of the origin, force and moment
    /// about the origin.
    pub(crate) angular_velocity: Vector3<f64>,
    pub(crate) angular_acceleration: Vector3<f64>,
    pub(crate) acceleration: Vector3<f64>,
    pub(crate) force: Vector3<f64>,
    pub(crate) moment: Vector3<f64>,
}

/// Buffers of one robot's algorithms. Create one per model (and per thread) with [`RobotData::new`];
/// nothing in it allocates afterwards.
#[derive(Debug, Clone)]
pub struct RobotData {
    /// Pose of each link frame in its parent's frame, at the last kinematics call.
    pub(crate) link_in_parent: Vec<Isometry3<f64>>,
    /// Pose of each link frame in the world frame.
    pub(crate) link_in_world: Vec<Isometry3<f64>>,
    /// Angular and linear velocity of each link's origin, in the link's frame.
    pub(crate) angular_velocity: Vec<Vector3<f64>>,
    pub(crate) linear_velocity: Vec<Vector3<f64>>,
    /// Angular and linear acceleration with q̈ = 0 and no gravity (the J̇q̇ terms), in the link's frame.
    pub(crate) bias_angular_acceleration: Vec<Vector3<f64>>,
    pub(crate) bias_linear_acceleration: Vec<Vector3<f64>>,
    /// RNEA in world coordinates: the position stage (axes, centre-of-mass offsets from the link
    /// origin, inertia tensors) and the recursions (angular velocity and acceleration, acceleration of
    /// the link origin, force and moment about the origin).
    pub(crate) world: Vec<WorldLink>,
    /// Whether the position-stage quantities belong to the current link poses.
    pub(crate) world_stage_valid: bool,
    /// External wrenches on each link, used by [`crate::rnea::rnea`].
    pub(crate) external: Vec<Wrench>,
    /// Composite spatial inertia of each subtree, link frame.
    pub(crate) composite_inertia: Vec<Matrix6<f64>>,
    /// Outputs.
    pub(crate) tau: DVector<f64>,
    pub(crate) mass_matrix: DMatrix<f64>,
    pub(crate) bias_forces: DVector<f64>,
    pub(crate) gravity_torques: DVector<f64>,
    pub(crate) zeros: DVector<f64>,
    /// Pose of each collision shape in the world frame.
    pub(crate) shape_in_world: Vec<Isometry3<f64>>,
}

impl RobotData {
    /// Buffers sized for `model`.
    pub fn new(model: &RobotModel) -> Self {
        let l = model.link_count();
        let n = model.dof_count();
        let v = vec![Vector3::zeros(); l];
        Self {
            link_in_parent: vec![Isometry3::identity(); l],
            link_in_world: vec![Isometry3::identity(); l],
            angular_velocity: v.clone(),
            linear_velocity: v.clone(),
            bias_angular_acceleration: v.clone(),
            bias_linear_acceleration: v.clone(),
            world: vec![WorldLink::default(); l],
            world_stage_valid: false,
            external: vec![Wrench::zero(); l],
            composite_inertia: vec![Matrix6::zeros(); l],
            tau: DVector::zeros(n),
            mass_matrix: DMatrix::zeros(n, n),
            bias_forces: DVector::zeros(n),
            gravity_torques: DVector::zeros(n),
            zeros: DVector::zeros(n),
            shape_in_world: vec![Isometry3::identity(); model.collision_shapes().len()],
        }
    }

    /// Pose of link `link` in the world frame, from the last kinematics call.
    pub fn link_in_world(&self, link: usize) -> &Isometry3<f64> {
        &self.link_in_world[link]
    }
    /// A point given in link `link`'s frame, in the world frame.
    pub fn point_in_world(&self, link: usize, point_in_link: &Point3<f64>) -> Point3<f64> {
        self.link_in_world[link] * point_in_link
    }
    /// Centre of mass of link `link` in the world frame.
    pub fn com_in_world(&self, model: &RobotModel, link: usize) -> Point3<f64> {
        self.point_in_world(link, &Point3::from(model.link(link).inertia.com))
    }
    /// Pose of collision shape `shape` in the world frame, from the last [`crate::collision`] update.
    pub fn shape_in_world(&self, shape: usize) -> &Isometry3<f64> {
        &self.shape_in_world[shape]
    }
    /// Joint torques of the last [`crate::rnea::rnea`] call.
    pub fn tau(&self) -> &DVector<f64> {
        &self.tau
    }
    /// The mass matrix M(q) of the last [`crate::crba::mass_matrix`] call (armature included).
    pub fn mass_matrix(&self) -> &DMatrix<f64> {
        &self.mass_matrix
    }
    /// h(q, q̇) of the last [`crate::rnea::bias_forces`] call.
    pub fn bias_forces(&self) -> &DVector<f64> {
        &self.bias_forces
    }
    /// g(q) of the last [`crate::rnea::gravity_torques`] call.
    pub fn gravity_torques(&self) -> &DVector<f64> {
        &self.gravity_torques
    }

    /// Removes every external wrench.
    pub fn clear_external_wrenches(&mut self) {
        self.external.iter_mut().for_each(|w| *w = Wrench::zero());
    }
    /// Sets the wrench on `link` (world frame, about the link's centre of mass).
    pub fn set_external_wrench(&mut self, link: usize, wrench: Wrench) {
        self.external[link] = wrench;
    }
    /// The wrench on `link`.
    pub fn external_wrench(&self, link: usize) -> &Wrench {
        &self.external[link]
    }
    /// Adds a force f (world frame) acting at the world point x on `link`. It is moved to the link's
    /// centre of mass c with its moment (x − c) × f, so the result is the same as applying f at x.
    /// Needs the link poses of a kinematics call at the configuration that RNEA will use.
    pub fn add_force_at_point(
        &mut self,
        model: &RobotModel,
        link: usize,
        force: &Vector3<f64>,
        point: &Point3<f64>,
    ) {
        let c = self.com_in_world(model, link);
        let w = &mut self.external[link];
        w.force += force;
        w.torque += (point - c).cross(force);
    }
    /// Adds a wrench (force f and moment m, world frame) acting at the world point x on `link`.
    pub fn add_wrench_at_point(
        &mut self,
        model: &RobotModel,
        link: usize,
        force: &Vector3<f64>,
        torque: &Vector3<f64>,
        point: &Point3<f64>,
    ) {
        self.add_force_at_point(model, link, force, point);
        self.external[link].torque += torque;
    }
}
