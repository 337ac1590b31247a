//! The joint-space mass matrix M(q) by the composite rigid body algorithm.
use nalgebra::{DMatrix, Matrix3, Matrix6, Vector3, Vector6};

use crate::data::RobotData;
use crate::kinematics::forward_kinematics;
use crate::model::{LinkInertia, RobotModel};

fn skew(v: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -v.z, v.y, v.z, 0.0, -v.x, -v.y, v.x, 0.0)
}

/// Spatial inertia [angular; linear] about the link origin, link frame.
fn spatial_inertia(i: &LinkInertia) -> Matrix6<f64> {
    let c = skew(&i.com);
    let m = i.mass;
    let mut s = Matrix6::zeros();
    s.fixed_view_mut::<3, 3>(0, 0)
        .copy_from(&(i.inertia_about_com + m * c * c.transpose()));
    s.fixed_view_mut::<3, 3>(0, 3).copy_from(&(m * c));
    s.fixed_view_mut::<3, 3>(3, 0)
        .copy_from(&(m * c.transpose()));
    s.fixed_view_mut::<3, 3>(3, 3)
        .copy_from(&(Matrix3::identity() * m));
    s
}

/// The motion transform from a parent's frame to the child's, for the child pose (R, t) in the parent.
fn motion_transform(rotation: &Matrix3<f64>, t: &Vector3<f64>) -> Matrix6<f64> {
    let e = rotation.transpose();
    let mut x = Matrix6::zeros();
    x.fixed_view_mut::<3, 3>(0, 0).copy_from(&e);
    x.fixed_view_mut::<3, 3>(3, 0).copy_from(&(-e * skew(t)));
    x.fixed_view_mut::<3, 3>(3, 3).copy_from(&e);
    x
}

/// M(q), the n×n joint-space mass matrix, with the armature on its diagonal. Kept in `data`.
pub fn mass_matrix<'a>(model: &RobotModel, data: &'a mut RobotData, q: &[f64]) -> &'a DMatrix<f64> {
    forward_kinematics(model, data, q);
    mass_matrix_at_current_kinematics(model, data)
}

/// M(q) from link poses that a [`forward_kinematics`] call at q has already computed.
pub fn mass_matrix_at_current_kinematics<'a>(
    model: &RobotModel,
    data: &'a mut RobotData,
) -> &'a DMatrix<f64> {
    for (i, link) in model.links.iter().enumerate() {
        data.composite_inertia[i] = spatial_inertia(&link.inertia);
    }
    let m = &mut data.mass_matrix;
    m.fill(0.0);
    for i in (0..model.links.len()).rev() {
        let link = &model.links[i];
        let ic = data.composite_inertia[i];
        if let Some(p) = link.parent {
            let x = data.link_in_parent[i];
            let xm = motion_transform(
                x.rotation.to_rotation_matrix().matrix(),
                &x.translation.vector,
            );
            data.composite_inertia[p] += xm.transpose() * ic * xm;
        }
        let (Some((s_w, s_v)), Some(di)) = (link.joint.motion(), link.dof) else {
            continue;
        };
        let s = Vector6::new(s_w.x, s_w.y, s_w.z, s_v.x, s_v.y, s_v.z);
        let mut f = ic * s;
        m[(di, di)] = s.dot(&f) + model.armature[di];
        let mut j = i;
        while let Some(p) = model.links[j].parent {
            let x = data.link_in_parent[j];
            let xm = motion_transform(
                x.rotation.to_rotation_matrix().matrix(),
                &x.translation.vector,
            );
            f = xm.transpose() * f;
            j = p;
            let lj = &model.links[j];
            if let (Some((w, v)), Some(dj)) = (lj.joint.motion(), lj.dof) {
                let sj = Vector6::new(w.x, w.y, w.z, v.x, v.y, v.z);
                let value = sj.dot(&f);
                m[(di, dj)] = value;
                m[(dj, di)] = value;
            }
        }
    }
    &data.mass_matrix
}
