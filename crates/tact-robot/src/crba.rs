//! The joint-space mass matrix M(q) by the composite rigid body algorithm.
//!
//! In world coordinates about the world origin O, as MuJoCo's `mj_crb` (about a fixed point): every
//! spatial inertia and every motion subspace refers to the same point, so a subtree's composite
//! inertia is a plain sum (10 numbers per link) and M_ij = S_jᵀ (I^c_i S_i) is one 6-vector dot
//! product, with no 6×6 transform anywhere. A revolute joint about the world axis z through the
//! point p has S = (z, p × z), a prismatic one S = (0, z). Each body's spatial inertia about O and
//! the motion subspaces are computed once per kinematics call (as MuJoCo's `mj_comPos` does for its
//! `mj_crb`).
use nalgebra::{DMatrix, Vector3};

use crate::data::RobotData;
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
    spatial_stage(data);
    data.factor_valid = false;
    // Composite inertias: children come after their parents (the root's is not needed).
    for &i in data.dynamic.iter().rev() {
        let p = data.links[i].parent;
        if data.links[p].parent != NONE {
            let child = data.composite[i];
            for (a, b) in data.composite[p].iter_mut().zip(child) {
                *a += b;
            }
        }
    }
    let n = data.dof_link.len();
    // Column-major n×n.
    let m = data.mass_matrix.as_mut_slice();
    if !data.chain {
        // A tree: the entries of dofs on different branches stay zero.
        m.fill(0.0);
    }
    for i in 0..n {
        let s = &data.dof_motion[i];
        let f = inertia_times(&data.composite[data.dof_link[i]], s);
        m[i * n + i] = dot6(s, &f) + model.armature[i];
        if data.chain {
            // Every j < i is an ancestor: row i and column i of M up to the diagonal.
            for (j, sj) in data.dof_motion[..i].iter().enumerate() {
                let value = dot6(sj, &f);
                m[i * n + j] = value;
                m[j * n + i] = value;
            }
        } else {
            let mut j = data.dof_parent[i];
            while j != NONE {
                let value = dot6(&data.dof_motion[j], &f);
                m[j * n + i] = value;
                m[i * n + j] = value;
                j = data.dof_parent[j];
            }
        }
    }
    &data.mass_matrix
}

/// What the CRBA needs of the poses, once per kinematics call (MuJoCo's `mj_comPos` computes the
/// same, its `cinert` and `cdof`): each body's spatial inertia about O, m, h = m x_c and
/// I_O = I_c + m(|x_c|² 1 − x_c x_cᵀ), into `data.body_inertia` (and `data.composite`, which the
/// CRBA then sums up), and each dof's motion subspace about O.
fn spatial_stage(data: &mut RobotData) {
    if data.spatial_stage_valid {
        data.composite.copy_from_slice(&data.body_inertia);
        return;
    }
    position_stage(data);
    data.spatial_stage_valid = true;
    for &i in &data.dynamic {
        let w = &data.inertial[i];
        let x = w.com;
        let m = data.links[i].mass;
        let ic = &w.inertia;
        let (mx, my, mz) = (m * x.x, m * x.y, m * x.z);
        let (xx, yy, zz) = (mx * x.x, my * x.y, mz * x.z);
        let (xy, xz, yz) = (mx * x.y, mx * x.z, my * x.z);
        data.body_inertia[i] = [
            m,
            mx,
            my,
            mz,
            ic[(0, 0)] + (yy + zz),
            ic[(1, 1)] + (xx + zz),
            ic[(2, 2)] + (xx + yy),
            ic[(0, 1)] - xy,
            ic[(0, 2)] - xz,
            ic[(1, 2)] - yz,
        ];
    }
    data.composite.copy_from_slice(&data.body_inertia);
    // (z, p × z) for a revolute joint, (0, z) for a prismatic one.
    for (s, &l) in data.dof_motion.iter_mut().zip(&data.dof_link) {
        let z = data.frames[l].axis;
        let (w, v) = match data.links[l].motion {
            Motion::Prismatic => (Vector3::zeros(), z),
            _ => (z, data.link_in_world[l].translation.vector.cross(&z)),
        };
        *s = [w.x, w.y, w.z, v.x, v.y, v.z];
    }
}

/// The spatial force I s (moment about O, then force) of the inertia
/// [m, h, I_xx, I_yy, I_zz, I_xy, I_xz, I_yz] moving with s = (ω, v):
/// (I_O ω + h × v, m v − h × ω).
#[inline(always)]
fn inertia_times(i: &[f64; 10], s: &[f64; 6]) -> [f64; 6] {
    let [m, hx, hy, hz, ixx, iyy, izz, ixy, ixz, iyz] = *i;
    let [wx, wy, wz, vx, vy, vz] = *s;
    [
        ixx * wx + ixy * wy + ixz * wz + (hy * vz - hz * vy),
        ixy * wx + iyy * wy + iyz * wz + (hz * vx - hx * vz),
        ixz * wx + iyz * wy + izz * wz + (hx * vy - hy * vx),
        m * vx - (hy * wz - hz * wy),
        m * vy - (hz * wx - hx * wz),
        m * vz - (hx * wy - hy * wx),
    ]
}

#[inline(always)]
fn dot6(a: &[f64; 6], b: &[f64; 6]) -> f64 {
    (a[0] * b[0] + a[1] * b[1]) + (a[2] * b[2] + a[3] * b[3]) + (a[4] * b[4] + a[5] * b[5])
}
