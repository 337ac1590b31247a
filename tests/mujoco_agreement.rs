//! The project's kinematics and dynamics against MuJoCo's own, on the same `models/wam7.urdf`.
//!
//! Errors are norm-wise relative: ‖ours − mujoco‖∞ / ‖mujoco‖∞ over each quantity's entries.
use nalgebra::{DMatrix, Point3, Vector3};
use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};
use tact::robot::{RobotData, RobotModel, Wrench, crba, jacobian, kinematics, rnea, wam};
use tact::sim::mujoco_rs::mujoco_c;
use tact::sim::mujoco_rs::prelude::{MjData, MjModel, MjtObjBase};

const STATES: usize = 1000;
const TOLERANCE: f64 = 1e-9;

struct Worst {
    name: &'static str,
    value: f64,
}

impl Worst {
    fn new(name: &'static str) -> Self {
        Self { name, value: 0.0 }
    }
    fn update(&mut self, ours: &[f64], theirs: &[f64]) {
        assert_eq!(ours.len(), theirs.len());
        let scale = theirs.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let diff = ours
            .iter()
            .zip(theirs)
            .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
        let rel = if scale > 0.0 { diff / scale } else { diff };
        assert!(rel.is_finite(), "{}: non-finite error", self.name);
        self.value = self.value.max(rel);
    }
    fn check(&self) {
        println!("{:>22}: max relative error {:.2e}", self.name, self.value);
        assert!(
            self.value <= TOLERANCE,
            "{}: relative error {:.3e} > {TOLERANCE:e}",
            self.name,
            self.value
        );
    }
}

fn body_ids(model: &RobotModel, mj: &MjModel) -> Vec<usize> {
    model
        .links()
        .iter()
        .map(|l| {
            mj.name_to_id(MjtObjBase::mjOBJ_BODY, &l.name)
                .unwrap_or_else(|| panic!("MuJoCo has no body {}", l.name))
        })
        .collect()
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

fn set_state(mj: &MjModel, data: &mut MjData<&MjModel>, s: &State) {
    let _ = mj;
    data.qpos_mut().copy_from_slice(&s.q);
    data.qvel_mut().copy_from_slice(&s.qd);
    data.qacc_mut().copy_from_slice(&s.qdd);
    data.forward();
    // forward() overwrites qacc with the forward-dynamics result.
    data.qacc_mut().copy_from_slice(&s.qdd);
}

#[test]
fn kinematics_and_dynamics_agree_with_mujoco() {
    let model = wam::model().unwrap();
    let mj = tact::sim::load_wam().unwrap();
    let mut mjd = mj.make_data();
    let ids = body_ids(&model, &mj);
    let n = model.dof_count();
    let mut data = RobotData::new(&model);
    let mut jac = DMatrix::zeros(6, n);
    let mut rng = StdRng::seed_from_u64(2010);
    let mut w_fk_pos = Worst::new("link positions");
    let mut w_fk_rot = Worst::new("link rotations");
    let mut w_jac = Worst::new("point Jacobians");
    let mut w_jdot = Worst::new("point J̇q̇");
    let mut w_m = Worst::new("mass matrix");
    let mut w_h = Worst::new("bias forces h");
    let mut w_rnea = Worst::new("RNEA with wrenches");
    for _ in 0..STATES {
        let s = random_state(&model, &mut rng);
        set_state(&mj, &mut mjd, &s);

        kinematics::forward_velocities(&model, &mut data, &s.q, &s.qd);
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
        jacobian::jacobian_at_point(&model, &data, s.point_link, &s.point_in_link, &mut jac);
        let ours: Vec<f64> = (0..6)
            .flat_map(|r| (0..n).map(move |c| (r, c)))
            .map(|(r, c)| jac[(r, c)])
            .collect();
        let theirs: Vec<f64> = jacp.iter().chain(jacr.iter()).copied().collect();
        w_jac.update(&ours, &theirs);

        let mut jdp = vec![0.0; 3 * n];
        let mut jdr = vec![0.0; 3 * n];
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
        mjd.full_m(&mut full_m).unwrap();
        let m = crba::mass_matrix(&model, &mut data, &s.q);
        let ours: Vec<f64> = (0..n)
            .flat_map(|r| (0..n).map(move |c| (r, c)))
            .map(|(r, c)| m[(r, c)])
            .collect();
        w_m.update(&ours, &full_m);

        let h = rnea::bias_forces(&model, &mut data, &s.q, &s.qd);
        w_h.update(h.as_slice(), mjd.qfrc_bias());

        // MuJoCo: τ = M(q)q̈ + C (mj_rne, without armature) + armature·q̈ − Σ Jᵀ w.
        let mut expected = vec![0.0; n];
        mjd.rne_into(true, &mut expected);
        for ((e, a), qdd) in expected.iter_mut().zip(wam::ARMATURE).zip(&s.qdd) {
            *e += a * qdd;
        }
        data.clear_external_wrenches();
        kinematics::forward_kinematics(&model, &mut data, &s.q);
        for (link, force, torque) in &s.wrenches {
            let com = data.com_in_world(&model, *link);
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
            .unwrap();
            for (e, g) in expected.iter_mut().zip(&generalized) {
                *e -= g;
            }
        }
        let tau = rnea::rnea(&model, &mut data, &s.q, &s.qd, &s.qdd);
        w_rnea.update(tau.as_slice(), &expected);
    }
    for w in [&w_fk_pos, &w_fk_rot, &w_jac, &w_jdot, &w_m, &w_h, &w_rnea] {
        w.check();
    }
}

/// Gravity torques at the reference poses of section 8, to the printed precision of each value.
#[test]
fn gravity_matches_the_reference_values() {
    let cases: [([f64; 7], [&str; 7]); 4] = [
        ([0.0; 7], ["0", "-0.147", "0", "1.212", "0", "0", "0"]),
        (
            wam::HOME,
            [
                "0", "17.335", "0.055", "-4.056", "-0.056", "-0.126", "0.00005",
            ],
        ),
        (
            [0.0, std::f64::consts::FRAC_PI_2, 0.0, 0.0, 0.0, 0.0, 0.0],
            [
                "0", "-27.960", "-0.060", "-5.057", "-0.062", "-0.140", "0.00005",
            ],
        ),
        (
            [0.3, 0.8, -0.5, 1.57, 0.4, -0.7, 0.2],
            [
                "0", "-21.208", "-2.283", "-4.302", "-0.044", "-0.140", "0.00007",
            ],
        ),
    ];
    let model = wam::model().unwrap();
    let mut data = RobotData::new(&model);
    for (q, printed) in cases {
        let g = rnea::gravity_torques(&model, &mut data, &q).clone();
        for (i, text) in printed.iter().enumerate() {
            let value: f64 = text.parse().unwrap();
            let decimals = text.split('.').nth(1).map_or(0, str::len).max(3);
            let half_ulp = 0.5 * 10f64.powi(-(decimals as i32));
            assert!(
                (g[i] - value).abs() <= half_ulp,
                "q = {q:?}: J{} gravity torque {:.6} does not round to the printed {text}",
                i + 1,
                g[i]
            );
        }
    }
}

#[test]
fn tool_plate_is_1_2569_m_up_at_zero() {
    let model = wam::model().unwrap();
    let mut data = RobotData::new(&model);
    kinematics::forward_kinematics(&model, &mut data, &[0.0; 7]);
    let tool = model.link_index(wam::TOOL_LINK).unwrap();
    let p = data.link_in_world(tool).translation.vector;
    assert!((p - Vector3::new(0.0, 0.0, 1.2569)).norm() < 1e-12, "{p}");
}
