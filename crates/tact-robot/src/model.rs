//! The immutable robot model: links in topological order, the joint that carries each link, limits and
//! collision shapes. Built once by [`crate::urdf`], never changed afterwards; every algorithm writes into
//! a [`crate::RobotData`] instead.
use nalgebra::{Isometry3, Matrix3, Unit, Vector3};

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

impl JointKind {
    /// The motion subspace as (angular, linear) unit parts in the child frame, for a moving joint.
    pub(crate) fn motion(&self) -> Option<(Vector3<f64>, Vector3<f64>)> {
        match self {
            Self::Revolute { axis } => Some((axis.into_inner(), Vector3::zeros())),
            Self::Prismatic { axis } => Some((Vector3::zeros(), axis.into_inner())),
            Self::Fixed => None,
        }
    }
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
