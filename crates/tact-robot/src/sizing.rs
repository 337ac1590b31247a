//! Sizing the task's gains to the robot: the operational-space inertia at the controlled point, the force
//! the joints can hold there against gravity, and from them the virtual mass m_T, the repulsion's f_max and the
//! learned stiffness range [κ_min, κ_max] (which the paper leaves to "the user and hardware's limitation").
//!
//! # The derivation
//! Under mode (a) the task force is f_T = m_T x̂̈ with x̂̈ = K̂(t)(μ − x) − κ^V ẋ, so at rest a force f at the
//! tool moves it by δ = f/(m_T κ) along a direction of stiffness κ. Given the robot's poses along the task:
//! 1. **m_T** is the mean over poses of the eigenvalues of the translational operational inertia
//!    Λ = (J M⁻¹ Jᵀ)⁻¹ at the controlled point: with m_T ≈ Λ the arm realises x̂̈ (its acceleration is
//!    Λ⁻¹ m_T x̂̈), so the reproduction keeps the demonstrations' pace. On the WAM the eigenvalues run from
//!    0.3 to 5.3 kg over the two tasks' poses, mean 1.62 kg: m_T = 1.6 kg.
//! 2. **f_max** is at most half the force capacity F_cap, the smallest over poses and directions of the
//!    largest force the joints can exert at the controlled point without leaving their effort limits, gravity
//!    included: the other half is left for gravity changes, the motion and the orientation moment. On the
//!    WAM F_cap = 67.8 N (the ironing poses, limited by the elbow), so the f_max of docs/method.md §2.3 = 30 N fits.
//! 3. **κ_max** holds the full repulsion within `hold` (1 cm: half the 2 cm a task must end within):
//!    κ_max = f_max/(m_T·hold).
//! 4. **κ_min** lets the full repulsion through by `yield_distance` (15 cm: more than a head's radius and
//!    σ_d/2, so a compliant phase clears the user's head): κ_min = f_max/(m_T·yield_distance).
//!
//! 5. **κ^V**, the reproduction's damping, stays the specification's 20/s. [`TaskSizing::damping`] gives
//!    the damping critical at the softest stiffness, 2√κ_min (the authors' 20 for their κ_min = 100), which
//!    docs/method.md §5.4 measures against it: on the Panda (κ_min = 38/s², ζ = 1.6 at κ^V = 20) it brings
//!    the ironing within 2 cm of its goal but weakens claim 4.
//!
//! The ratio κ_max/κ_min = yield/hold = 15 is what lets the learned stiffness shape the robot's response:
//! the paper's 2-D example used [100, 200], a ratio of 2, under which an early user can deflect the movement
//! at most twice as far as a late one. [`WAM`] holds the WAM's numbers, rounded; the workspace test
//! `tests/sizing.rs` derives them again from `models/wam7.urdf` and the tasks' poses.

use crate::{RobotData, RobotModel, crba, jacobian, kinematics, rnea};
use nalgebra::{DMatrix, Matrix3, Point3, Vector3};

/// How far the stiffest phase may yield to the full repulsion \[m\].
pub const HOLD_DISTANCE: f64 = 0.01;
/// How far the softest phase yields to the full repulsion \[m\].
pub const YIELD_DISTANCE: f64 = 0.15;

/// The gains a task uses on a robot.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TaskSizing {
    /// m_T \[kg\].
    pub virtual_mass: f64,
    /// f_max \[N\].
    pub max_repulsion: f64,
    /// κ_min [1/s²].
    pub stiffness_min: f64,
    /// κ_max [1/s²].
    pub stiffness_max: f64,
}

/// The WAM's sizing for the tray and ironing tasks (derived as the module docs say, rounded).
pub const WAM: TaskSizing = TaskSizing {
    virtual_mass: 1.6,
    max_repulsion: 30.0,
    // f_max/(m_T·0.15 m) and f_max/(m_T·0.01 m).
    stiffness_min: 125.0,
    stiffness_max: 1875.0,
};

/// The Franka Emika Panda's sizing for the same tasks (`models/panda.urdf`, derived as the module docs
/// say, rounded; `tests/sizing.rs` derives them again). Its Λ eigenvalues run from 2.2 to 11.5 kg over the
/// tasks' poses, mean 5.28 kg: m_T = 5.3 kg (heavier than the WAM's 1.6 kg, mostly Menagerie's 0.1 kg·m²
/// armature on the wrist). F_cap = 60.7 N (the ironing poses), so the WAM's f_max = 30 N fits again.
pub const PANDA: TaskSizing = TaskSizing {
    virtual_mass: 5.3,
    max_repulsion: 30.0,
    // f_max/(m_T·0.15 m) = 37.7/s² and f_max/(m_T·0.01 m) = 566.0/s².
    stiffness_min: 30.0 / 5.3 / YIELD_DISTANCE,
    stiffness_max: 30.0 / 5.3 / HOLD_DISTANCE,
};

/// The Franka Research 3's sizing for the same tasks (`models/fr3.urdf`, derived as the module docs say,
/// rounded; `tests/sizing.rs` derives them again). Its Λ eigenvalues run from 2.2 to 12.4 kg over the
/// tasks' poses, mean 5.56 kg: m_T = 5.6 kg (Menagerie's FR3 armature, 0.195 kg·m² on J1-J4, is heavier
/// than the Panda's 0.1). F_cap = 61.1 N (the ironing poses), so f_max = 30 N fits again.
pub const FR3: TaskSizing = TaskSizing {
    virtual_mass: 5.6,
    max_repulsion: 30.0,
    // f_max/(m_T·0.15 m) = 35.7/s² and f_max/(m_T·0.01 m) = 535.7/s².
    stiffness_min: 30.0 / 5.6 / YIELD_DISTANCE,
    stiffness_max: 30.0 / 5.6 / HOLD_DISTANCE,
};

impl TaskSizing {
    /// 2√κ_min \[1/s\]: the κ^V under which the reproduction x̂̈ = K̂(μ − x) − κ^V ẋ is critically damped
    /// at the softest learned stiffness (step 5 of the module docs; 20 for the authors' κ_min = 100). Not
    /// the default: `tact sensitivity --vary kv=<this>` measures it.
    pub fn damping(&self) -> f64 {
        2.0 * self.stiffness_min.sqrt()
    }

    /// Steps 3 and 4 of the derivation from m_T and f_max.
    pub fn from_mass_and_force(virtual_mass: f64, max_repulsion: f64) -> Self {
        let unit = max_repulsion / virtual_mass;
        TaskSizing {
            virtual_mass,
            max_repulsion,
            stiffness_min: unit / YIELD_DISTANCE,
            stiffness_max: unit / HOLD_DISTANCE,
        }
    }
}

/// The translational operational-space inertia Λ = (J M⁻¹ Jᵀ)⁻¹ at `point` (in `link`'s frame) at `q`, M with
/// armature. `None` where J M⁻¹ Jᵀ is singular (the point cannot move in some direction).
pub fn operational_inertia(
    robot: &RobotModel,
    data: &mut RobotData,
    q: &[f64],
    link: usize,
    point: &Point3<f64>,
) -> Option<Matrix3<f64>> {
    mobility(robot, data, q, link, point)?.try_inverse()
}

/// J M⁻¹ Jᵀ, the translational mobility at `point` (in `link`'s frame) at `q`: Λ's inverse. `None` when
/// M is not positive definite.
fn mobility(
    robot: &RobotModel,
    data: &mut RobotData,
    q: &[f64],
    link: usize,
    point: &Point3<f64>,
) -> Option<Matrix3<f64>> {
    let n = robot.dof_count();
    let mass = crba::mass_matrix(robot, data, q).clone();
    let mut jac = DMatrix::zeros(6, n);
    jacobian::jacobian_at_point(robot, data, link, point, &mut jac);
    let jv = jac.rows(0, 3).into_owned();
    let chol = mass.cholesky()?;
    let minv_jt = chol.solve(&jv.transpose());
    let a = &jv * minv_jt;
    Some(Matrix3::from_iterator(a.iter().copied()))
}

/// The largest force the joints can exert at `point` along `direction` at `q`, holding gravity, without any
/// joint leaving its effort limit: max F with |g_i + F (Jᵀu)_i| ≤ τ_max,i for every joint \[N\]. Zero when
/// gravity alone exceeds a limit.
pub fn force_capacity(
    robot: &RobotModel,
    data: &mut RobotData,
    q: &[f64],
    link: usize,
    point: &Point3<f64>,
    direction: &Vector3<f64>,
) -> f64 {
    let n = robot.dof_count();
    kinematics::forward_kinematics(robot, data, q);
    let gravity = rnea::gravity_torques(robot, data, q).clone();
    let mut jac = DMatrix::zeros(6, n);
    jacobian::jacobian_at_point(robot, data, link, point, &mut jac);
    let u = direction.normalize();
    let mut capacity = f64::INFINITY;
    for i in 0..n {
        let lever: f64 = (0..3).map(|k| jac[(k, i)] * u[k]).sum();
        let limit = robot.limits()[i].effort;
        let room = if lever > 0.0 {
            limit - gravity[i]
        } else {
            limit + gravity[i]
        };
        if lever.abs() > 1e-12 {
            capacity = capacity.min(room.max(0.0) / lever.abs());
        }
    }
    capacity
}

/// What [`measure`] finds at a robot's poses: the mean eigenvalue of Λ and the force capacity F_cap.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Measured {
    /// The mean over poses of the eigenvalues of Λ at the controlled point \[kg\].
    pub mean_inertia: f64,
    /// The smallest and largest eigenvalue of Λ over the poses \[kg\].
    pub inertia_range: (f64, f64),
    /// F_cap: the smallest over poses and 26 directions (the axes, the face diagonals and the corners
    /// of a cube) of [`force_capacity`] \[N\].
    pub force_capacity: f64,
}

/// Steps 1 and 2 of the derivation at `poses`: Λ's eigenvalues and F_cap at the controlled point
/// `point` of `link`. Where Λ is singular (a planar arm's tool cannot move out of its plane) the
/// eigenvalues are those of the directions the point can move in: 1/λ for the eigenvalues λ of
/// J M⁻¹ Jᵀ above 10⁻⁹ of the largest. `None` when there is no pose or the point cannot move at all.
pub fn measure(
    robot: &RobotModel,
    data: &mut RobotData,
    link: usize,
    point: &Point3<f64>,
    poses: &[Vec<f64>],
) -> Option<Measured> {
    let mut directions = Vec::with_capacity(26);
    for x in -1..=1 {
        for y in -1..=1 {
            for z in -1..=1 {
                if (x, y, z) != (0, 0, 0) {
                    directions.push(Vector3::new(x as f64, y as f64, z as f64));
                }
            }
        }
    }
    let (mut sum, mut count) = (0.0, 0usize);
    let (mut lo, mut hi, mut capacity) = (f64::INFINITY, 0.0f64, f64::INFINITY);
    for q in poses {
        let eigen: Vec<f64> = match operational_inertia(robot, data, q, link, point) {
            Some(lambda) => lambda
                .symmetric_eigen()
                .eigenvalues
                .iter()
                .copied()
                .collect(),
            None => reachable_inertias(robot, data, q, link, point),
        };
        sum += eigen.iter().sum::<f64>();
        count += eigen.len();
        for e in eigen {
            lo = lo.min(e);
            hi = hi.max(e);
        }
        for u in &directions {
            capacity = capacity.min(force_capacity(robot, data, q, link, point, u));
        }
    }
    (count > 0).then(|| Measured {
        mean_inertia: sum / count as f64,
        inertia_range: (lo, hi),
        force_capacity: capacity,
    })
}

/// The inertias 1/λ along the directions `point` can move in at `q`: λ the eigenvalues of J M⁻¹ Jᵀ
/// above 10⁻⁹ of the largest (none when M is not positive definite or the point cannot move).
fn reachable_inertias(
    robot: &RobotModel,
    data: &mut RobotData,
    q: &[f64],
    link: usize,
    point: &Point3<f64>,
) -> Vec<f64> {
    let Some(a) = mobility(robot, data, q, link, point) else {
        return Vec::new();
    };
    let eigen = a.symmetric_eigen().eigenvalues;
    let largest = eigen.iter().copied().fold(0.0f64, f64::max);
    eigen
        .iter()
        .filter(|&&l| largest > 0.0 && l > 1e-9 * largest)
        .map(|l| 1.0 / l)
        .collect()
}

/// The sizing of the derivation at `poses`, for a robot that has none of its own: m_T the mean
/// eigenvalue of Λ (to 0.1 kg), f_max the [`WAM`]'s 30 N where half of F_cap allows it and half of F_cap
/// where it does not, and the range from them (steps 3 and 4). `None` as for [`measure`], or when F_cap is
/// 0 (gravity alone exceeds a joint's effort somewhere).
pub fn derive(
    robot: &RobotModel,
    data: &mut RobotData,
    link: usize,
    point: &Point3<f64>,
    poses: &[Vec<f64>],
) -> Option<TaskSizing> {
    let m = measure(robot, data, link, point, poses)?;
    let virtual_mass = ((m.mean_inertia * 10.0).round() / 10.0).max(0.1);
    let max_repulsion = WAM.max_repulsion.min(0.5 * m.force_capacity);
    (max_repulsion > 0.0 && max_repulsion.is_finite())
        .then(|| TaskSizing::from_mass_and_force(virtual_mass, max_repulsion))
}
