//! World-frame Jacobians of points on links, and the J̇q̇ term of a point.
use nalgebra::{DMatrix, Point3, Vector3};

use crate::data::RobotData;
use crate::model::{JointKind, RobotModel};

/// Writes the 6×n world-frame Jacobian of the point `point_in_link` (in link `link`'s frame) into
/// `jacobian`: rows 0-2 map q̇ to the point's linear velocity, rows 3-5 to the link's angular velocity.
/// Needs the link poses of a [`crate::kinematics::forward_kinematics`] call. `jacobian` must be 6×n.
pub fn jacobian_at_point(
    model: &RobotModel,
    data: &RobotData,
    link: usize,
    point_in_link: &Point3<f64>,
    jacobian: &mut DMatrix<f64>,
) {
    jacobian.fill(0.0);
    let point = data.link_in_world[link] * point_in_link;
    let mut k = Some(link);
    while let Some(i) = k {
        let l = &model.links[i];
        if let Some(d) = l.dof {
            let frame = &data.link_in_world[i];
            match l.joint {
                JointKind::Revolute { axis } => {
                    let z = frame.rotation * axis.into_inner();
                    let lin = z.cross(&(point - Point3::from(frame.translation.vector)));
                    set_column(jacobian, d, &lin, &z);
                }
                JointKind::Prismatic { axis } => {
                    let z = frame.rotation * axis.into_inner();
                    set_column(jacobian, d, &z, &Vector3::zeros());
                }
                JointKind::Fixed => {}
            }
        }
        k = l.parent;
    }
}

fn set_column(
    jacobian: &mut DMatrix<f64>,
    col: usize,
    linear: &Vector3<f64>,
    angular: &Vector3<f64>,
) {
    for r in 0..3 {
        jacobian[(r, col)] = linear[r];
        jacobian[(r + 3, col)] = angular[r];
    }
}

/// J̇q̇ of the point `point_in_link` on link `link`: its linear acceleration and the link's angular
/// acceleration when q̈ = 0, in the world frame, as (linear, angular). Needs a
/// [`crate::kinematics::forward_velocities`] call.
pub fn point_bias_acceleration(
    data: &RobotData,
    link: usize,
    point_in_link: &Point3<f64>,
) -> (Vector3<f64>, Vector3<f64>) {
    let r = point_in_link.coords;
    let w = data.angular_velocity[link];
    let alpha = data.bias_angular_acceleration[link];
    let a = data.bias_linear_acceleration[link] + alpha.cross(&r) + w.cross(&w.cross(&r));
    let rot = data.link_in_world[link].rotation;
    (rot * a, rot * alpha)
}

/// Linear velocity of the point `point_in_link` on link `link` in the world frame. Needs a
/// [`crate::kinematics::forward_velocities`] call.
pub fn point_velocity(data: &RobotData, link: usize, point_in_link: &Point3<f64>) -> Vector3<f64> {
    let v = data.linear_velocity[link] + data.angular_velocity[link].cross(&point_in_link.coords);
    data.link_in_world[link].rotation * v
}
