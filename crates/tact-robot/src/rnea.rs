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
    forward_kinematics(model, data, q);
    bias_forces_at_current_kinematics(model, data, qd)
}

/// h(q, q̇) from link poses that a [`forward_kinematics`] call at q has already computed.
pub fn bias_forces_at_current_kinematics<'a>(
    model: &RobotModel,
    data: &'a mut RobotData,
    qd: &[f64],
) -> &'a DVector<f64> {
    let zeros = std::mem::take(&mut data.zeros);
    rnea_from_kinematics(model, data, qd, zeros.as_slice(), true, false);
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
/// loop that needed the poses anyway saves that work; the world-frame inertias of that configuration
/// are computed by the first dynamics call after it and reused). Torques as in [`rnea`], kept in
/// `data`.
pub fn rnea_at_current_kinematics<'a>(
    model: &RobotModel,
    data: &'a mut RobotData,
    qd: &[f64],
    qdd: &[f64],
) -> &'a DVector<f64> {
    rnea_from_kinematics(model, data, qd, qdd, true, true);
    &data.tau
}

/// The position stage: joint axes, centre-of-mass offsets and inertia tensors in world coordinates,
/// computed once per kinematics call (like MuJoCo's `mj_comPos`).
fn world_quantities(model: &RobotModel, data: &mut RobotData) {
    if data.world_stage_valid {
        return;
    }
    data.world_stage_valid = true;
    for (i, link) in model.links.iter().enumerate() {
        let r = data.link_in_world[i]
            .rotation
            .to_rotation_matrix()
            .into_inner();
        let inertia = &link.inertia;
        let w = &mut data.world[i];
        w.com_offset = r * inertia.com;
        w.inertia = r * inertia.inertia_about_com * r.transpose();
        w.axis = match link.joint {
            JointKind::Revolute { axis } | JointKind::Prismatic { axis } => r * axis.into_inner(),
            JointKind::Fixed => Vector3::zeros(),
        };
        w.from_parent = match link.parent {
            Some(p) => {
                data.link_in_world[i].translation.vector - data.link_in_world[p].translation.vector
            }
            None => Vector3::zeros(),
        };
    }
}

/// Classical Newton-Euler in world coordinates: no frame changes in the recursions, as MuJoCo does
/// after its position stage.
fn rnea_from_kinematics(
    model: &RobotModel,
    data: &mut RobotData,
    qd: &[f64],
    qdd: &[f64],
    gravity: bool,
    external: bool,
) {
    world_quantities(model, data);
    // Gravity enters as an upward acceleration of the base.
    let base_acceleration = if gravity {
        -model.gravity
    } else {
        Vector3::zeros()
    };
    let world = &mut data.world;
    for (i, link) in model.links.iter().enumerate() {
        let (w, alpha, a) = match link.parent {
            None => (Vector3::zeros(), Vector3::zeros(), base_acceleration),
            Some(p) => {
                let parent = &world[p];
                let (w_p, al_p, a_p) = (
                    parent.angular_velocity,
                    parent.angular_acceleration,
                    parent.acceleration,
                );
                let r = world[i].from_parent;
                let mut w = w_p;
                let mut alpha = al_p;
                let mut a = a_p + al_p.cross(&r) + w_p.cross(&w_p.cross(&r));
                if let Some(d) = link.dof {
                    let z = world[i].axis;
                    match link.joint {
                        JointKind::Revolute { .. } => {
                            w += z * qd[d];
                            alpha += z * qdd[d] + w_p.cross(&(z * qd[d]));
                        }
                        JointKind::Prismatic { .. } => {
                            a += z * qdd[d] + 2.0 * w_p.cross(&(z * qd[d]))
                        }
                        JointKind::Fixed => {}
                    }
                }
                (w, alpha, a)
            }
        };
        let mass = link.inertia.mass;
        let me = &mut world[i];
        me.angular_velocity = w;
        me.angular_acceleration = alpha;
        me.acceleration = a;
        let c = me.com_offset;
        let (mut f, mut n) = if mass > 0.0 {
            let ic = &me.inertia;
            let force = mass * (a + alpha.cross(&c) + w.cross(&w.cross(&c)));
            let moment = ic * alpha + w.cross(&(ic * w));
            (force, moment + c.cross(&force))
        } else {
            (Vector3::zeros(), Vector3::zeros())
        };
        if external {
            let ext = &data.external[i];
            f -= ext.force;
            n -= ext.torque + c.cross(&ext.force);
        }
        me.force = f;
        me.moment = n;
    }
    for i in (0..model.links.len()).rev() {
        let link = &model.links[i];
        let me = world[i];
        if let Some(d) = link.dof {
            let along = match link.joint {
                JointKind::Revolute { .. } => me.axis.dot(&me.moment),
                JointKind::Prismatic { .. } => me.axis.dot(&me.force),
                JointKind::Fixed => 0.0,
            };
            data.tau[d] = along + model.armature[d] * qdd[d];
        }
        // The root has no joint: what reaches it is not needed.
        if let Some(p) = link.parent.filter(|&p| model.links[p].parent.is_some()) {
            let parent = &mut world[p];
            parent.force += me.force;
            parent.moment += me.moment + me.from_parent.cross(&me.force);
        }
    }
}
