//! Recursive Newton-Euler inverse dynamics with external wrenches (the form of control mode (a)), the
//! bias forces h(q, q̇) and the gravity torques g(q).
use nalgebra::{DVector, Vector3};

use crate::data::RobotData;
use crate::kinematics::forward_kinematics;
use crate::model::{JointKind, RobotModel};

/// τ = M(q)q̈ + h(q, q̇) − Σ_k J_kᵀ w_k, where w_k are the external wrenches set in `data` (applied by
/// the environment to link k, about its centre of mass, world frame) and M includes the armature.
///
/// Returns the torques, also kept in `data`. `q`, `qd` and `qdd` have length n.
pub fn rnea<'a>(
    model: &RobotModel,
    data: &'a mut RobotData,
    q: &[f64],
    qd: &[f64],
    qdd: &[f64],
) -> &'a DVector<f64> {
    run(model, data, q, qd, qdd, true, true);
    &data.tau
}

/// h(q, q̇): Coriolis, centrifugal and gravity torques (τ for q̈ = 0 and no external wrench).
pub fn bias_forces<'a>(
    model: &RobotModel,
    data: &'a mut RobotData,
    q: &[f64],
    qd: &[f64],
) -> &'a DVector<f64> {
    let zeros = std::mem::take(&mut data.zeros);
    run(model, data, q, qd, zeros.as_slice(), true, false);
    data.zeros = zeros;
    data.bias_forces.copy_from(&data.tau);
    &data.bias_forces
}

/// g(q): the torques that hold the robot still against gravity.
pub fn gravity_torques<'a>(
    model: &RobotModel,
    data: &'a mut RobotData,
    q: &[f64],
) -> &'a DVector<f64> {
    let zeros = std::mem::take(&mut data.zeros);
    run(
        model,
        data,
        q,
        zeros.as_slice(),
        zeros.as_slice(),
        true,
        false,
    );
    data.zeros = zeros;
    data.gravity_torques.copy_from(&data.tau);
    &data.gravity_torques
}

fn run(
    model: &RobotModel,
    data: &mut RobotData,
    q: &[f64],
    qd: &[f64],
    qdd: &[f64],
    gravity: bool,
    external: bool,
) {
    forward_kinematics(model, data, q);
    rnea_from_kinematics(model, data, qd, qdd, gravity, external);
}

/// RNEA from link poses that a [`forward_kinematics`] call at the same q has already computed (a control
/// loop that needed the poses anyway saves that work). Torques as in [`rnea`], kept in `data`.
pub fn rnea_at_current_kinematics<'a>(
    model: &RobotModel,
    data: &'a mut RobotData,
    qd: &[f64],
    qdd: &[f64],
) -> &'a DVector<f64> {
    rnea_from_kinematics(model, data, qd, qdd, true, true);
    &data.tau
}

fn rnea_from_kinematics(
    model: &RobotModel,
    data: &mut RobotData,
    qd: &[f64],
    qdd: &[f64],
    gravity: bool,
    external: bool,
) {
    // Gravity enters as an upward acceleration of the base.
    let base_acceleration = if gravity {
        -model.gravity
    } else {
        Vector3::zeros()
    };
    for (i, link) in model.links.iter().enumerate() {
        let Some(p) = link.parent else {
            data.angular_velocity[i] = Vector3::zeros();
            data.linear_velocity[i] = Vector3::zeros();
            data.angular_acceleration[i] = Vector3::zeros();
            data.linear_acceleration[i] = base_acceleration;
            own_forces(model, data, i, external);
            continue;
        };
        let r = &data.rotation_in_parent[i];
        let t = data.link_in_parent[i].translation.vector;
        let (w_p, v_p) = (data.angular_velocity[p], data.linear_velocity[p]);
        let (al_p, a_p) = (data.angular_acceleration[p], data.linear_acceleration[p]);
        let w_from_parent = r.tr_mul(&w_p);
        let mut w = w_from_parent;
        let mut v = r.tr_mul(&(v_p + w_p.cross(&t)));
        let mut alpha = r.tr_mul(&al_p);
        let mut a = r.tr_mul(&(a_p + al_p.cross(&t) + w_p.cross(&w_p.cross(&t))));
        if let Some(d) = link.dof {
            let (rate, acc) = (qd[d], qdd[d]);
            match link.joint {
                JointKind::Revolute { axis } => {
                    let s = axis.into_inner();
                    w += s * rate;
                    alpha += s * acc + w_from_parent.cross(&(s * rate));
                }
                JointKind::Prismatic { axis } => {
                    let s = axis.into_inner();
                    v += s * rate;
                    a += s * acc + 2.0 * w_from_parent.cross(&(s * rate));
                }
                JointKind::Fixed => {}
            }
        }
        data.angular_velocity[i] = w;
        data.linear_velocity[i] = v;
        data.angular_acceleration[i] = alpha;
        data.linear_acceleration[i] = a;
        own_forces(model, data, i, external);
    }
    for i in (0..model.links.len()).rev() {
        let link = &model.links[i];
        if let Some(d) = link.dof {
            let along = match link.joint {
                JointKind::Revolute { axis } => axis.dot(&data.link_moment[i]),
                JointKind::Prismatic { axis } => axis.dot(&data.link_force[i]),
                JointKind::Fixed => 0.0,
            };
            data.tau[d] = along + model.armature[d] * qdd[d];
        }
        if let Some(p) = link.parent {
            let r = &data.rotation_in_parent[i];
            let f = r * data.link_force[i];
            let n = r * data.link_moment[i] + data.link_in_parent[i].translation.vector.cross(&f);
            data.link_force[p] += f;
            data.link_moment[p] += n;
        }
    }
}

/// The force and moment (about the link origin, link frame) that link i needs for its own motion, less
/// the external wrench on it.
fn own_forces(model: &RobotModel, data: &mut RobotData, i: usize, external: bool) {
    let inertia = &model.links[i].inertia;
    let c = inertia.com;
    let w = data.angular_velocity[i];
    let alpha = data.angular_acceleration[i];
    let a_com = data.linear_acceleration[i] + alpha.cross(&c) + w.cross(&w.cross(&c));
    let force = inertia.mass * a_com;
    let ic = &inertia.inertia_about_com;
    let moment_com = ic * alpha + w.cross(&(ic * w));
    let mut f = force;
    let mut n = moment_com + c.cross(&force);
    let ext = &data.external[i];
    if external && (ext.force != Vector3::zeros() || ext.torque != Vector3::zeros()) {
        let frame = &data.link_in_world[i];
        let f_ext = frame.rotation.inverse_transform_vector(&ext.force);
        let n_ext = frame.rotation.inverse_transform_vector(&ext.torque) + c.cross(&f_ext);
        f -= f_ext;
        n -= n_ext;
    }
    data.link_force[i] = f;
    data.link_moment[i] = n;
}
