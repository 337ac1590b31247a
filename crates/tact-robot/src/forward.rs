//! Forward dynamics: the joint accelerations q̈ = M(q)⁻¹ (τ − h(q, q̇) + Σ_k J_kᵀ w_k) that the torques τ
//! and the external wrenches w_k set in the data produce (MuJoCo's `mj_forward` up to its constraint
//! solver, which a free robot has no use for).
//!
//! The pipeline is the one a simulator runs, each step one algorithm of this crate: the kinematics at
//! (q, q̇), the RNEA at q̈ = 0 with the external wrenches (h − Σ Jᵀw), the CRBA's M(q), its sparse
//! factorisation M = Lᵀ D L, and one solve. No allocation.
//!
//! ```
//! use tact_robot::{forward, rnea, wam, RobotData};
//! let model = wam::model().unwrap();
//! let mut data = RobotData::new(&model);
//! let q = [0.3, 0.8, -0.5, 1.57, 0.4, -0.7, 0.2];
//! let qd = [0.1, -0.2, 0.3, 0.0, 0.5, -0.1, 0.2];
//! let qdd = [1.0, -2.0, 0.5, 0.0, 3.0, -1.0, 0.25];
//! // The torques that produce qdd, then the accelerations those torques produce.
//! let tau: Vec<f64> = rnea::rnea(&model, &mut data, &q, &qd, &qdd).iter().copied().collect();
//! let back = forward::forward_dynamics(&model, &mut data, &q, &qd, &tau).unwrap();
//! assert!(back.iter().zip(&qdd).all(|(a, b)| (a - b).abs() < 1e-9));
//! ```
use nalgebra::DVector;

use crate::data::RobotData;
use crate::model::RobotModel;
use crate::{crba, factor, kinematics, rnea};

/// q̈ for the torques `tau` at (q, q̇), with the external wrenches set in `data`, kept in `data`
/// ([`RobotData::joint_accelerations`]). `None` (and q̈ all NaN) when M(q) is not positive definite or
/// an input is not finite. `q`, `qd` and `tau` have length n.
pub fn forward_dynamics<'a>(
    model: &RobotModel,
    data: &'a mut RobotData,
    q: &[f64],
    qd: &[f64],
    tau: &[f64],
) -> Option<&'a DVector<f64>> {
    let n = model.dof_count();
    if q.len() != n || qd.len() != n || tau.len() != n {
        data.qdd.fill(f64::NAN);
        return None;
    }
    kinematics::forward_kinematics(model, data, q);
    // h − Σ Jᵀw: the RNEA's torque at q̈ = 0 with the external wrenches.
    rnea::bias_with_external(model, data, qd);
    crba::mass_matrix_at_current_kinematics(model, data);
    let ok = factor::factor_mass_matrix(model, data);
    let mut qdd = std::mem::take(&mut data.qdd);
    for ((a, t), b) in qdd.iter_mut().zip(tau).zip(data.tau.iter()) {
        *a = t - b;
    }
    factor::solve(data, qdd.as_mut_slice());
    data.qdd = qdd;
    (ok && data.qdd.iter().all(|v| v.is_finite())).then_some(&data.qdd)
}
