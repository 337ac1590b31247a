//! The workspace: every buffer the algorithms write, sized once from a model.
use nalgebra::{DMatrix, DVector, Isometry3, Matrix3, Point3, Vector3};

use crate::model::{LinkConstants, NONE, RobotModel};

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

/// What forward kinematics leaves for every link besides its pose, world frame.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Frame {
    /// R: the link frame's rotation (the matrix of the pose's quaternion).
    pub(crate) rotation: Matrix3<f64>,
    /// z: the joint axis (zero for a fixed joint).
    pub(crate) axis: Vector3<f64>,
    /// r: the link's origin minus its parent's origin.
    pub(crate) from_parent: Vector3<f64>,
}

/// The position stage of the dynamics (like MuJoCo's `mj_comPos`), world frame, computed once per
/// kinematics call by the first dynamics call that needs it.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct Inertial {
    /// c: the centre of mass minus the link's origin.
    pub(crate) com_offset: Vector3<f64>,
    /// x_c: the centre of mass.
    pub(crate) com: Vector3<f64>,
    /// R I Rᵀ: the inertia about the centre of mass.
    pub(crate) inertia: Matrix3<f64>,
}

/// The velocity stage of [`crate::kinematics::forward_velocities`], world frame: the link origin's
/// velocities, and its accelerations with q̈ = 0 and no gravity (the J̇q̇ terms).
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct LinkMotion {
    pub(crate) angular_velocity: Vector3<f64>,
    pub(crate) linear_velocity: Vector3<f64>,
    pub(crate) angular_acceleration: Vector3<f64>,
    pub(crate) acceleration: Vector3<f64>,
}

/// One link's accelerations, and its force and moment about the world origin O, in an RNEA pass,
/// world frame.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct PassLink {
    pub(crate) angular_velocity: Vector3<f64>,
    pub(crate) angular_acceleration: Vector3<f64>,
    pub(crate) acceleration: Vector3<f64>,
    pub(crate) force: Vector3<f64>,
    pub(crate) moment: Vector3<f64>,
}

/// Buffers of one robot's algorithms. Create one per model (and per thread) with [`RobotData::new`];
/// nothing in it allocates afterwards.
///
/// A control cycle computes its kinematics once, with [`crate::kinematics::forward_velocities`] at
/// (q, q̇), and every later call of the cycle reuses them: Jacobians and J̇q̇
/// ([`crate::jacobian`]), the mass matrix and its factorisation ([`crate::crba`],
/// [`crate::factor`]), the bias forces and RNEA ([`crate::rnea::bias_forces_with_kinematics`],
/// [`crate::rnea::rnea_with_kinematics`]). The stages computed from the poses (world-frame inertias)
/// and from the velocities (the bias forces' inertial wrenches) are computed by the first call that
/// needs them and kept until the next kinematics call.
#[derive(Debug, Clone)]
pub struct RobotData {
    /// The model's links laid out for the recursions.
    pub(crate) links: Vec<LinkConstants>,
    /// λ: the nearest ancestor dof of each dof ([`crate::model::NONE`] for none); λ(i) < i.
    pub(crate) dof_parent: Vec<usize>,
    /// Whether the dofs form one chain, λ(i) = i − 1 (the dense special case of the tree loops).
    pub(crate) chain: bool,
    /// The link each dof moves.
    pub(crate) dof_link: Vec<usize>,
    /// The links the dynamics visit, in topological order: all but the root and the massless leaves
    /// on fixed joints (frames such as the tool plate), which carry nothing.
    pub(crate) dynamic: Vec<usize>,
    /// The other links below a dynamic one, with that nearest dynamic ancestor: an external wrench
    /// on them acts on it.
    pub(crate) passive: Vec<(usize, usize)>,
    /// sin and cos of half of each joint position, at the last kinematics call.
    pub(crate) half_sin: Vec<f64>,
    pub(crate) half_cos: Vec<f64>,
    /// Pose of each link frame in the world frame, at the last kinematics call.
    pub(crate) link_in_world: Vec<Isometry3<f64>>,
    /// Rotation matrix, joint axis and offset from the parent of each link, world frame.
    pub(crate) frames: Vec<Frame>,
    /// The position stage, valid for the current poses when `position_stage_valid`.
    pub(crate) inertial: Vec<Inertial>,
    pub(crate) position_stage_valid: bool,
    /// The velocity stage, valid for the current poses and the q̇ of the last
    /// [`crate::kinematics::forward_velocities`] when `velocity_stage_valid`.
    pub(crate) motion: Vec<LinkMotion>,
    pub(crate) velocity_stage_valid: bool,
    /// Force and moment about O of each link at q̈ = 0, gravity included, no external wrench
    /// (computed from the velocity stage by the first call that needs them).
    pub(crate) bias_wrench: Vec<(Vector3<f64>, Vector3<f64>)>,
    pub(crate) bias_wrench_valid: bool,
    /// The recursions of one RNEA call.
    pub(crate) pass: Vec<PassLink>,
    /// External wrenches on each link, used by [`crate::rnea::rnea`].
    pub(crate) external: Vec<Wrench>,
    /// The CRBA's stage of the poses, valid when `spatial_stage_valid`: the spatial inertia of each
    /// body about the world origin O (mass m, first moment h = m·x_c, rotational inertia about O as
    /// xx, yy, zz, xy, xz, yz), and the motion subspace of each dof about O (angular, then linear).
    pub(crate) body_inertia: Vec<[f64; 10]>,
    pub(crate) dof_motion: Vec<[f64; 6]>,
    pub(crate) spatial_stage_valid: bool,
    /// Composite spatial inertia of each subtree about O, as `body_inertia`.
    pub(crate) composite: Vec<[f64; 10]>,
    /// Outputs.
    pub(crate) tau: DVector<f64>,
    pub(crate) mass_matrix: DMatrix<f64>,
    pub(crate) bias_forces: DVector<f64>,
    pub(crate) gravity_torques: DVector<f64>,
    /// M = Lᵀ D L of [`crate::factor`]: L below the diagonal and D on it, row-major n×n, with 1/D.
    pub(crate) factor: Vec<f64>,
    pub(crate) factor_diagonal_inverse: Vec<f64>,
    pub(crate) factor_valid: bool,
    /// q̈ of the last [`crate::forward::forward_dynamics`].
    pub(crate) qdd: DVector<f64>,
    /// Pose of each collision shape in the world frame.
    pub(crate) shape_in_world: Vec<Isometry3<f64>>,
}

impl RobotData {
    /// Buffers sized for `model`.
    pub fn new(model: &RobotModel) -> Self {
        let l = model.link_count();
        let n = model.dof_count();
        let links: Vec<LinkConstants> = model.links.iter().map(LinkConstants::of).collect();
        let dof_parent: Vec<usize> = (0..n)
            .map(|d| {
                let mut k = links[model.dof_link[d]].parent;
                while k != NONE && links[k].dof == NONE {
                    k = links[k].parent;
                }
                let parent = if k == NONE { NONE } else { links[k].dof };
                debug_assert!(parent == NONE || parent < d, "dofs in topological order");
                parent
            })
            .collect();
        let chain = dof_parent
            .iter()
            .enumerate()
            .all(|(d, &p)| if d == 0 { p == NONE } else { p == d - 1 });
        // A link matters to the dynamics if it has mass or inertia, a joint, or such a descendant.
        let mut matters: Vec<bool> = links
            .iter()
            .map(|c| c.mass != 0.0 || c.inertia != Matrix3::zeros() || c.dof != NONE)
            .collect();
        for i in (0..l).rev() {
            let p = links[i].parent;
            if matters[i] && p != NONE {
                matters[p] = true;
            }
        }
        let dynamic = (0..l)
            .filter(|&i| matters[i] && links[i].parent != NONE)
            .collect();
        let passive = (0..l)
            .filter(|&i| !matters[i])
            .filter_map(|i| {
                let mut a = links[i].parent;
                while a != NONE && !matters[a] {
                    a = links[a].parent;
                }
                (a != NONE && links[a].parent != NONE).then_some((i, a))
            })
            .collect();
        let frame = Frame {
            rotation: Matrix3::identity(),
            axis: Vector3::zeros(),
            from_parent: Vector3::zeros(),
        };
        Self {
            links,
            dof_parent,
            chain,
            dof_link: model.dof_link.clone(),
            dynamic,
            passive,
            half_sin: vec![0.0; n],
            half_cos: vec![1.0; n],
            link_in_world: vec![Isometry3::identity(); l],
            frames: vec![frame; l],
            inertial: vec![Inertial::default(); l],
            position_stage_valid: false,
            motion: vec![LinkMotion::default(); l],
            velocity_stage_valid: false,
            bias_wrench: vec![(Vector3::zeros(), Vector3::zeros()); l],
            bias_wrench_valid: false,
            pass: vec![PassLink::default(); l],
            external: vec![Wrench::zero(); l],
            body_inertia: vec![[0.0; 10]; l],
            dof_motion: vec![[0.0; 6]; n],
            spatial_stage_valid: false,
            composite: vec![[0.0; 10]; l],
            tau: DVector::zeros(n),
            mass_matrix: DMatrix::zeros(n, n),
            bias_forces: DVector::zeros(n),
            gravity_torques: DVector::zeros(n),
            factor: vec![0.0; n * n],
            factor_diagonal_inverse: vec![0.0; n],
            factor_valid: false,
            qdd: DVector::zeros(n),
            shape_in_world: vec![Isometry3::identity(); model.collision_shapes().len()],
        }
    }

    /// Marks everything computed from the poses as out of date (a kinematics call is starting).
    pub(crate) fn invalidate_stages(&mut self) {
        self.position_stage_valid = false;
        self.spatial_stage_valid = false;
        self.velocity_stage_valid = false;
        self.bias_wrench_valid = false;
    }

    /// Pose of link `link` in the world frame, from the last kinematics call.
    pub fn link_in_world(&self, link: usize) -> &Isometry3<f64> {
        &self.link_in_world[link]
    }
    /// A point given in link `link`'s frame, in the world frame.
    pub fn point_in_world(&self, link: usize, point_in_link: &Point3<f64>) -> Point3<f64> {
        let f = &self.frames[link];
        Point3::from(
            self.link_in_world[link].translation.vector + f.rotation * point_in_link.coords,
        )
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
    /// The mass matrix M(q) of the last [`crate::crba`] call (armature included).
    pub fn mass_matrix(&self) -> &DMatrix<f64> {
        &self.mass_matrix
    }
    /// h(q, q̇) of the last bias-force call ([`crate::rnea::bias_forces`] or its variants).
    pub fn bias_forces(&self) -> &DVector<f64> {
        &self.bias_forces
    }
    /// g(q) of the last [`crate::rnea::gravity_torques`] call.
    pub fn gravity_torques(&self) -> &DVector<f64> {
        &self.gravity_torques
    }

    /// q̈ of the last [`crate::forward::forward_dynamics`] call.
    pub fn joint_accelerations(&self) -> &DVector<f64> {
        &self.qdd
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
