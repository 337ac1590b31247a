//! Forward kinematics: link poses, and link velocities with the q̈ = 0 accelerations behind J̇q̇.
//!
//! Poses are composed as quaternions (a revolute joint's local rotation from one sin/cos of θ/2 and
//! two constants of its fixed transform, precomputed by [`RobotData::new`]), each world rotation
//! turned into a matrix once; the joint axes and the offsets between link origins are kept in world
//! coordinates for the Jacobians and the dynamics, which thus never convert a rotation themselves.
use nalgebra::{Isometry3, Matrix3, Quaternion, Translation3, UnitQuaternion, Vector3};

use crate::data::{LinkMotion, RobotData};
use crate::model::{Axis, Motion, NONE, RobotModel};
use crate::trig::half_angles;

/// The Hamilton product a ⊗ b.
#[inline(always)]
fn product(a: &Quaternion<f64>, b: &Quaternion<f64>) -> Quaternion<f64> {
    Quaternion::new(
        a.w * b.w - a.i * b.i - a.j * b.j - a.k * b.k,
        a.w * b.i + a.i * b.w + a.j * b.k - a.k * b.j,
        a.w * b.j - a.i * b.k + a.j * b.w + a.k * b.i,
        a.w * b.k + a.i * b.j - a.j * b.i + a.k * b.w,
    )
}

/// The rotation matrix of a unit quaternion (w, x, y, z).
#[inline(always)]
fn rotation_matrix(q: &Quaternion<f64>) -> Matrix3<f64> {
    let (w, x, y, z) = (q.w, q.i, q.j, q.k);
    let (x2, y2, z2) = (x + x, y + y, z + z);
    let (xx, yy, zz) = (x * x2, y * y2, z * z2);
    let (xy, xz, yz) = (x * y2, x * z2, y * z2);
    let (wx, wy, wz) = (w * x2, w * y2, w * z2);
    Matrix3::new(
        1.0 - (yy + zz),
        xy - wz,
        xz + wy,
        xy + wz,
        1.0 - (xx + zz),
        yz - wx,
        xz - wy,
        yz + wx,
        1.0 - (xx + yy),
    )
}

/// Poses of every link at configuration `q` (length n). Writes `data`'s link poses, rotation
/// matrices, world joint axes and origin offsets, and marks the dynamics stages of the previous
/// configuration out of date.
pub fn forward_kinematics(model: &RobotModel, data: &mut RobotData, q: &[f64]) {
    debug_assert_eq!(
        data.links.len(),
        model.link_count(),
        "data of another model"
    );
    debug_assert!(q.len() >= model.dof_count());
    data.invalidate_stages();
    // sin and cos of every half angle first, in one vectorised pass.
    let n = data.half_sin.len();
    half_angles(&q[..n], &mut data.half_sin, &mut data.half_cos);
    for i in 0..data.links.len() {
        let c = &data.links[i];
        let p = c.parent;
        if p == NONE {
            data.link_in_world[i] = Isometry3::identity();
            let f = &mut data.frames[i];
            f.rotation = Matrix3::identity();
            f.axis = Vector3::zeros();
            f.from_parent = Vector3::zeros();
            continue;
        }
        let (local_rotation, local_translation) = match c.motion {
            Motion::Revolute => {
                let (s, co) = (data.half_sin[c.dof], data.half_cos[c.dof]);
                (
                    c.fixed_rotation * co + c.fixed_rotation_axis * s,
                    c.fixed_translation,
                )
            }
            Motion::Prismatic => (
                c.fixed_rotation,
                c.fixed_translation + c.axis_in_parent * q[c.dof],
            ),
            Motion::Fixed => (c.fixed_rotation, c.fixed_translation),
        };
        let parent_pose = &data.link_in_world[p];
        let parent_rotation = &data.frames[p].rotation;
        let rotation = product(parent_pose.rotation.quaternion(), &local_rotation);
        let from_parent = parent_rotation * local_translation;
        let origin = parent_pose.translation.vector + from_parent;
        let r = rotation_matrix(&rotation);
        let axis = match c.axis {
            Axis::None => Vector3::zeros(),
            Axis::X => r.column(0).into_owned(),
            Axis::Y => r.column(1).into_owned(),
            Axis::Z => r.column(2).into_owned(),
            Axis::Other(a) => r * a,
        };
        data.link_in_world[i] = Isometry3::from_parts(
            Translation3::from(origin),
            UnitQuaternion::new_unchecked(rotation),
        );
        let f = &mut data.frames[i];
        f.rotation = r;
        f.axis = axis;
        f.from_parent = from_parent;
    }
}

/// Poses, velocities and q̈ = 0 accelerations (without gravity) of every link at (q, q̇): the
/// kinematics of a control cycle, which every later call of the cycle reuses (see
/// [`crate::RobotData`]).
///
/// After this call [`link_velocity`], [`crate::jacobian::point_velocity`],
/// [`crate::jacobian::point_bias_acceleration`], [`crate::rnea::rnea_with_kinematics`] and
/// [`crate::rnea::bias_forces_with_kinematics`] can be used.
pub fn forward_velocities(model: &RobotModel, data: &mut RobotData, q: &[f64], qd: &[f64]) {
    forward_kinematics(model, data, q);
    debug_assert!(qd.len() >= model.dof_count());
    for i in 0..data.links.len() {
        let c = &data.links[i];
        let p = c.parent;
        if p == NONE {
            data.motion[i] = LinkMotion::default();
            continue;
        }
        let parent = data.motion[p];
        let f = &data.frames[i];
        let (w_p, al_p) = (parent.angular_velocity, parent.angular_acceleration);
        let r = f.from_parent;
        let w_r = w_p.cross(&r);
        let mut m = LinkMotion {
            angular_velocity: w_p,
            linear_velocity: parent.linear_velocity + w_r,
            angular_acceleration: al_p,
            acceleration: parent.acceleration + al_p.cross(&r) + w_p.cross(&w_r),
        };
        match c.motion {
            Motion::Revolute => {
                let zq = f.axis * qd[c.dof];
                m.angular_velocity += zq;
                m.angular_acceleration += w_p.cross(&zq);
            }
            Motion::Prismatic => {
                let zq = f.axis * qd[c.dof];
                m.linear_velocity += zq;
                m.acceleration += 2.0 * w_p.cross(&zq);
            }
            Motion::Fixed => {}
        }
        data.motion[i] = m;
    }
    data.velocity_stage_valid = true;
}

/// Angular and linear velocity of link `link`'s origin, in the world frame, from the last
/// [`forward_velocities`] call.
pub fn link_velocity(data: &RobotData, link: usize) -> (Vector3<f64>, Vector3<f64>) {
    let m = &data.motion[link];
    (m.angular_velocity, m.linear_velocity)
}

/// The position stage of the dynamics (like MuJoCo's `mj_comPos`): each link's centre of mass, its
/// offset R c from the link's origin and the inertia R I Rᵀ in world coordinates, once per kinematics call (the first dynamics
/// call after it computes them, the others reuse them).
pub(crate) fn position_stage(data: &mut RobotData) {
    if data.position_stage_valid {
        return;
    }
    data.position_stage_valid = true;
    for &i in &data.dynamic {
        let (c, w) = (&data.links[i], &mut data.inertial[i]);
        let r = &data.frames[i].rotation;
        w.com_offset = r * c.com;
        w.com = data.link_in_world[i].translation.vector + w.com_offset;
        // R I Rᵀ from A = R I: the upper triangle, mirrored (exactly symmetric).
        let a = r * c.inertia;
        let dot = |i: usize, j: usize| {
            a[(i, 0)] * r[(j, 0)] + a[(i, 1)] * r[(j, 1)] + a[(i, 2)] * r[(j, 2)]
        };
        let (xx, yy, zz) = (dot(0, 0), dot(1, 1), dot(2, 2));
        let (xy, xz, yz) = (dot(0, 1), dot(0, 2), dot(1, 2));
        w.inertia = Matrix3::new(xx, xy, xz, xy, yy, yz, xz, yz, zz);
    }
}
