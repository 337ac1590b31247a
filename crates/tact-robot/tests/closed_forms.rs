//! Small robots whose dynamics are known in closed form, and J̇q̇ against finite differences.
use nalgebra::{DMatrix, Point3};
use tact_robot::{ModelOptions, RobotData, crba, jacobian, kinematics, rnea, urdf, wam};

/// A slider along x carrying a point-like mass, then a pendulum of length l with a point-like bob.
const SLIDER_PENDULUM: &str = r#"<robot name="cart">
<link name="world"/>
<link name="cart"><inertial><mass value="2"/><inertia ixx="1e-6" ixy="0" ixz="0" iyy="1e-6" iyz="0" izz="1e-6"/></inertial></link>
<link name="bob"><inertial><origin xyz="0 0 -0.5"/><mass value="0.5"/><inertia ixx="1e-6" ixy="0" ixz="0" iyy="1e-6" iyz="0" izz="1e-6"/></inertial></link>
<joint name="slide" type="prismatic"><parent link="world"/><child link="cart"/><axis xyz="1 0 0"/><limit lower="-5" upper="5" effort="100" velocity="10"/></joint>
<joint name="swing" type="continuous"><parent link="cart"/><child link="bob"/><axis xyz="0 1 0"/></joint>
</robot>"#;

#[test]
fn cart_pendulum_matches_its_equations_of_motion() {
    let model = urdf::from_str(SLIDER_PENDULUM, &ModelOptions::default()).unwrap();
    let mut data = RobotData::new(&model);
    let (mc, mb, l, g, i0) = (2.0, 0.5, 0.5, 9.81, 1e-6);
    for &(x, th, xd, thd, xdd, thdd) in &[
        (0.1, 0.3, -0.4, 1.2, 0.7, -2.0),
        (-1.0, -2.0, 2.0, -3.0, 0.0, 1.0),
    ] {
        let q = [x, th];
        let qd = [xd, thd];
        let qdd = [xdd, thdd];
        // Rotating (0, 0, −l) about +y by θ puts the bob at (x − l sinθ, −l cosθ); Lagrange's equations:
        let (s, c) = (f64::sin(th), f64::cos(th));
        let f = (mc + mb) * xdd - mb * l * c * thdd + mb * l * s * thd * thd;
        let tau = (mb * l * l + i0) * thdd - mb * l * c * xdd + mb * g * l * s;
        let out = rnea::rnea(&model, &mut data, &q, &qd, &qdd).clone();
        assert!((out[0] - f).abs() < 1e-12, "slider force {} vs {f}", out[0]);
        assert!(
            (out[1] - tau).abs() < 1e-12,
            "pendulum torque {} vs {tau}",
            out[1]
        );
        let m = crba::mass_matrix(&model, &mut data, &q);
        assert!((m[(0, 0)] - (mc + mb)).abs() < 1e-12);
        assert!((m[(0, 1)] + mb * l * c).abs() < 1e-12);
        assert!((m[(1, 1)] - (mb * l * l + i0)).abs() < 1e-12);
    }
}

#[test]
fn bias_acceleration_is_the_derivative_of_the_jacobian() {
    let model = wam::model().unwrap();
    let mut data = RobotData::new(&model);
    let n = model.dof_count();
    let link = model.link_index("wam_link5").unwrap();
    let point = Point3::new(0.02, -0.05, 0.25);
    let q = [0.3, -0.7, 0.9, 1.4, -0.6, 0.5, 1.1];
    let qd = [0.4, -0.6, 1.0, 0.7, -1.5, 2.0, 0.8];
    let h = 1e-6;
    let mut jp = DMatrix::zeros(6, n);
    let mut jm = DMatrix::zeros(6, n);
    let shifted =
        |sign: f64| -> Vec<f64> { q.iter().zip(&qd).map(|(a, b)| a + sign * h * b).collect() };
    kinematics::forward_kinematics(&model, &mut data, &shifted(1.0));
    jacobian::jacobian_at_point(&model, &data, link, &point, &mut jp);
    kinematics::forward_kinematics(&model, &mut data, &shifted(-1.0));
    jacobian::jacobian_at_point(&model, &data, link, &point, &mut jm);
    let jdot = (jp - jm) / (2.0 * h);
    let expected = jdot * nalgebra::DVector::from_column_slice(&qd);
    kinematics::forward_velocities(&model, &mut data, &q, &qd);
    let (lin, ang) = jacobian::point_bias_acceleration(&data, link, &point);
    for r in 0..3 {
        assert!(
            (lin[r] - expected[r]).abs() < 1e-7,
            "linear {r}: {} vs {}",
            lin[r],
            expected[r]
        );
        assert!(
            (ang[r] - expected[r + 3]).abs() < 1e-7,
            "angular {r}: {} vs {}",
            ang[r],
            expected[r + 3]
        );
    }
    // And the point's velocity is J q̇.
    let mut j = DMatrix::zeros(6, n);
    jacobian::jacobian_at_point(&model, &data, link, &point, &mut j);
    let v = j * nalgebra::DVector::from_column_slice(&qd);
    let pv = jacobian::point_velocity(&data, link, &point);
    assert!((pv - v.fixed_rows::<3>(0)).norm() < 1e-13);
}

#[test]
fn the_embedded_urdf_is_the_file() {
    let file = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../models/wam7.urdf");
    let on_disk = std::fs::read_to_string(file).unwrap();
    assert_eq!(on_disk, wam::URDF);
    let model = wam::model().unwrap();
    assert!((model.moving_mass() - 19.4588).abs() < 1e-4);
    assert_eq!(model.link_count(), 9, "base, 7 links, tool");
    assert_eq!(model.collision_shapes().len(), 10);
    let lim = model.limits();
    assert_eq!(lim[3].position_upper, std::f64::consts::PI);
    assert_eq!(lim[1].effort, 101.7);
    assert_eq!(lim[0].velocity, 0.75);
}

#[test]
fn inverse_kinematics_reaches_a_reachable_pose() {
    use nalgebra::Vector3;
    use tact_robot::ik;
    let model = wam::model().unwrap();
    let mut data = RobotData::new(&model);
    let tool = model.link_index(wam::TOOL_LINK).unwrap();
    let q_true = [0.4, 0.7, -0.3, 1.6, 0.2, 0.5, -0.4];
    kinematics::forward_kinematics(&model, &mut data, &q_true);
    let target = *data.link_in_world(tool);
    let seed = [0.0, 0.5, 0.0, 1.5, 0.0, 0.5, 0.0];
    let s = ik::solve(
        &model,
        &mut data,
        tool,
        &target.translation.vector,
        Some(&target.rotation),
        &seed,
        &ik::IkSettings::default(),
    );
    assert!(s.converged, "{s:?}");
    kinematics::forward_kinematics(&model, &mut data, &s.q);
    let reached = data.link_in_world(tool);
    assert!((reached.translation.vector - target.translation.vector).norm() < 1e-6);
    assert!(reached.rotation.angle_to(&target.rotation) < 1e-5);
    // Out of reach: not converged, but within the limits and finite.
    let far = ik::solve(
        &model,
        &mut data,
        tool,
        &Vector3::new(3.0, 0.0, 0.5),
        None,
        &seed,
        &ik::IkSettings::default(),
    );
    assert!(!far.converged && far.q.iter().all(|v| v.is_finite()));
}
