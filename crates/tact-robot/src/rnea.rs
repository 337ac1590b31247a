//! Recursive Newton-Euler inverse dynamics with external wrenches (the form of control mode (a)), the
//! bias forces h(q, q̇) and the gravity torques g(q).
//!
//! Classical Newton-Euler in world coordinates, as MuJoCo does after its position stage: the joint
//! axes, origin offsets and inertias are already in the world frame
//! ([`crate::kinematics::forward_kinematics`] and the position stage), so the recursions have no
//! frame changes. After [`crate::kinematics::forward_velocities`], [`rnea_with_kinematics`] and
//! [`bias_forces_with_kinematics`] also reuse the velocity pass and the inertial wrenches at q̈ = 0,
//! which a control cycle needs several times (mode (a)'s torque, mode (b)'s h).
use nalgebra::{DVector, Vector3};

use crate::data::{PassLink, RobotData};
use crate::kinematics::{forward_kinematics, position_stage};
use crate::model::{Motion, NONE, RobotModel};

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
    forward_kinematics(model, data, q);
    rnea_at_current_kinematics(model, data, qd, qdd)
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
    full_pass(model, data, qd, None, false);
    data.bias_forces.copy_from(&data.tau);
    &data.bias_forces
}

/// g(q): the torques that hold the robot still against gravity.
pub fn gravity_torques<'a>(
    model: &RobotModel,
    data: &'a mut RobotData,
    q: &[f64],
) -> &'a DVector<f64> {
    forward_kinematics(model, data, q);
    position_stage(data);
    // At rest every link origin accelerates at −gravity (the base's acceleration) and nothing turns.
    let up = -model.gravity;
    for &i in &data.dynamic {
        let c = &data.links[i];
        let l = &mut data.pass[i];
        (l.force, l.moment) = if c.mass > 0.0 {
            let f = up * c.mass;
            (f, data.inertial[i].com.cross(&f))
        } else {
            (Vector3::zeros(), Vector3::zeros())
        };
    }
    backward(model, data, None);
    data.gravity_torques.copy_from(&data.tau);
    &data.gravity_torques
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
    full_pass(model, data, qd, Some(qdd), true);
    &data.tau
}

/// RNEA at the (q, q̇) of the last [`crate::kinematics::forward_velocities`] call, with `qdd` (length
/// n) and the external wrenches set in `data`: the same torques as [`rnea`], without repeating the
/// kinematics or the velocity pass (the inertial wrenches at q̈ = 0 are computed by the first call
/// after the kinematics and reused; a q̈ ≠ 0 adds a pass over accelerations only).
///
/// # Panics
/// If no [`crate::kinematics::forward_velocities`] call preceded it (since the last
/// [`forward_kinematics`]).
pub fn rnea_with_kinematics<'a>(
    model: &RobotModel,
    data: &'a mut RobotData,
    qdd: &[f64],
) -> &'a DVector<f64> {
    bias_wrenches(model, data);
    let moving = qdd.iter().any(|&v| v != 0.0);
    if moving {
        data.pass[0].angular_acceleration = Vector3::zeros();
        data.pass[0].acceleration = Vector3::zeros();
    }
    for &i in &data.dynamic {
        let c = &data.links[i];
        let inertial = &data.inertial[i];
        let (mut f, mut n) = data.bias_wrench[i];
        if moving {
            // The accelerations that q̈ adds (the velocity terms are in the bias wrench).
            let parent = &data.pass[c.parent];
            let fr = &data.frames[i];
            let mut alpha = parent.angular_acceleration;
            let mut a = parent.acceleration + alpha.cross(&fr.from_parent);
            match c.motion {
                Motion::Revolute => alpha += fr.axis * qdd[c.dof],
                Motion::Prismatic => a += fr.axis * qdd[c.dof],
                Motion::Fixed => {}
            }
            if c.mass > 0.0 {
                let df = c.mass * (a + alpha.cross(&inertial.com_offset));
                f += df;
                n += inertial.inertia * alpha + inertial.com.cross(&df);
            }
            let l = &mut data.pass[i];
            l.angular_acceleration = alpha;
            l.acceleration = a;
        }
        let ext = &data.external[i];
        let l = &mut data.pass[i];
        l.force = f - ext.force;
        l.moment = n - (ext.torque + inertial.com.cross(&ext.force));
    }
    passive_external_wrenches(data);
    backward(model, data, Some(qdd));
    &data.tau
}

/// h(q, q̇) at the (q, q̇) of the last [`crate::kinematics::forward_velocities`] call (the same as
/// [`bias_forces`], from the kinematics already computed). Kept in `data` ([`RobotData::bias_forces`]).
///
/// # Panics
/// If no [`crate::kinematics::forward_velocities`] call preceded it (since the last
/// [`forward_kinematics`]).
pub fn bias_forces_with_kinematics<'a>(
    model: &RobotModel,
    data: &'a mut RobotData,
) -> &'a DVector<f64> {
    bias_wrenches(model, data);
    for &i in &data.dynamic {
        (data.pass[i].force, data.pass[i].moment) = data.bias_wrench[i];
    }
    backward(model, data, None);
    data.bias_forces.copy_from(&data.tau);
    &data.bias_forces
}

/// Force and moment about O of a link with mass `mass`, centre of mass `x_c` at the offset `c` from
/// its origin, and world inertia `ic`, whose origin moves with (ω, α, a).
#[inline(always)]
fn inertial_wrench(
    mass: f64,
    inertial: &crate::data::Inertial,
    w: &Vector3<f64>,
    alpha: &Vector3<f64>,
    a: &Vector3<f64>,
) -> (Vector3<f64>, Vector3<f64>) {
    let (c, ic) = (&inertial.com_offset, &inertial.inertia);
    let force = mass * (a + alpha.cross(c) + w.cross(&w.cross(c)));
    let moment = ic * alpha + w.cross(&(ic * w)) + inertial.com.cross(&force);
    (force, moment)
}

/// The inertial wrenches at q̈ = 0 with gravity, from the velocity stage (once per kinematics call).
fn bias_wrenches(model: &RobotModel, data: &mut RobotData) {
    assert!(
        data.velocity_stage_valid,
        "tact-robot: the *_with_kinematics dynamics need a forward_velocities call first"
    );
    if data.bias_wrench_valid {
        return;
    }
    position_stage(data);
    let down = model.gravity;
    for &i in &data.dynamic {
        let c = &data.links[i];
        data.bias_wrench[i] = if c.mass > 0.0 {
            let m = &data.motion[i];
            inertial_wrench(
                c.mass,
                &data.inertial[i],
                &m.angular_velocity,
                &m.angular_acceleration,
                &(m.acceleration - down),
            )
        } else {
            (Vector3::zeros(), Vector3::zeros())
        };
    }
    data.bias_wrench_valid = true;
}

/// h(q, q̇) − Σ_k J_kᵀ w_k into `data.tau`: the RNEA at q̈ = 0 with the external wrenches, from the
/// kinematics already computed at q (forward dynamics' right-hand side).
pub(crate) fn bias_with_external(model: &RobotModel, data: &mut RobotData, qd: &[f64]) {
    full_pass(model, data, qd, None, true);
}

/// Velocities, accelerations and inertial wrenches of every link (minus the external wrenches when
/// `external`) at q̇ and q̈ (zero when `None`), with gravity; then the backward pass into `data.tau`.
fn full_pass(
    model: &RobotModel,
    data: &mut RobotData,
    qd: &[f64],
    qdd: Option<&[f64]>,
    external: bool,
) {
    position_stage(data);
    // Gravity enters as an upward acceleration of the base.
    data.pass[0] = PassLink {
        acceleration: -model.gravity,
        ..PassLink::default()
    };
    for &i in &data.dynamic {
        let c = &data.links[i];
        let parent = &data.pass[c.parent];
        let (w_p, al_p) = (parent.angular_velocity, parent.angular_acceleration);
        let fr = &data.frames[i];
        let r = fr.from_parent;
        let mut w = w_p;
        let mut alpha = al_p;
        let mut a = parent.acceleration + al_p.cross(&r) + w_p.cross(&w_p.cross(&r));
        let acc = qdd.map_or(0.0, |qdd| if c.dof == NONE { 0.0 } else { qdd[c.dof] });
        match c.motion {
            Motion::Revolute => {
                let zq = fr.axis * qd[c.dof];
                w += zq;
                alpha += fr.axis * acc + w_p.cross(&zq);
            }
            Motion::Prismatic => {
                a += fr.axis * acc + 2.0 * w_p.cross(&(fr.axis * qd[c.dof]));
            }
            Motion::Fixed => {}
        }
        let inertial = &data.inertial[i];
        let (mut f, mut n) = if c.mass > 0.0 {
            inertial_wrench(c.mass, inertial, &w, &alpha, &a)
        } else {
            (Vector3::zeros(), Vector3::zeros())
        };
        if external {
            let ext = &data.external[i];
            f -= ext.force;
            n -= ext.torque + inertial.com.cross(&ext.force);
        }
        data.pass[i] = PassLink {
            angular_velocity: w,
            angular_acceleration: alpha,
            acceleration: a,
            force: f,
            moment: n,
        };
    }
    if external {
        passive_external_wrenches(data);
    }
    backward(model, data, qdd);
}

/// The external wrenches on the links that the passes skip (massless leaves such as the tool
/// frame), added to their nearest moving ancestor: about O, no transport is needed.
fn passive_external_wrenches(data: &mut RobotData) {
    for &(k, a) in &data.passive {
        let ext = &data.external[k];
        let x =
            data.link_in_world[k].translation.vector + data.frames[k].rotation * data.links[k].com;
        let l = &mut data.pass[a];
        l.force -= ext.force;
        l.moment -= ext.torque + x.cross(&ext.force);
    }
}

/// The backward pass over the forces and moments about O in `data.pass`: each subtree's wrench is
/// the sum of its links' (no transport, so the pass is a chain of additions), each joint's torque the
/// subtree's moment about the joint, τ = z · (N − p × F) (plus the armature's, for q̈), into
/// `data.tau`.
fn backward(model: &RobotModel, data: &mut RobotData, qdd: Option<&[f64]>) {
    for &i in data.dynamic.iter().rev() {
        let c = &data.links[i];
        let me = data.pass[i];
        if c.dof != NONE {
            let axis = &data.frames[i].axis;
            let along = match c.motion {
                Motion::Revolute => {
                    let p = &data.link_in_world[i].translation.vector;
                    axis.dot(&(me.moment - p.cross(&me.force)))
                }
                Motion::Prismatic => axis.dot(&me.force),
                Motion::Fixed => 0.0,
            };
            let armature = qdd.map_or(0.0, |qdd| model.armature[c.dof] * qdd[c.dof]);
            data.tau[c.dof] = along + armature;
        }
        // The root has no joint: what reaches it is not needed.
        let p = c.parent;
        if data.links[p].parent != NONE {
            let parent = &mut data.pass[p];
            parent.force += me.force;
            parent.moment += me.moment;
        }
    }
}
