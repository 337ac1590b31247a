//! The kinematics of a cycle computed once (`forward_velocities`) and reused by RNEA, h, M and its
//! factor: the same results as the entry points that compute everything from the state, no stale
//! reuse after new kinematics, and no allocation.
use nalgebra::{Point3, Vector3};
use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};
use tact_robot::{RobotData, RobotModel, crba, factor, jacobian, kinematics, rnea, wam};

#[global_allocator]
static GLOBAL: tact_alloc_count::CountingAllocator = tact_alloc_count::CountingAllocator;

struct State {
    q: Vec<f64>,
    qd: Vec<f64>,
    qdd: Vec<f64>,
    /// (link, force, point) in the world frame.
    pushes: Vec<(usize, Vector3<f64>, Point3<f64>)>,
}

fn random_state(model: &RobotModel, rng: &mut StdRng) -> State {
    let n = model.dof_count();
    let lim = model.limits();
    let mut v3 = |s: f64| {
        Vector3::new(
            rng.random_range(-s..s),
            rng.random_range(-s..s),
            rng.random_range(-s..s),
        )
    };
    let pushes = (0..2)
        .map(|k| (3 + 2 * k, v3(30.0), Point3::from(v3(1.0))))
        .collect();
    State {
        q: (0..n)
            .map(|i| rng.random_range(lim[i].position_lower..=lim[i].position_upper))
            .collect(),
        qd: (0..n)
            .map(|i| rng.random_range(-lim[i].velocity..=lim[i].velocity))
            .collect(),
        qdd: (0..n).map(|_| rng.random_range(-5.0..5.0)).collect(),
        pushes,
    }
}

fn push(model: &RobotModel, data: &mut RobotData, s: &State) {
    data.clear_external_wrenches();
    for (link, force, point) in &s.pushes {
        data.add_force_at_point(model, *link, force, point);
    }
}

/// Largest |a − b| / max(1, |b|∞).
fn relative(a: &[f64], b: &[f64]) -> f64 {
    let scale = b.iter().fold(1.0f64, |m, v| m.max(v.abs()));
    a.iter()
        .zip(b)
        .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()))
        / scale
}

#[test]
fn reused_kinematics_give_the_results_of_the_full_calls() {
    let model = wam::model().unwrap();
    let n = model.dof_count();
    let zeros = vec![0.0; n];
    let mut shared = RobotData::new(&model);
    let mut fresh = RobotData::new(&model);
    let mut rng = StdRng::seed_from_u64(316);
    let mut worst: f64 = 0.0;
    for _ in 0..1000 {
        let s = random_state(&model, &mut rng);
        // One cycle on the shared kinematics: mode (a)'s torque (q̈ = 0, with wrenches), h, M and
        // its factor, then a q̈ ≠ 0.
        kinematics::forward_velocities(&model, &mut shared, &s.q, &s.qd);
        push(&model, &mut shared, &s);
        let tau0 = rnea::rnea_with_kinematics(&model, &mut shared, &zeros).clone();
        let h = rnea::bias_forces_with_kinematics(&model, &mut shared).clone();
        let m = crba::mass_matrix_at_current_kinematics(&model, &mut shared).clone();
        assert!(factor::factor_mass_matrix(&model, &mut shared));
        let tau = rnea::rnea_with_kinematics(&model, &mut shared, &s.qdd).clone();
        // h again, after the q̈ pass (the cached inertial wrenches are q̈-free).
        let h_again = rnea::bias_forces_with_kinematics(&model, &mut shared).clone();
        assert_eq!(h, h_again);

        // The same from the state, each call computing its own kinematics.
        kinematics::forward_kinematics(&model, &mut fresh, &s.q);
        push(&model, &mut fresh, &s);
        let tau0_ref = rnea::rnea(&model, &mut fresh, &s.q, &s.qd, &zeros).clone();
        let tau_ref = rnea::rnea(&model, &mut fresh, &s.q, &s.qd, &s.qdd).clone();
        let h_ref = rnea::bias_forces(&model, &mut fresh, &s.q, &s.qd).clone();
        let m_ref = crba::mass_matrix(&model, &mut fresh, &s.q).clone();
        // The old entry point on the same kinematics.
        kinematics::forward_velocities(&model, &mut fresh, &s.q, &s.qd);
        let tau0_old = rnea::rnea_at_current_kinematics(&model, &mut fresh, &s.qd, &zeros).clone();

        // M comes from the same poses by the same code: identical.
        assert_eq!(m, m_ref);
        for (ours, theirs) in [
            (&tau0, &tau0_ref),
            (&tau0, &tau0_old),
            (&tau, &tau_ref),
            (&h, &h_ref),
        ] {
            let e = relative(ours.as_slice(), theirs.as_slice());
            assert!(e <= 1e-12, "{e:e}: {ours} against {theirs}");
            worst = worst.max(e);
        }
    }
    println!("largest relative difference {worst:.1e}");
}

#[test]
fn new_kinematics_replace_every_stage() {
    let model = wam::model().unwrap();
    let n = model.dof_count();
    let mut rng = StdRng::seed_from_u64(5);
    let (a, b) = (
        random_state(&model, &mut rng),
        random_state(&model, &mut rng),
    );
    let mut data = RobotData::new(&model);
    kinematics::forward_velocities(&model, &mut data, &a.q, &a.qd);
    rnea::rnea_with_kinematics(&model, &mut data, &a.qdd);
    rnea::bias_forces_with_kinematics(&model, &mut data);
    crba::mass_matrix_at_current_kinematics(&model, &mut data);
    factor::factor_mass_matrix(&model, &mut data);
    // State b on the same data against a new data: nothing of a may survive.
    kinematics::forward_velocities(&model, &mut data, &b.q, &b.qd);
    let mut clean = RobotData::new(&model);
    kinematics::forward_velocities(&model, &mut clean, &b.q, &b.qd);
    assert_eq!(
        rnea::bias_forces_with_kinematics(&model, &mut data),
        rnea::bias_forces_with_kinematics(&model, &mut clean)
    );
    assert_eq!(
        rnea::rnea_with_kinematics(&model, &mut data, &b.qdd),
        rnea::rnea_with_kinematics(&model, &mut clean, &b.qdd)
    );
    assert_eq!(
        crba::mass_matrix_at_current_kinematics(&model, &mut data),
        crba::mass_matrix_at_current_kinematics(&model, &mut clean)
    );
    // A new mass matrix drops the old factor.
    assert!(!factor::is_factored(&data));
    let mut x = vec![1.0; n];
    factor::solve(&data, &mut x);
    assert!(x.iter().all(|v| v.is_nan()));
}

#[test]
#[should_panic(expected = "forward_velocities")]
fn poses_alone_leave_no_velocities_to_reuse() {
    let model = wam::model().unwrap();
    let mut data = RobotData::new(&model);
    kinematics::forward_velocities(&model, &mut data, &wam::HOME, &[0.1; 7]);
    kinematics::forward_kinematics(&model, &mut data, &[0.2; 7]);
    rnea::bias_forces_with_kinematics(&model, &mut data);
}

#[test]
fn a_cycle_on_shared_kinematics_does_not_allocate() {
    let model = wam::model().unwrap();
    let n = model.dof_count();
    let mut data = RobotData::new(&model);
    let tool = model.link_index(wam::TOOL_LINK).unwrap();
    let mut jac = nalgebra::DMatrix::zeros(6, n);
    let mut rng = StdRng::seed_from_u64(9);
    let states: Vec<State> = (0..20).map(|_| random_state(&model, &mut rng)).collect();
    let zeros = vec![0.0; n];
    let mut x = vec![0.0; n];
    let before = tact_alloc_count::allocations();
    let mut checksum = 0.0;
    for s in &states {
        kinematics::forward_velocities(&model, &mut data, &s.q, &s.qd);
        jacobian::jacobian_at_point(&model, &data, tool, &Point3::origin(), &mut jac);
        checksum += jacobian::point_bias_acceleration(&data, tool, &Point3::origin())
            .0
            .x;
        push(&model, &mut data, s);
        checksum += rnea::rnea_with_kinematics(&model, &mut data, &zeros)[0];
        checksum += rnea::bias_forces_with_kinematics(&model, &mut data)[1];
        checksum += rnea::rnea_with_kinematics(&model, &mut data, &s.qdd)[2];
        crba::mass_matrix_at_current_kinematics(&model, &mut data);
        factor::factor_mass_matrix(&model, &mut data);
        x.copy_from_slice(&s.qdd);
        factor::solve(&data, &mut x);
        factor::half_solve(&data, &mut x);
        checksum += x[3] + jac[(0, 0)];
    }
    let made = tact_alloc_count::allocations() - before;
    assert!(checksum.is_finite());
    assert_eq!(made, 0, "{made} allocations in {} cycles", states.len());
}

#[test]
fn a_wrench_on_the_massless_tool_frame_acts_on_its_link() {
    // The tool plate is a massless frame on a fixed joint (which the passes skip): a force at a
    // point of it is the same force at the same point of link 7, and −Jᵀ f at that point.
    let model = wam::model().unwrap();
    let n = model.dof_count();
    let tool = model.link_index(wam::TOOL_LINK).unwrap();
    let link7 = model.link(tool).parent.unwrap();
    let mut rng = StdRng::seed_from_u64(77);
    let (mut a, mut b) = (RobotData::new(&model), RobotData::new(&model));
    let mut jac = nalgebra::DMatrix::zeros(6, n);
    for _ in 0..100 {
        let s = random_state(&model, &mut rng);
        let f = Vector3::new(3.0, -7.0, 12.0);
        let torque = Vector3::new(0.5, 0.2, -0.4);
        for (data, link) in [(&mut a, tool), (&mut b, link7)] {
            kinematics::forward_velocities(&model, data, &s.q, &s.qd);
            let x = data.point_in_world(tool, &Point3::new(0.02, -0.01, 0.05));
            data.clear_external_wrenches();
            data.add_wrench_at_point(&model, link, &f, &torque, &x);
        }
        let ta = rnea::rnea_with_kinematics(&model, &mut a, &s.qdd).clone();
        let tb = rnea::rnea_with_kinematics(&model, &mut b, &s.qdd).clone();
        assert!(
            relative(ta.as_slice(), tb.as_slice()) < 1e-12,
            "{ta} vs {tb}"
        );
        let full = rnea::rnea(&model, &mut a, &s.q, &s.qd, &s.qdd).clone();
        assert!(
            relative(full.as_slice(), tb.as_slice()) < 1e-12,
            "{full} vs {tb}"
        );
        // τ(wrench) − τ(none) = −Jᵀ (f, m) at the point.
        let x = a.point_in_world(tool, &Point3::new(0.02, -0.01, 0.05));
        let point_in_tool = a.link_in_world(tool).inverse_transform_point(&x);
        jacobian::jacobian_at_point(&model, &a, tool, &point_in_tool, &mut jac);
        a.clear_external_wrenches();
        let free = rnea::rnea(&model, &mut a, &s.q, &s.qd, &s.qdd).clone();
        let wrench =
            nalgebra::DVector::from_column_slice(&[f.x, f.y, f.z, torque.x, torque.y, torque.z]);
        let expected = free - jac.transpose() * wrench;
        assert!(
            relative(full.as_slice(), expected.as_slice()) < 1e-12,
            "{full} vs {expected}"
        );
    }
}
