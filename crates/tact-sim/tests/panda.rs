//! The Franka Emika Panda, `models/panda.urdf` through [`RobotSpec::panda`], and the Franka Research 3,
//! `models/fr3.urdf` through [`RobotSpec::fr3`], by the same checks:
//!
//! 1. its kinematics and dynamics in tact-robot agree with MuJoCo loading the same file on 1000 random states
//!    within the limits, to the WAM's tolerance (`tests/mujoco_agreement.rs`: 1e-9, norm-wise relative);
//! 2. gravity compensation computed by tact-robot holds it in MuJoCo for 5 s ([`hold_pose`]);
//! 3. both tasks complete on it under mode (a) and mode (b) strict in the full scene, with its torque
//!    limits (87 / 12 N·m), its joint position limits and, in mode (b), libfranka's torque-rate limit of
//!    1000 N·m/s held on every cycle.
use nalgebra::Vector3;
use tact_robot::{RobotData, kinematics};
use tact_sim::controllers::{ControllerKind, build_controller};
use tact_sim::run::{RunResult, RunSettings, run};
use tact_sim::scenario::ScenarioPlan;
use tact_sim::{RobotSpec, TaskSetup, hold_pose, panda};
use tact_skill::Task;

/// The WAM's tolerance of `tests/mujoco_agreement.rs`.
const TOLERANCE: f64 = 1e-9;
const STATES: usize = 1000;

#[test]
fn the_panda_loads_with_menagerie_masses_and_franka_limits() {
    let spec = RobotSpec::panda();
    assert_eq!(RobotSpec::by_name("panda"), Some(spec.clone()));
    assert_eq!(RobotSpec::by_name("wam"), Some(RobotSpec::wam()));
    assert_eq!(RobotSpec::by_name("ur5"), None);
    let mj = tact_sim::load_robot(&spec.urdf, &spec.armature).unwrap();
    assert_eq!(mj.ffi().nq, 7);
    assert_eq!(mj.ffi().nbody, 10, "world, base, 7 links, flange");
    let total: f64 = mj.body_mass().iter().sum();
    // Menagerie's seven link masses.
    assert!((total - 16.062132).abs() < 1e-9, "moving mass {total}");
    assert_eq!(mj.dof_armature(), &panda::ARMATURE);
    let model = panda::model().unwrap();
    let effort: Vec<f64> = model.limits().iter().map(|l| l.effort).collect();
    assert_eq!(effort, [87.0, 87.0, 87.0, 87.0, 12.0, 12.0, 12.0]);
    let velocity: Vec<f64> = model.limits().iter().map(|l| l.velocity).collect();
    assert_eq!(velocity, [2.175, 2.175, 2.175, 2.175, 2.61, 2.61, 2.61]);
    let (lower, upper): (Vec<f64>, Vec<f64>) = model
        .limits()
        .iter()
        .map(|l| (l.position_lower, l.position_upper))
        .unzip();
    assert_eq!(
        lower,
        [
            -2.8973, -1.7628, -2.8973, -3.0718, -2.8973, -0.0175, -2.8973
        ]
    );
    assert_eq!(
        upper,
        [2.8973, 1.7628, 2.8973, -0.0698, 2.8973, 3.7525, 2.8973]
    );
    // Franka's flange at q = 0: straight up, 0.088 m forward, 0.333 + 0.316 + 0.384 − 0.107 m high.
    let tool = spec.check(&model).unwrap();
    let mut data = RobotData::new(&model);
    kinematics::forward_kinematics(&model, &mut data, &[0.0; 7]);
    let p = data.link_in_world(tool).translation.vector;
    assert!((p - Vector3::new(0.088, 0.0, 0.926)).norm() < 1e-12, "{p}");
    // Mode (b) gives the 87 N·m joints the whole 1000 N·m/s, the 12 N·m wrist the same share of its effort.
    let efforts: Vec<f64> = model.limits().iter().map(|l| l.effort).collect();
    let rates = tact_control::params::joint_rate_limits(&efforts, spec.torque_rate_limit);
    assert_eq!(spec.torque_rate_limit, Some(panda::TORQUE_RATE_LIMIT));
    assert!((rates[0] - 1000.0).abs() < 1e-9, "{rates:?}");
    assert!((rates[6] - 1000.0 * 12.0 / 87.0).abs() < 1e-9, "{rates:?}");
}

#[test]
fn the_fr3_loads_with_menagerie_masses_and_franka_limits() {
    let spec = RobotSpec::fr3();
    assert_eq!(RobotSpec::by_name("fr3"), Some(spec.clone()));
    let mj = tact_sim::load_robot(&spec.urdf, &spec.armature).unwrap();
    assert_eq!(mj.ffi().nbody, 10, "world, base, 7 links, flange");
    let total: f64 = mj.body_mass().iter().sum();
    // Menagerie's seven link masses (franka_fr3/fr3.xml).
    assert!((total - 15.494813).abs() < 1e-9, "moving mass {total}");
    assert_eq!(mj.dof_armature(), &tact_robot::fr3::ARMATURE);
    let model = tact_robot::fr3::model().unwrap();
    let limits = model.limits();
    let effort: Vec<f64> = limits.iter().map(|l| l.effort).collect();
    assert_eq!(effort, [87.0, 87.0, 87.0, 87.0, 12.0, 12.0, 12.0]);
    let velocity: Vec<f64> = limits.iter().map(|l| l.velocity).collect();
    assert_eq!(velocity, [2.62, 2.62, 2.62, 2.62, 5.26, 4.18, 5.26]);
    let lower: Vec<f64> = limits.iter().map(|l| l.position_lower).collect();
    let upper: Vec<f64> = limits.iter().map(|l| l.position_upper).collect();
    assert_eq!(
        lower,
        [-2.7437, -1.7837, -2.9007, -3.0421, -2.8065, 0.5445, -3.0159]
    );
    assert_eq!(
        upper,
        [2.7437, 1.7837, 2.9007, -0.1518, 2.8065, 4.5169, 3.0159]
    );
    // The Panda's joint frames: the flange at q = 0 where the Panda's is.
    let tool = spec.check(&model).unwrap();
    let mut data = RobotData::new(&model);
    kinematics::forward_kinematics(&model, &mut data, &[0.0; 7]);
    let p = data.link_in_world(tool).translation.vector;
    assert!((p - Vector3::new(0.088, 0.0, 0.926)).norm() < 1e-12, "{p}");
    assert_eq!(spec.torque_rate_limit, Some(1000.0));
    assert_eq!(spec.sizing, tact_control::sizing::FR3);
}

/// Kinematics, Jacobians, J̇q̇, M, h, g and RNEA with wrenches on 1000 random states, each to 1e-9 of MuJoCo's
/// ([`tact_sim::agreement`]).
#[test]
fn the_panda_agrees_with_mujoco() {
    agrees_with_mujoco(&RobotSpec::panda());
}

#[test]
fn the_fr3_agrees_with_mujoco() {
    agrees_with_mujoco(&RobotSpec::fr3());
}

fn agrees_with_mujoco(spec: &RobotSpec) {
    let model = spec.load().unwrap();
    let mj = tact_sim::load_robot(&spec.urdf, &spec.armature).unwrap();
    let a =
        tact_sim::agreement::agree_with_mujoco(&model, &mj, &spec.armature, STATES, 2010).unwrap();
    print!("{}:\n{a}", spec.name);
    assert_eq!(a.states, STATES);
    assert_eq!(a.quantities.len(), 8);
    for q in &a.quantities {
        assert!(
            q.max_relative_error <= TOLERANCE,
            "{} {}: relative error {:.3e} > {TOLERANCE:e}",
            spec.name,
            q.name,
            q.max_relative_error
        );
    }
}

/// τ = g(q) from tact-robot, applied in MuJoCo at 1 kHz for 5 s from the ready pose and from both tasks'
/// start configurations: the Panda stays put, while without the compensation it falls.
#[test]
fn the_panda_holds_under_gravity_compensation() {
    holds_under_gravity_compensation(&RobotSpec::panda());
}

#[test]
fn the_fr3_holds_under_gravity_compensation() {
    holds_under_gravity_compensation(&RobotSpec::fr3());
}

fn holds_under_gravity_compensation(spec: &RobotSpec) {
    /// Largest drift accepted over the 5 s: of any joint \[rad\], of the flange \[m\] (the small robots'
    /// margins).
    const JOINT_DRIFT: f64 = 1e-9;
    const TOOL_DRIFT: f64 = 1e-9;
    let model = spec.load().unwrap();
    let tool = spec.check(&model).unwrap();
    let mut poses = vec![("ready", spec.home.clone())];
    for task in [Task::Tray, Task::Ironing] {
        let setup = TaskSetup::synthetic_for(spec, task, 7, 1).unwrap();
        poses.push((task.name(), setup.q_start.clone()));
    }
    for (name, q0) in poses {
        let r = hold_pose(&model, &spec.urdf, tool, &q0, 5.0).unwrap();
        println!(
            "{} at {name}: hold 5 s: joint drift {:.2e} rad, flange drift {:.2e} m, uncompensated drop \
             {:.3} m, |g_tact − g_MuJoCo| {:.2e} N·m, peak torque {:.2} N·m",
            spec.name,
            r.max_joint_drift,
            r.max_tool_drift,
            r.uncompensated_tool_drop,
            r.max_gravity_mismatch,
            r.peak_torque
        );
        assert_eq!(r.steps, 5000);
        assert!(r.max_gravity_mismatch < 1e-12, "{name}: {r:?}");
        assert!(r.max_joint_drift < JOINT_DRIFT, "{name}: {r:?}");
        assert!(r.max_tool_drift < TOOL_DRIFT, "{name}: {r:?}");
        assert!(r.uncompensated_tool_drop > 0.1, "{name}: {r:?}");
        assert!(r.peak_torque < 87.0, "{name}: {r:?}");
    }
}

/// The largest |τ_i(k) − τ_i(k−1)|/dt over a run, from its second cycle on [N·m/s], and the joint.
fn peak_torque_rate(result: &RunResult, dt: f64) -> (f64, usize) {
    let mut peak = (0.0f64, 0);
    for w in result.log.windows(2).skip(1) {
        for (i, (a, b)) in w[0].tau.iter().zip(&w[1].tau).enumerate() {
            let rate = (b - a).abs() / dt;
            if rate > peak.0 {
                peak = (rate, i);
            }
        }
    }
    peak
}

/// Both tasks on the Panda under mode (a) and mode (b) strict, undisturbed: each completes (the tray within
/// 2 cm of its goal; the iron within 2 cm once given time to settle, see below), with finite torques within the effort limits, its joint position limits held, no
/// fallback, and mode (b) within 1000 N·m/s on every joint on every cycle. Mode (a) has no rate limit of
/// its own: its peak rate is printed, and checked against the robot's limit too.
#[test]
fn both_tasks_complete_on_the_panda_within_its_limits() {
    both_tasks_complete_within_limits(&RobotSpec::panda());
}

#[test]
fn both_tasks_complete_on_the_fr3_within_its_limits() {
    both_tasks_complete_within_limits(&RobotSpec::fr3());
}

fn both_tasks_complete_within_limits(spec: &RobotSpec) {
    let spec = spec.clone();
    let mut final_errors = Vec::new();
    for task in [Task::Tray, Task::Ironing] {
        let setup = TaskSetup::synthetic_for(&spec, task, 7, 1).unwrap();
        assert_eq!(setup.tool_link_name(), spec.tool_link);
        assert_eq!(setup.sizing, spec.sizing);
        let dt = setup.scene.timestep;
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
            let (rate, joint) = peak_torque_rate(&result, dt);
            let first = result
                .log
                .first()
                .map_or(0.0, |r| r.tau.iter().fold(0.0f64, |a, t| a.max(t.abs())));
            println!(
                "{} {} / {}: completed at {:?} s (nominal {:.2} s), final error {:.1} mm, peak torque \
                 {:.1} N·m, {} saturated steps, peak torque rate {:.0} N·m/s (J{}), first torque {:.1} N·m, \
                 {} fallbacks",
                spec.name,
                task.name(),
                kind.name(),
                m.completion_time_s,
                setup.duration(),
                m.final_error_m * 1e3,
                m.peak_torque_nm,
                m.saturated_steps,
                rate,
                joint + 1,
                first,
                m.fallbacks
            );
            assert!(m.completion_time_s.is_some(), "{m:?}");
            final_errors.push((task, kind, m.final_error_m));
            assert_eq!(m.fallbacks, 0);
            assert_eq!(m.joint_limit_violation_rad, 0.0, "{m:?}");
            let limits = setup.robot.limits();
            for row in &result.log {
                for (t, l) in row.tau.iter().zip(limits) {
                    assert!(t.is_finite() && t.abs() <= l.effort, "{t} at {}", row.t);
                }
            }
            // The rate limit with 1e-6 of it for round-off in the QP's box.
            assert!(
                rate <= spec.torque_rate_limit.unwrap() * (1.0 + 1e-6),
                "{} / {}: {rate} N·m/s at J{}",
                task.name(),
                kind.name(),
                joint + 1
            );
        }
    }
    println!("final errors {final_errors:?}");
    for (task, kind, e) in final_errors {
        if task == Task::Tray {
            assert!(
                e < 0.02,
                "{} / {}: final error {e}",
                task.name(),
                kind.name()
            );
        }
    }
    // The iron lags in the table plane: there the Panda's learned stiffness is near its κ_min = 37.7/s²,
    // against which κ^V = 20/s is overdamped (slow time constant ≈ 0.5 s), so 0.5 s after the phase ends
    // the iron is still a few centimetres behind μ_K. Given 3 s to settle it ends within the 2 cm.
    let setup = TaskSetup::synthetic_for(&spec, Task::Ironing, 7, 1).unwrap();
    for kind in [ControllerKind::Superposition, ControllerKind::QpStrict] {
        let mut controller = build_controller(kind, &setup, &Default::default()).unwrap();
        let plan = ScenarioPlan::undisturbed(setup.duration());
        let settings = RunSettings {
            settle_time: 3.0,
            keep_log: false,
            ..RunSettings::default()
        };
        let m = run(
            &setup,
            controller.as_mut(),
            &plan,
            Default::default(),
            &settings,
        )
        .unwrap()
        .metrics;
        println!(
            "{} ironing / {}, 3 s to settle: final error {:.1} mm",
            spec.name,
            kind.name(),
            m.final_error_m * 1e3
        );
        assert!(m.final_error_m < 0.02, "{}: {m:?}", kind.name());
    }
}
