//! World-frame Jacobians of points on links, and the J̇q̇ term of a point.
use nalgebra::{DMatrix, Point3, Vector3};

use crate::data::RobotData;
use crate::model::{Motion, NONE, RobotModel};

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
    debug_assert_eq!(
        data.links.len(),
        model.link_count(),
        "data of another model"
    );
    jacobian.fill(0.0);
    let point = data.point_in_world(link, point_in_link).coords;
    let mut i = link;
    while i != NONE {
        let c = &data.links[i];
        let f = &data.frames[i];
        match c.motion {
            Motion::Revolute => {
                let lin = f
                    .axis
                    .cross(&(point - data.link_in_world[i].translation.vector));
                set_column(jacobian, c.dof, &lin, &f.axis);
            }
            Motion::Prismatic => set_column(jacobian, c.dof, &f.axis, &Vector3::zeros()),
            Motion::Fixed => {}
        }
        i = c.parent;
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
    let r = data.frames[link].rotation * point_in_link.coords;
    let m = &data.motion[link];
    let w = m.angular_velocity;
    let alpha = m.angular_acceleration;
    (
        m.acceleration + alpha.cross(&r) + w.cross(&w.cross(&r)),
        alpha,
    )
}

/// Linear velocity of the point `point_in_link` on link `link` in the world frame. Needs a
/// [`crate::kinematics::forward_velocities`] call.
pub fn point_velocity(data: &RobotData, link: usize, point_in_link: &Point3<f64>) -> Vector3<f64> {
    let r = data.frames[link].rotation * point_in_link.coords;
    let m = &data.motion[link];
    m.linear_velocity + m.angular_velocity.cross(&r)
}
