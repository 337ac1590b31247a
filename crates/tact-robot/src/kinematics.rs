//! Forward kinematics: link poses, and link velocities with the q̈ = 0 accelerations behind J̇q̇.
use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};

use crate::data::RobotData;
use crate::model::{JointKind, RobotModel};

/// The motion of one joint at position `q`, as a pose of the child in the joint frame.
fn joint_motion(kind: &JointKind, q: f64) -> Isometry3<f64> {
    match kind {
        JointKind::Revolute { axis } => Isometry3::from_parts(
            Translation3::identity(),
            UnitQuaternion::from_axis_angle(axis, q),
        ),
        JointKind::Prismatic { axis } => Isometry3::from_parts(
            Translation3::from(axis.into_inner() * q),
            UnitQuaternion::identity(),
        ),
        JointKind::Fixed => Isometry3::identity(),
    }
}

/// Poses of every link at configuration `q` (length n). Writes `data`'s link poses.
pub fn forward_kinematics(model: &RobotModel, data: &mut RobotData, q: &[f64]) {
    data.world_stage_valid = false;
    for (i, link) in model.links.iter().enumerate() {
        let Some(parent) = link.parent else {
            data.link_in_parent[i] = Isometry3::identity();
            data.link_in_world[i] = Isometry3::identity();
            continue;
        };
        let qi = link.dof.map_or(0.0, |d| q[d]);
        let local = link.joint_in_parent * joint_motion(&link.joint, qi);
        data.link_in_parent[i] = local;
        data.link_in_world[i] = data.link_in_world[parent] * local;
    }
}

/// Poses, velocities and q̈ = 0 accelerations (without gravity) of every link at (q, q̇).
///
/// After this call [`link_velocity`] and [`crate::jacobian::point_bias_acceleration`] can be used.
pub fn forward_velocities(model: &RobotModel, data: &mut RobotData, q: &[f64], qd: &[f64]) {
    forward_kinematics(model, data, q);
    for (i, link) in model.links.iter().enumerate() {
        let Some(p) = link.parent else {
            data.angular_velocity[i] = Vector3::zeros();
            data.linear_velocity[i] = Vector3::zeros();
            data.bias_angular_acceleration[i] = Vector3::zeros();
            data.bias_linear_acceleration[i] = Vector3::zeros();
            continue;
        };
        let (s_w, s_v, rate) = joint_rates(link, qd);
        let x = data.link_in_parent[i];
        let r_t = x.rotation.inverse();
        let t = x.translation.vector;
        let (w_p, v_p) = (data.angular_velocity[p], data.linear_velocity[p]);
        let (al_p, a_p) = (
            data.bias_angular_acceleration[p],
            data.bias_linear_acceleration[p],
        );
        let w_from_parent = r_t * w_p;
        data.angular_velocity[i] = w_from_parent + s_w * rate;
        data.linear_velocity[i] = r_t * (v_p + w_p.cross(&t)) + s_v * rate;
        data.bias_angular_acceleration[i] = r_t * al_p + w_from_parent.cross(&(s_w * rate));
        data.bias_linear_acceleration[i] = r_t * (a_p + al_p.cross(&t) + w_p.cross(&w_p.cross(&t)))
            + 2.0 * w_from_parent.cross(&(s_v * rate));
    }
}

/// (angular axis, linear axis, q̇) of a link's joint; zeros for a fixed joint.
pub(crate) fn joint_rates(
    link: &crate::model::Link,
    qd: &[f64],
) -> (Vector3<f64>, Vector3<f64>, f64) {
    match (link.joint.motion(), link.dof) {
        (Some((w, v)), Some(d)) => (w, v, qd[d]),
        _ => (Vector3::zeros(), Vector3::zeros(), 0.0),
    }
}

/// Angular and linear velocity of link `link`'s origin, in the world frame, from the last
/// [`forward_velocities`] call.
pub fn link_velocity(data: &RobotData, link: usize) -> (Vector3<f64>, Vector3<f64>) {
    let r = data.link_in_world[link].rotation;
    (
        r * data.angular_velocity[link],
        r * data.linear_velocity[link],
    )
}
