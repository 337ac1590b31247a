//! Inverse kinematics of one link's pose by damped least squares, within the joint limits. Used to
//! place the robot at a skill's start; not meant for the control cycle.
use nalgebra::{DMatrix, DVector, Matrix6, Point3, UnitQuaternion, Vector3, Vector6};

use crate::data::RobotData;
use crate::jacobian::jacobian_at_point;
use crate::kinematics::forward_kinematics;
use crate::model::RobotModel;

/// Settings of [`solve`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IkSettings {
    /// Largest number of iterations. Default 500.
    pub max_iterations: usize,
    /// Damping λ of the least squares. Default 0.05.
    pub damping: f64,
    /// Position tolerance \[m\]. Default 1e-6.
    pub position_tolerance: f64,
    /// Orientation tolerance \[rad\]. Default 1e-5.
    pub orientation_tolerance: f64,
    /// Largest joint step per iteration \[rad\]. Default 0.2.
    pub max_step: f64,
}

impl Default for IkSettings {
    fn default() -> Self {
        Self {
            max_iterations: 500,
            damping: 0.05,
            position_tolerance: 1e-6,
            orientation_tolerance: 1e-5,
            max_step: 0.2,
        }
    }
}

/// The result of [`solve`].
#[derive(Debug, Clone, PartialEq)]
pub struct IkSolution {
    /// The joint positions reached (within the limits).
    pub q: Vec<f64>,
    /// Remaining position error \[m\].
    pub position_error: f64,
    /// Remaining orientation error \[rad\] (0 when no orientation was asked).
    pub orientation_error: f64,
    /// Whether both errors are within tolerance.
    pub converged: bool,
    /// Iterations used.
    pub iterations: usize,
}

/// Moves `link`'s origin to `position` and, if given, its frame to `orientation` (world frame), starting
/// from `seed`.
pub fn solve(
    model: &RobotModel,
    data: &mut RobotData,
    link: usize,
    position: &Vector3<f64>,
    orientation: Option<&UnitQuaternion<f64>>,
    seed: &[f64],
    settings: &IkSettings,
) -> IkSolution {
    let n = model.dof_count();
    let mut q: Vec<f64> = seed
        .iter()
        .zip(model.limits())
        .map(|(v, l)| v.clamp(l.position_lower, l.position_upper))
        .collect();
    let mut jac = DMatrix::zeros(6, n);
    let mut errors = (f64::INFINITY, 0.0);
    for it in 0..settings.max_iterations {
        forward_kinematics(model, data, &q);
        let pose = data.link_in_world(link);
        let e_pos = position - pose.translation.vector;
        let e_rot = orientation.map_or(Vector3::zeros(), |target| {
            let mut d = target * pose.rotation.inverse();
            if d.w < 0.0 {
                d = UnitQuaternion::new_unchecked(-d.into_inner());
            }
            d.scaled_axis()
        });
        errors = (e_pos.norm(), e_rot.norm());
        if errors.0 <= settings.position_tolerance && errors.1 <= settings.orientation_tolerance {
            return IkSolution {
                q,
                position_error: errors.0,
                orientation_error: errors.1,
                converged: true,
                iterations: it,
            };
        }
        jacobian_at_point(model, data, link, &Point3::origin(), &mut jac);
        let weight = if orientation.is_some() { 1.0 } else { 0.0 };
        let mut e = Vector6::zeros();
        e.fixed_rows_mut::<3>(0).copy_from(&e_pos);
        e.fixed_rows_mut::<3>(3).copy_from(&(weight * e_rot));
        for c in 0..n {
            for r in 3..6 {
                jac[(r, c)] *= weight;
            }
        }
        let jjt: Matrix6<f64> = (&jac * jac.transpose())
            .fixed_view::<6, 6>(0, 0)
            .into_owned()
            + Matrix6::identity() * settings.damping.powi(2);
        let Some(y) = jjt.cholesky().map(|c| c.solve(&e)) else {
            break;
        };
        let dq: DVector<f64> = jac.transpose() * DVector::from_column_slice(y.as_slice());
        let scale = (settings.max_step / dq.amax().max(1e-300)).min(1.0);
        for (i, l) in model.limits().iter().enumerate() {
            q[i] = (q[i] + scale * dq[i]).clamp(l.position_lower, l.position_upper);
        }
    }
    IkSolution {
        q,
        position_error: errors.0,
        orientation_error: errors.1,
        converged: false,
        iterations: settings.max_iterations,
    }
}
