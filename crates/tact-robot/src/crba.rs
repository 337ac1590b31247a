//! The joint-space mass matrix M(q) by the composite rigid body algorithm.
//!
//! In world coordinates about the world origin O, as MuJoCo's `mj_crb` (about a fixed point): every
//! spatial inertia and every motion subspace refers to the same point, so a subtree's composite
//! inertia is a plain sum (10 numbers per link) and M_ij = S_jᵀ (I^c_i S_i) is one 6-vector dot
//! product, with no 6×6 transform anywhere. A revolute joint about the world axis z through the
//! point p has S = (z, p × z), a prismatic one S = (0, z).
use nalgebra::{DMatrix, Vector3};

use crate::data::{BodyInertia, RobotData};
use crate::kinematics::{forward_kinematics, position_stage};
use crate::model::{Motion, NONE, RobotModel};

/// M(q), the n×n joint-space mass matrix, with the armature on its diagonal. Kept in `data`.
pub fn mass_matrix<'a>(model: &RobotModel, data: &'a mut RobotData, q: &[f64]) -> &'a DMatrix<f64> {
    forward_kinematics(model, data, q);
    mass_matrix_at_current_kinematics(model, data)
}

/// M(q) from link poses that a [`forward_kinematics`] (or
/// [`crate::kinematics::forward_velocities`]) call at q has already computed.
pub fn mass_matrix_at_current_kinematics<'a>(
    model: &RobotModel,
    data: &'a mut RobotData,
) -> &'a DMatrix<f64> {
    position_stage(data);
    data.factor_valid = false;
    // Each body's spatial inertia about O: m, h = m x_c and I_O = I_c + m(|x_c|² 1 − x_c x_cᵀ).
    for &i in &data.dynamic {
        let c = &data.links[i];
        let w = &data.inertial[i];
        let x = data.link_in_world[i].translation.vector + w.com_offset;
        let m = c.mass;
        let mut inertia = w.inertia;
        let (mx, my, mz) = (m * x.x, m * x.y, m * x.z);
        let (xx, yy, zz) = (mx * x.x, my * x.y, mz * x.z);
        inertia[(0, 0)] += yy + zz;
        inertia[(1, 1)] += xx + zz;
        inertia[(2, 2)] += xx + yy;
        let (xy, xz, yz) = (mx * x.y, mx * x.z, my * x.z);
        inertia[(0, 1)] -= xy;
        inertia[(1, 0)] -= xy;
        inertia[(0, 2)] -= xz;
        inertia[(2, 0)] -= xz;
        inertia[(1, 2)] -= yz;
        inertia[(2, 1)] -= yz;
        data.composite[i] = BodyInertia {
            mass: m,
            first_moment: Vector3::new(mx, my, mz),
            inertia,
        };
    }
    // Composite inertias: children come after their parents (the root's is not needed).
    for &i in data.dynamic.iter().rev() {
        let p = data.links[i].parent;
        if data.links[p].parent != NONE {
            let child = data.composite[i];
            let parent = &mut data.composite[p];
            parent.mass += child.mass;
            parent.first_moment += child.first_moment;
            parent.inertia += child.inertia;
        }
    }
    // Motion subspaces about O.
    for (s, &l) in data.dof_motion.iter_mut().zip(&data.dof_link) {
        let z = data.frames[l].axis;
        *s = match data.links[l].motion {
            Motion::Prismatic => (Vector3::zeros(), z),
            _ => (z, data.link_in_world[l].translation.vector.cross(&z)),
        };
    }
    let n = data.dof_link.len();
    // Column-major n×n.
    let m = data.mass_matrix.as_mut_slice();
    if data.dof_parent.iter().enumerate().any(|(d, &p)| d > 0 && p != d - 1) {
        // A tree: the entries of dofs on different branches stay zero.
        m.fill(0.0);
    }
    for i in 0..n {
        let ic = &data.composite[data.dof_link[i]];
        let (w, v) = &data.dof_motion[i];
        // F = I^c S: moment about O and force.
        let h = &ic.first_moment;
        let moment = ic.inertia * w + h.cross(v);
        let force = ic.mass * v - h.cross(w);
        m[i * n + i] = w.dot(&moment) + v.dot(&force) + model.armature[i];
        let mut j = data.dof_parent[i];
        while j != NONE {
            let (wj, vj) = &data.dof_motion[j];
            let value = wj.dot(&moment) + vj.dot(&force);
            m[j * n + i] = value;
            m[i * n + j] = value;
            j = data.dof_parent[j];
        }
    }
    &data.mass_matrix
}
