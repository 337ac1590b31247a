//! The task's load in the controllers' model: tact-robot's model with the task object's payload on the
//! tool link ([`tact_robot::RobotModel::with_payload`]) against MuJoCo's scene, which carries the object
//! as a body of its own, and gravity compensation from each model holding the loaded arm.
use std::sync::Arc;

use tact_robot::{Payload, RobotData, jacobian, kinematics, rnea, wam};
use tact_sim::agreement::agree_with_mujoco;
use tact_sim::scene::{SceneSpec, TaskObject, build_scene};
use tact_sim::{RobotSpec, TaskSetup};
use tact_skill::Task;

/// With the payload on the tool link, tact-robot's kinematics and dynamics are MuJoCo's on the scene
/// with the tray (and the iron) attached, to round-off; without it the mass matrix and the gravity
/// torques differ by the object's share (the check can fail).
#[test]
fn the_loaded_model_is_mujocos_scene_with_the_object_attached() {
    let spec = RobotSpec::wam();
    let bare = wam::model().unwrap();
    let tool = bare.link_index(wam::TOOL_LINK).unwrap();
    for object in [TaskObject::Tray, TaskObject::Iron] {
        let scene = build_scene(&bare, &SceneSpec::for_object(&spec, object)).unwrap();
        let loaded = bare.with_payload(tool, &object.payload()).unwrap();
        let with = agree_with_mujoco(&loaded, &scene.model, &spec.armature, 40, 7).unwrap();
        assert!(with.worst() < 1e-12, "{object:?} with its payload:\n{with}");
        let without = agree_with_mujoco(&bare, &scene.model, &spec.armature, 40, 7).unwrap();
        let error = |name: &str| {
            without
                .quantities
                .iter()
                .find(|q| q.name == name)
                .map(|q| q.max_relative_error)
                .unwrap()
        };
        assert!(
            error("gravity torques") > 1e-3,
            "{object:?} without:\n{without}"
        );
        assert!(
            error("mass matrix") > 1e-5,
            "{object:?} without:\n{without}"
        );
        assert!(
            error("link positions") < 1e-12,
            "{object:?} without:\n{without}"
        );
    }
}

/// The tool point's acceleration in MuJoCo at rest under τ = g(q) of `model` (J q̈, J̇q̇ = 0 at rest)
/// \[m/s²\], and the tool's largest drift over one second of that compensation \[m\]. The joints' dry
/// friction is off, so that it cannot hold a residual the model leaves.
fn sag(setup: &TaskSetup, model: &tact_robot::RobotModel) -> (f64, f64) {
    let mut scene = setup.build_scene().unwrap();
    scene.model.dof_frictionloss_mut().fill(0.0);
    let n = model.dof_count();
    let mut sim = scene.model.make_data();
    sim.qpos_mut()[..n].copy_from_slice(&setup.q_start);
    let mut data = RobotData::new(model);
    let point = nalgebra::Point3::from(setup.tool_point);
    let tool_at = |data: &mut RobotData, q: &[f64]| {
        kinematics::forward_kinematics(model, data, q);
        data.point_in_world(setup.tool_link, &point).coords
    };
    let start = tool_at(&mut data, &setup.q_start);
    let mut jac = nalgebra::DMatrix::zeros(6, n);
    let (mut first, mut drift) = (None, 0.0f64);
    for _ in 0..1000 {
        sim.forward();
        let q: Vec<f64> = sim.qpos()[..n].to_vec();
        let g = rnea::gravity_torques(model, &mut data, &q).clone();
        sim.ctrl_mut()[..n].copy_from_slice(g.as_slice());
        sim.forward();
        if first.is_none() {
            kinematics::forward_kinematics(model, &mut data, &q);
            jacobian::jacobian_at_point(model, &data, setup.tool_link, &point, &mut jac);
            let qdd = nalgebra::DVector::from_column_slice(&sim.qacc()[..n]);
            first = Some((jac.rows(0, 3) * qdd).norm());
        }
        sim.step();
        let q: Vec<f64> = sim.qpos()[..n].to_vec();
        drift = drift.max((tool_at(&mut data, &q) - start).norm());
    }
    (first.unwrap_or(f64::NAN), drift)
}

/// The hold no longer sags: gravity compensation from the loaded model holds the arm with the tray at
/// the task's start (the tool point's acceleration at round-off, no drift over a second); from the bare
/// model the tray's 2.9 N pull the tool down at about 1 m/s² (its weight through the operational
/// inertia at the tool) and the arm falls.
#[test]
fn the_hold_no_longer_sags_with_the_tray_in_the_model() {
    let setup = TaskSetup::synthetic(Arc::new(wam::model().unwrap()), Task::Tray, 3, 1).unwrap();
    assert_eq!(setup.payload, TaskObject::Tray.payload());
    let (loaded_a, loaded_drift) = sag(&setup, &setup.robot);
    let (bare_a, bare_drift) = sag(&setup, &setup.urdf_robot);
    println!(
        "tray at the start, τ = g(q): tool acceleration {loaded_a:.2e} m/s² with the payload, \
         {bare_a:.3} m/s² without; drift over 1 s {loaded_drift:.2e} m with, {bare_drift:.3} m without"
    );
    // The unmodelled weight m·g through the tool's mobility Λ⁻¹ = J M⁻¹ Jᵀ: between Λ's extremes.
    assert!(bare_a > 0.5 && bare_a < 5.0, "{bare_a}");
    assert!(bare_drift > 0.01, "{bare_drift}");
    // MuJoCo sees the forces the model holds: round-off only.
    assert!(loaded_a < 1e-9, "{loaded_a}");
    assert!(loaded_drift < 1e-9, "{loaded_drift}");
}

/// A declared payload replaces the task's in the controllers' model (the scene keeps the tray), and a
/// bad one is refused naming the value.
#[test]
fn a_declared_payload_replaces_the_tasks() {
    let setup = TaskSetup::synthetic(Arc::new(wam::model().unwrap()), Task::Tray, 3, 1).unwrap();
    let heavier = setup
        .clone()
        .with_payload(Payload::point(1.3, [0.0, 0.0, 0.01]))
        .unwrap();
    let none = setup.clone().with_payload(Payload::none()).unwrap();
    assert!((heavier.robot.moving_mass() - none.robot.moving_mass() - 1.3).abs() < 1e-12);
    assert!((setup.robot.moving_mass() - none.robot.moving_mass() - 0.3).abs() < 1e-12);
    assert_eq!(none.robot.moving_mass(), setup.urdf_robot.moving_mass());
    assert_eq!(heavier.scene.object, TaskObject::Tray);
    let e = setup
        .clone()
        .with_payload(Payload::point(f64::NAN, [0.0; 3]))
        .unwrap_err();
    assert!(e.to_string().contains("payload mass NaN kg"), "{e}");
}
