//! tact-robot's kinematics and dynamics against MuJoCo's own on the same URDF (docs/method.md §6.1): the
//! check that tells whether a robot model can be trusted, for the WAM and for any other robot.
//!
//! Errors are norm-wise relative: ‖ours − MuJoCo‖∞ / ‖MuJoCo‖∞ over each quantity's entries, the worst
//! over random states within the joint limits (velocities within the speed limits, q̈ in ±5 rad/s², two
//! random wrenches on random links, a random point on a random link).
use nalgebra::{DMatrix, Point3, Vector3};
use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};
use tact_robot::{RobotData, RobotModel, Wrench, crba, jacobian, kinematics, rnea};

use crate::mujoco_rs::mujoco_c;
use crate::mujoco_rs::prelude::{MjData, MjModel, MjtObjBase};
use crate::robot::SimError;

/// The worst relative error of one quantity.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct QuantityError {
    pub name: &'static str,
    pub max_relative_error: f64,
}

/// The agreement of a robot model with MuJoCo over a set of random states.
#[derive(Debug, Clone, PartialEq)]
pub struct Agreement {
    pub states: usize,
    /// Link positions and rotations, point Jacobians, J̇q̇, M, h, g and RNEA with wrenches.
    pub quantities: Vec<QuantityError>,
}

impl Agreement {
    /// The worst of every quantity.
    pub fn worst(&self) -> f64 {
        self.quantities
            .iter()
            .map(|q| q.max_relative_error)
            .fold(0.0, f64::max)
    }
}

impl std::fmt::Display for Agreement {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        for q in &self.quantities {
            writeln!(
                f,
                "{:>22}: max relative error {:.2e}",
                q.name, q.max_relative_error
            )?;
        }
        Ok(())
    }
}

struct Worst(QuantityError);

impl Worst {
    fn new(name: &'static str) -> Self {
        Self(QuantityError {
            name,
            max_relative_error: 0.0,
        })
    }

    fn update(&mut self, ours: &[f64], theirs: &[f64]) {
        let scale = theirs.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let diff = if ours.len() == theirs.len() {
            ours.iter()
                .zip(theirs)
                .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()))
        } else {
            f64::INFINITY
        };
        let rel = if scale > 0.0 { diff / scale } else { diff };
        // A NaN is the worst error there is.
        let rel = if rel.is_nan() { f64::INFINITY } else { rel };
        self.0.max_relative_error = self.0.max_relative_error.max(rel);
    }
}

struct State {
    q: Vec<f64>,
    qd: Vec<f64>,
    qdd: Vec<f64>,
    wrenches: Vec<(usize, Vector3<f64>, Vector3<f64>)>,
    point_link: usize,
    point_in_link: Point3<f64>,
}

fn random_state(model: &RobotModel, rng: &mut StdRng) -> State {
    let n = model.dof_count();
    let lim = model.limits();
    let q = (0..n)
        .map(|i| rng.random_range(lim[i].position_lower..=lim[i].position_upper))
        .collect();
    let qd = (0..n)
        .map(|i| rng.random_range(-lim[i].velocity..=lim[i].velocity))
        .collect();
    let qdd = (0..n).map(|_| rng.random_range(-5.0..=5.0)).collect();
    let links = model.link_count();
    let mut v3 = |s: f64| {
        Vector3::new(
            rng.random_range(-s..s),
            rng.random_range(-s..s),
            rng.random_range(-s..s),
        )
    };
    let wrenches = (0..2).map(|_| (0, v3(20.0), v3(2.0))).collect::<Vec<_>>();
    let point_in_link = Point3::from(v3(0.3));
    let mut s = State {
        q,
        qd,
        qdd,
        wrenches,
        point_link: 0,
        point_in_link,
    };
    for w in &mut s.wrenches {
        w.0 = rng.random_range(1..links);
    }
    s.point_link = rng.random_range(1..links);
    s
}

fn set_state(data: &mut MjData<&MjModel>, s: &State) {
    data.qpos_mut().copy_from_slice(&s.q);
    data.qvel_mut().copy_from_slice(&s.qd);
    data.qacc_mut().copy_from_slice(&s.qdd);
    data.forward();
    // forward() overwrites qacc with the forward-dynamics result.
    data.qacc_mut().copy_from_slice(&s.qdd);
}

fn mujoco_error(model: &RobotModel, e: impl std::fmt::Debug) -> SimError {
    SimError::Load {
        file: std::path::PathBuf::from(model.name()),
        message: format!("{e:?}"),
    }
}

/// Compares `model` with `mj` (the same URDF loaded by MuJoCo, with `armature` added on both sides) over
/// `states` random states drawn from `seed`. Refuses models whose links MuJoCo does not have as bodies
/// or whose degrees of freedom differ.
pub fn agree_with_mujoco(
    model: &RobotModel,
    mj: &MjModel,
    armature: &[f64],
    states: usize,
    seed: u64,
) -> Result<Agreement, SimError> {
    let n = model.dof_count();
    let nv = mj.ffi().nv as usize;
    if nv != n || armature.len() != n || model.link_count() < 2 {
        return Err(SimError::DofCount {
            file: std::path::PathBuf::from(model.name()),
            given: nv,
            dofs: n,
        });
    }
    let ids = model
        .links()
        .iter()
        .map(|l| {
            mj.name_to_id(MjtObjBase::mjOBJ_BODY, &l.name)
                .ok_or_else(|| SimError::ToolLink {
                    file: std::path::PathBuf::from(model.name()),
                    name: l.name.clone(),
                })
        })
        .collect::<Result<Vec<usize>, _>>()?;
    let mut mjd = mj.make_data();
    let mut data = RobotData::new(model);
    let mut jac = DMatrix::zeros(6, n);
    let mut rng = StdRng::seed_from_u64(seed);
    let mut w_fk_pos = Worst::new("link positions");
    let mut w_fk_rot = Worst::new("link rotations");
    let mut w_jac = Worst::new("point Jacobians");
    let mut w_jdot = Worst::new("point J̇q̇");
    let mut w_m = Worst::new("mass matrix");
    let mut w_h = Worst::new("bias forces h");
    let mut w_g = Worst::new("gravity torques");
    let mut w_rnea = Worst::new("RNEA with wrenches");
    for _ in 0..states {
        let s = random_state(model, &mut rng);
        set_state(&mut mjd, &s);

        kinematics::forward_velocities(model, &mut data, &s.q, &s.qd);
        for (link, &b) in ids.iter().enumerate() {
            let pose = data.link_in_world(link);
            w_fk_pos.update(pose.translation.vector.as_slice(), &mjd.xpos()[b]);
            let r = pose.rotation.to_rotation_matrix();
            let row_major: Vec<f64> = (0..3)
                .flat_map(|i| (0..3).map(move |j| (i, j)))
                .map(|(i, j)| r[(i, j)])
                .collect();
            w_fk_rot.update(&row_major, &mjd.xmat()[b]);
        }

        let point = data.point_in_world(s.point_link, &s.point_in_link);
        let p = [point.x, point.y, point.z];
        let (jacp, jacr) = mjd.jac(true, true, &p, ids[s.point_link]);
        jacobian::jacobian_at_point(model, &data, s.point_link, &s.point_in_link, &mut jac);
        let ours: Vec<f64> = (0..6)
            .flat_map(|r| (0..n).map(move |c| (r, c)))
            .map(|(r, c)| jac[(r, c)])
            .collect();
        let theirs: Vec<f64> = jacp.iter().chain(jacr.iter()).copied().collect();
        w_jac.update(&ours, &theirs);

        let mut jdp = vec![0.0; 3 * n];
        let mut jdr = vec![0.0; 3 * n];
        // SAFETY: both buffers hold 3·nv numbers, the point 3, and the body index is MuJoCo's own.
        unsafe {
            mujoco_c::mj_jacDot(
                mj.ffi(),
                mjd.ffi(),
                jdp.as_mut_ptr(),
                jdr.as_mut_ptr(),
                &p,
                ids[s.point_link] as i32,
            );
        }
        let jdot_qd = |m: &[f64]| -> Vec<f64> {
            (0..3)
                .map(|r| (0..n).map(|c| m[r * n + c] * s.qd[c]).sum())
                .collect()
        };
        let (lin, ang) = jacobian::point_bias_acceleration(&data, s.point_link, &s.point_in_link);
        let ours: Vec<f64> = lin.iter().chain(ang.iter()).copied().collect();
        let theirs: Vec<f64> = jdot_qd(&jdp).into_iter().chain(jdot_qd(&jdr)).collect();
        w_jdot.update(&ours, &theirs);

        let mut full_m = vec![0.0; n * n];
        mjd.full_m(&mut full_m)
            .map_err(|e| mujoco_error(model, e))?;
        let m = crba::mass_matrix(model, &mut data, &s.q);
        let ours: Vec<f64> = (0..n)
            .flat_map(|r| (0..n).map(move |c| (r, c)))
            .map(|(r, c)| m[(r, c)])
            .collect();
        w_m.update(&ours, &full_m);

        let h = rnea::bias_forces(model, &mut data, &s.q, &s.qd);
        w_h.update(h.as_slice(), mjd.qfrc_bias());

        // MuJoCo: τ = M(q)q̈ + C (mj_rne, without armature) + armature·q̈ − Σ Jᵀ w.
        let mut expected = vec![0.0; n];
        mjd.rne_into(true, &mut expected);
        for ((e, a), qdd) in expected.iter_mut().zip(armature).zip(&s.qdd) {
            *e += a * qdd;
        }
        data.clear_external_wrenches();
        kinematics::forward_kinematics(model, &mut data, &s.q);
        for (link, force, torque) in &s.wrenches {
            let com = data.com_in_world(model, *link);
            let prev = *data.external_wrench(*link);
            data.set_external_wrench(
                *link,
                Wrench {
                    force: prev.force + force,
                    torque: prev.torque + torque,
                },
            );
            let mut generalized = vec![0.0; n];
            mjd.apply_ft(
                &[force.x, force.y, force.z],
                &[torque.x, torque.y, torque.z],
                &[com.x, com.y, com.z],
                ids[*link],
                &mut generalized,
            )
            .map_err(|e| mujoco_error(model, e))?;
            for (e, g) in expected.iter_mut().zip(&generalized) {
                *e -= g;
            }
        }
        let tau = rnea::rnea(model, &mut data, &s.q, &s.qd, &s.qdd);
        w_rnea.update(tau.as_slice(), &expected);

        // Gravity alone: MuJoCo's bias force at rest.
        mjd.qvel_mut().fill(0.0);
        mjd.forward();
        let g = rnea::gravity_torques(model, &mut data, &s.q);
        w_g.update(g.as_slice(), mjd.qfrc_bias());
    }
    Ok(Agreement {
        states,
        quantities: [w_fk_pos, w_fk_rot, w_jac, w_jdot, w_m, w_h, w_g, w_rnea]
            .into_iter()
            .map(|w| w.0)
            .collect(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The check can fail: MuJoCo without the WAM's rotor inertias disagrees on M (by the armature,
    /// 0.16 kg·m² on J1) and on RNEA, and agrees on what armature does not touch.
    #[test]
    fn a_missing_armature_is_caught() {
        let model = tact_robot::wam::model().unwrap();
        let bare = crate::load_robot(&tact_robot::RobotDescription::wam().urdf, &[0.0; 7]).unwrap();
        let a = agree_with_mujoco(&model, &bare, &[0.0; 7], 20, 1).unwrap();
        let error = |name: &str| {
            a.quantities
                .iter()
                .find(|q| q.name == name)
                .map(|q| q.max_relative_error)
                .unwrap()
        };
        assert!(error("mass matrix") > 1e-2, "{a}");
        assert!(error("link positions") < 1e-12, "{a}");
        assert!(error("gravity torques") < 1e-12, "{a}");
        assert!(a.worst() > 1e-2);
    }
}
