//! The immutable robot model: links in topological order, the joint that carries each link, limits and
//! collision shapes. Built once by [`crate::urdf`], never changed afterwards; every algorithm writes into
//! a [`crate::RobotData`] instead.
use nalgebra::{Isometry3, Matrix3, Quaternion, Unit, Vector3};

use crate::collision::CollisionShape;

/// How a link moves relative to its parent.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum JointKind {
    /// Rotation about `axis` (a unit vector in the child link's frame).
    Revolute { axis: Unit<Vector3<f64>> },
    /// Translation along `axis` (a unit vector in the child link's frame).
    Prismatic { axis: Unit<Vector3<f64>> },
    /// No motion.
    Fixed,
}

/// Mass, centre of mass and rotational inertia of one link, in that link's frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinkInertia {
    /// Mass m \[kg\].
    pub mass: f64,
    /// Centre of mass c in the link frame \[m\].
    pub com: Vector3<f64>,
    /// Inertia tensor about the centre of mass, axes parallel to the link frame [kg·m²].
    pub inertia_about_com: Matrix3<f64>,
}

impl LinkInertia {
    /// A massless link.
    pub fn zero() -> Self {
        Self {
            mass: 0.0,
            com: Vector3::zeros(),
            inertia_about_com: Matrix3::zeros(),
        }
    }
}

/// One link and the joint that attaches it to its parent.
#[derive(Debug, Clone)]
pub struct Link {
    /// The link's URDF name.
    pub name: String,
    /// The parent link's index, `None` for the root.
    pub parent: Option<usize>,
    /// The name of the joint to the parent (empty for the root).
    pub joint_name: String,
    /// The joint frame in the parent link's frame at q = 0 (URDF `<origin>`); the joint frame is this
    /// link's frame.
    pub joint_in_parent: Isometry3<f64>,
    /// The joint's motion.
    pub joint: JointKind,
    /// The generalized coordinate this joint moves, if it moves.
    pub dof: Option<usize>,
    /// Mass properties.
    pub inertia: LinkInertia,
}

/// Limits of one degree of freedom. Absent limits are ±∞.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DofLimits {
    /// Lowest position [rad or m].
    pub position_lower: f64,
    /// Highest position [rad or m].
    pub position_upper: f64,
    /// Largest speed magnitude [rad/s or m/s].
    pub velocity: f64,
    /// Largest effort magnitude [N·m or N].
    pub effort: f64,
}

/// An immutable kinematic tree read from URDF (serial chains are the case the project uses).
///
/// ```
/// let model = tact_robot::wam::model().unwrap();
/// assert_eq!(model.dof_count(), 7);
/// let tool = model.link_index("wam_tool").unwrap();
/// let mut data = tact_robot::RobotData::new(&model);
/// tact_robot::kinematics::forward_kinematics(&model, &mut data, &[0.0; 7]);
/// let z = data.link_in_world(tool).translation.vector.z;
/// assert!((z - 1.2569).abs() < 1e-12);
/// ```
#[derive(Debug, Clone)]
pub struct RobotModel {
    pub(crate) name: String,
    pub(crate) links: Vec<Link>,
    /// The link moved by each dof.
    pub(crate) dof_link: Vec<usize>,
    pub(crate) limits: Vec<DofLimits>,
    pub(crate) armature: Vec<f64>,
    pub(crate) gravity: Vector3<f64>,
    pub(crate) shapes: Vec<CollisionShape>,
}

impl RobotModel {
    /// The robot's URDF name.
    pub fn name(&self) -> &str {
        &self.name
    }
    /// Number of degrees of freedom n.
    pub fn dof_count(&self) -> usize {
        self.dof_link.len()
    }
    /// Number of links, the root included.
    pub fn link_count(&self) -> usize {
        self.links.len()
    }
    /// All links in topological order (every parent before its children; index 0 is the root).
    pub fn links(&self) -> &[Link] {
        &self.links
    }
    /// One link.
    pub fn link(&self, index: usize) -> &Link {
        &self.links[index]
    }
    /// The index of the link with this URDF name.
    pub fn link_index(&self, name: &str) -> Option<usize> {
        self.links.iter().position(|l| l.name == name)
    }
    /// The link that dof `dof` moves.
    pub fn dof_link(&self, dof: usize) -> usize {
        self.dof_link[dof]
    }
    /// Limits of every dof, in dof order.
    pub fn limits(&self) -> &[DofLimits] {
        &self.limits
    }
    /// Rotor inertia reflected to each joint [kg·m²], added to the diagonal of the mass matrix.
    pub fn armature(&self) -> &[f64] {
        &self.armature
    }
    /// Gravity in the world (root) frame [m/s²].
    pub fn gravity(&self) -> Vector3<f64> {
        self.gravity
    }
    /// Collision shapes of every link.
    pub fn collision_shapes(&self) -> &[CollisionShape] {
        &self.shapes
    }
    /// Total mass of the moving links \[kg\].
    pub fn moving_mass(&self) -> f64 {
        self.links.iter().skip(1).map(|l| l.inertia.mass).sum()
    }
    /// Whether link `ancestor` is `link` or lies on its path to the root.
    pub fn is_ancestor(&self, ancestor: usize, link: usize) -> bool {
        let mut k = Some(link);
        while let Some(i) = k {
            if i == ancestor {
                return true;
            }
            k = self.links[i].parent;
        }
        false
    }
}

/// Marks "none" in the index fields of [`LinkConstants`] (the root's parent, a fixed joint's dof).
pub(crate) const NONE: usize = usize::MAX;

/// How the recursions treat a link's joint.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Motion {
    Revolute,
    Prismatic,
    /// A fixed joint, the root, or a joint without a dof.
    Fixed,
}

/// A joint axis a in the link's frame: a unit coordinate axis (most URDF joints, all of the WAM's)
/// or any other unit vector.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Axis {
    /// No axis (a fixed joint).
    None,
    /// +x, +y or +z.
    X,
    Y,
    Z,
    /// Any other direction (−x, −y, −z included).
    Other(Vector3<f64>),
}

/// What every algorithm needs of one link, laid out for the recursions: computed once from the model
/// by [`crate::RobotData::new`] (the model never changes), so that a joint's motion is a few products
/// and no rotation is converted per call.
#[derive(Debug, Clone, Copy)]
pub(crate) struct LinkConstants {
    /// The parent link, [`NONE`] for the root.
    pub(crate) parent: usize,
    /// The dof the joint moves, [`NONE`] if it moves none.
    pub(crate) dof: usize,
    pub(crate) motion: Motion,
    /// E: the joint frame's rotation in the parent's frame (URDF `<origin>`), as a unit quaternion.
    pub(crate) fixed_rotation: Quaternion<f64>,
    /// E ⊗ (0, a): a revolute joint's local rotation E ⊗ (cos θ/2 + sin θ/2 (0, a)) is then
    /// cos θ/2 · E + sin θ/2 · (E ⊗ (0, a)).
    pub(crate) fixed_rotation_axis: Quaternion<f64>,
    /// The joint frame's origin in the parent's frame.
    pub(crate) fixed_translation: Vector3<f64>,
    /// E a: the joint axis a (a unit vector in the link's frame, zero for a fixed joint) in the
    /// parent's frame; a joint does not move its own axis, so this is also a in the parent's frame
    /// after the joint's motion.
    pub(crate) axis_in_parent: Vector3<f64>,
    /// a itself: in the world frame it is then a column of the link's rotation matrix.
    pub(crate) axis: Axis,
    pub(crate) mass: f64,
    /// Centre of mass and inertia about it, in the link's frame.
    pub(crate) com: Vector3<f64>,
    pub(crate) inertia: Matrix3<f64>,
}

impl LinkConstants {
    pub(crate) fn of(link: &Link) -> Self {
        let (motion, axis) = match (link.joint, link.dof) {
            (JointKind::Revolute { axis }, Some(_)) => (Motion::Revolute, axis.into_inner()),
            (JointKind::Prismatic { axis }, Some(_)) => (Motion::Prismatic, axis.into_inner()),
            _ => (Motion::Fixed, Vector3::zeros()),
        };
        let e = link.joint_in_parent.rotation;
        let fixed_rotation = *e.quaternion();
        let fixed_rotation_axis = fixed_rotation * Quaternion::from_imag(axis);
        Self {
            parent: link.parent.unwrap_or(NONE),
            dof: if motion == Motion::Fixed {
                NONE
            } else {
                link.dof.unwrap_or(NONE)
            },
            motion,
            fixed_rotation,
            fixed_rotation_axis,
            fixed_translation: link.joint_in_parent.translation.vector,
            axis_in_parent: e * axis,
            axis: if motion == Motion::Fixed {
                Axis::None
            } else if axis == Vector3::x() {
                Axis::X
            } else if axis == Vector3::y() {
                Axis::Y
            } else if axis == Vector3::z() {
                Axis::Z
            } else {
                Axis::Other(axis)
            },
            mass: link.inertia.mass,
            com: link.inertia.com,
            inertia: link.inertia.inertia_about_com,
        }
    }
}
