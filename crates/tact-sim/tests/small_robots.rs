//! Robots other than the WAM (issue 12, item 6): a 3-DOF and a 6-DOF serial chain written here as URDF, with
//! primitive collision shapes (boxes, cylinders, spheres), masses and inertias of aluminium-and-motor links of
//! their size (some with products of inertia and rotated inertial frames), revolute joints about various
//! axes (some in rotated joint frames), effort and speed limits. For each:
//!
//! 1. tact-robot's forward kinematics, Jacobians, J̇q̇, mass matrix (CRBA, with armature), bias forces and
//!    RNEA with external wrenches agree with MuJoCo loading the same file, to the WAM's tolerance
//!    (`tests/mujoco_agreement.rs`: 1e-9, norm-wise relative);
//! 2. gravity compensation computed by tact-robot holds the robot in MuJoCo for 5 s ([`hold_pose`]);
//!
//! and the 6-DOF chain carries the tray under both modes in the full scene ([`TaskSetup::synthetic_for`]).
//!
//! Measured (this machine): every agreement error under 1e-14; over the 5 s hold the 6-DOF arm drifts
//! 2e-13 rad and its flange 3e-14 m, the 3-DOF chain not at all (0 to round-off), against falls of 0.9 and
//! 0.57 m without compensation.
use std::path::PathBuf;
use std::sync::atomic::{AtomicUsize, Ordering};

use tact_robot::{ModelOptions, RobotModel, UrdfSource};
use tact_sim::controllers::{ControllerKind, build_controller};
use tact_sim::run::{RunSettings, run};
use tact_sim::scenario::ScenarioPlan;
use tact_sim::{RobotSpec, SimError, TaskSetup, hold_pose};
use tact_skill::Task;

/// A 3-DOF spatial chain, 0.85 m tall at q = 0: base yaw (z), a shoulder about y in a joint frame tilted by
/// 0.3 rad about x, an elbow about x; a box base, cylinder and box links, a sphere at the tip.
const THREE_DOF: &str = include_str!("robots/chain3.urdf");

/// A 6-DOF arm, 1.3 m tall at q = 0 (shoulder at 0.35 m, a 0.45 m upper arm, a 0.4 m forearm, a 0.16 m
/// wrist): base yaw (z), shoulder and elbow (y), wrist roll (z) in a joint frame turned a quarter turn about
/// z, wrist pitch about x of that frame, flange roll about −z. Cylinders, a sphere and boxes.
const SIX_DOF: &str = include_str!("robots/arm6.urdf");

/// The 6-DOF arm's rotor inertias [kg·m²] (URDF has no field for them: added on both sides).
const SIX_DOF_ARMATURE: [f64; 6] = [0.12, 0.12, 0.05, 0.01, 0.01, 0.004];

/// The WAM's tolerance of `tests/mujoco_agreement.rs`.
const TOLERANCE: f64 = 1e-9;
const STATES: usize = 1000;

/// Writes `text` to a file of its own in the temporary directory (MuJoCo loads from files).
fn write_urdf(name: &str, text: &str) -> PathBuf {
    static COUNTER: AtomicUsize = AtomicUsize::new(0);
    let k = COUNTER.fetch_add(1, Ordering::Relaxed);
    let path = std::env::temp_dir().join(format!(
        "tact-small-robot-{}-{k}-{name}.urdf",
        std::process::id()
    ));
    std::fs::write(&path, text).unwrap();
    path
}

fn load_model(path: &PathBuf, armature: &[f64]) -> RobotModel {
    let options = ModelOptions {
        armature: Some(armature.to_vec()),
        ..ModelOptions::default()
    };
    tact_robot::urdf::from_file(path, &options).unwrap()
}

/// Kinematics and dynamics of `urdf` in tact-robot and in MuJoCo, over 1000 random states within the
/// limits ([`tact_sim::agreement`], as `tests/mujoco_agreement.rs` checks the WAM).
fn agree_with_mujoco(robot: &str, urdf: &str, armature: &[f64]) {
    let path = write_urdf(robot, urdf);
    let model = load_model(&path, armature);
    assert_eq!(model.dof_count(), armature.len());
    let mj = tact_sim::load_robot(&UrdfSource::File(path.clone()), armature).unwrap();
    let a = tact_sim::agreement::agree_with_mujoco(&model, &mj, armature, STATES, 2010).unwrap();
    print!("{robot}:\n{a}");
    assert_eq!(a.quantities.len(), 8);
    for q in &a.quantities {
        assert!(
            q.max_relative_error <= TOLERANCE,
            "{robot} {}: relative error {:.3e} > {TOLERANCE:e}",
            q.name,
            q.max_relative_error
        );
    }
    std::fs::remove_file(&path).ok();
}

/// τ = g(q) from tact-robot, applied in MuJoCo at 1 kHz for 5 s from `q0`: the robot stays put, while without
/// the compensation it falls.
fn holds_under_gravity_compensation(robot: &str, urdf: &str, armature: &[f64], q0: &[f64]) {
    /// Largest drift accepted over the 5 s: of any joint \[rad\], of the tool link's origin \[m\].
    const JOINT_DRIFT: f64 = 1e-9;
    const TOOL_DRIFT: f64 = 1e-9;
    let path = write_urdf(robot, urdf);
    let model = load_model(&path, armature);
    let tool = model.link_count() - 1;
    let spec = RobotSpec::from_urdf(&path).unwrap();
    assert_eq!(
        model.link(tool).name,
        spec.tool_link,
        "the end of the chain"
    );
    let r = hold_pose(&model, &UrdfSource::File(path.clone()), tool, q0, 5.0).unwrap();
    println!(
        "{robot}: hold 5 s: joint drift {:.2e} rad, tool drift {:.2e} m, uncompensated drop {:.3} m, \
         |g_tact − g_MuJoCo| {:.2e} N·m, peak torque {:.2} N·m",
        r.max_joint_drift,
        r.max_tool_drift,
        r.uncompensated_tool_drop,
        r.max_gravity_mismatch,
        r.peak_torque
    );
    assert_eq!(r.steps, 5000);
    assert!(r.max_gravity_mismatch < 1e-12, "{robot}: {r:?}");
    assert!(r.max_joint_drift < JOINT_DRIFT, "{robot}: {r:?}");
    assert!(r.max_tool_drift < TOOL_DRIFT, "{robot}: {r:?}");
    assert!(r.uncompensated_tool_drop > 0.1, "{robot}: {r:?}");
    std::fs::remove_file(&path).ok();
}

#[test]
fn three_dof_chain_agrees_with_mujoco() {
    agree_with_mujoco("chain3", THREE_DOF, &[0.0; 3]);
}

#[test]
fn six_dof_arm_agrees_with_mujoco() {
    agree_with_mujoco("arm6", SIX_DOF, &SIX_DOF_ARMATURE);
}

#[test]
fn three_dof_chain_holds_under_gravity_compensation() {
    holds_under_gravity_compensation("chain3", THREE_DOF, &[0.0; 3], &[0.4, 0.9, -1.1]);
}

#[test]
fn six_dof_arm_holds_under_gravity_compensation() {
    holds_under_gravity_compensation(
        "arm6",
        SIX_DOF,
        &SIX_DOF_ARMATURE,
        &[0.3, 0.7, 1.2, -0.4, 0.8, 0.5],
    );
}

/// A robot spec from a URDF: its dof count, the end of its chain as the tool link, the checks of its
/// per-dof vectors and tool link, and a start it cannot reach refused by type.
#[test]
fn a_spec_from_any_urdf() {
    let path = write_urdf("chain3-spec", THREE_DOF);
    let spec = RobotSpec::from_urdf(&path).unwrap();
    assert_eq!(spec.tool_link, "c3_tip");
    assert_eq!(spec.armature, vec![0.0; 3]);
    assert_eq!(spec.ik_seeds.len(), 5);
    assert!(spec.ik_seeds.iter().all(|s| s.len() == 3));
    // Mid-range, then ±0.3 of each half range.
    assert_eq!(spec.ik_seeds[0], vec![0.0; 3]);
    assert_eq!(spec.ik_seeds[1], vec![0.3 * 2.8, -0.3 * 2.0, 0.3 * 2.4]);
    let model = spec.load().unwrap();
    assert_eq!(model.dof_count(), 3);

    let wrong = RobotSpec {
        joint_friction: vec![0.0; 7],
        ..spec.clone()
    };
    assert!(
        matches!(
            wrong.load(),
            Err(SimError::DofCount {
                given: 7,
                dofs: 3,
                ..
            })
        ),
        "{:?}",
        wrong.load()
    );
    let mut wrong = spec.clone();
    wrong.tool_link = "wam_tool".into();
    let err = wrong.load().unwrap_err();
    assert!(err.to_string().contains("wam_tool"), "{err:?}");

    // The 3-DOF chain cannot hold the tray level at its start (0.45, 0.40, 0.50) m.
    let err = TaskSetup::synthetic_for(&spec, Task::Tray, 3, 1).unwrap_err();
    match err {
        SimError::OutOfReach { target, ik_error } => {
            assert!((target[0] - 0.45).abs() < 0.05, "{target:?}");
            assert!(ik_error > 1e-4, "{ik_error}");
            println!("chain3: tray start {target:?} out of reach, IK error {ik_error:.3} m");
        }
        other => panic!("{other:?}"),
    }
    std::fs::remove_file(&path).ok();
}

/// The 6-DOF arm in the full scene under mode (a) and mode (b): it carries the tray (learned from synthetic
/// demonstrations, as on the WAM) to its goal within 2 cm (measured: 1.0 mm in both modes, on time), with
/// finite torques within its effort limits, its joint limits held and no fallback.
#[test]
fn six_dof_arm_carries_the_tray_under_both_modes() {
    let path = write_urdf("arm6-tray", SIX_DOF);
    let mut spec = RobotSpec::from_urdf(&path).unwrap();
    spec.armature = SIX_DOF_ARMATURE.to_vec();
    let setup = TaskSetup::synthetic_for(&spec, Task::Tray, 7, 1).unwrap();
    assert_eq!(setup.robot.dof_count(), 6);
    assert_eq!(setup.tool_link_name(), "a6_flange");
    assert_eq!(setup.scene.urdf, UrdfSource::File(path.clone()));
    assert_eq!(setup.robot.armature(), SIX_DOF_ARMATURE.as_slice());
    for kind in [ControllerKind::Superposition, ControllerKind::QpStrict] {
        let mut controller = build_controller(kind, &setup, &Default::default()).unwrap();
        let plan = ScenarioPlan::undisturbed(setup.duration());
        let result = run(
            &setup,
            controller.as_mut(),
            &plan,
            Default::default(),
            &RunSettings::default(),
        )
        .unwrap();
        let m = &result.metrics;
        println!(
            "arm6 tray, {}: completed at {:?} s (nominal {:.2} s), final error {:.1} mm, peak torque \
             {:.1} N·m, {} saturated steps, {} fallbacks",
            kind.name(),
            m.completion_time_s,
            setup.duration(),
            m.final_error_m * 1e3,
            m.peak_torque_nm,
            m.saturated_steps,
            m.fallbacks
        );
        assert!(m.completion_time_s.is_some(), "{m:?}");
        assert!(m.final_error_m < 0.02, "{m:?}");
        assert_eq!(m.fallbacks, 0);
        assert_eq!(m.joint_limit_violation_rad, 0.0, "{m:?}");
        let limits = setup.robot.limits();
        for row in &result.log {
            assert_eq!(row.tau.len(), 6);
            for (t, l) in row.tau.iter().zip(limits) {
                assert!(t.is_finite() && t.abs() <= l.effort, "{t} at {}", row.t);
            }
        }
        assert_eq!(
            result.log_columns().len(),
            14 + 6 + 1 + result.mode_fields.len() + 6 + 24
        );
    }
    std::fs::remove_file(&path).ok();
}
