//! The task sizing of each robot (`tact_control::sizing`), derived again from its URDF and the poses of the
//! tray and ironing tasks: the robot's operational inertia at the controlled point and its force capacity
//! there give m_T and f_max, and those the stiffness range. The constants in `sizing::WAM` and
//! `sizing::PANDA` and `sizing::FR3` must be these numbers, rounded.
use std::sync::Arc;

use nalgebra::{Point3, UnitQuaternion, Vector3};
use tact::control::sizing::{self, TaskSizing};
use tact::robot::{RobotData, ik};
use tact::sim::RobotSpec;
use tact::sim::run::TaskSetup;
use tact::skill::Task;

/// Joint positions along the mean demonstration of `task`, at 21 fractions of the movement, by IK chained
/// from the task's start pose.
fn task_poses(spec: &RobotSpec, task: Task) -> (TaskSetup, Vec<Vec<f64>>) {
    let setup = TaskSetup::synthetic_for(spec, task, 7, 1).unwrap();
    let robot = Arc::clone(&setup.robot);
    let demos = tact::skill::synthetic::generate(task, 7, 1).unwrap();
    let tool = setup.tool_link;
    let mut data = RobotData::new(&robot);
    let mut q = setup.q_start.clone();
    let mut poses = Vec::new();
    for k in 0..=20 {
        let f = k as f64 / 20.0;
        let mut target = Vector3::zeros();
        for d in &demos {
            let n = ((d.samples() - 1) as f64 * f).round() as usize;
            target += Vector3::from_column_slice(&d.position()[3 * n..3 * n + 3]);
        }
        target /= demos.len() as f64;
        let o = d_orientation(&demos[0], f);
        let origin = target - o * Vector3::from(setup.tool_point);
        let s = ik::solve(
            &robot,
            &mut data,
            tool,
            &origin,
            Some(&o),
            &q,
            &Default::default(),
        );
        assert!(
            s.converged,
            "{task:?} at {f}: IK error {}",
            s.position_error
        );
        q = s.q.clone();
        poses.push(s.q);
    }
    (setup, poses)
}

fn d_orientation(d: &tact::skill::Demonstration, f: f64) -> UnitQuaternion<f64> {
    let o = d.orientation().unwrap();
    let n = ((o.len() - 1) as f64 * f).round() as usize;
    let q = o[n];
    UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(q[0], q[1], q[2], q[3]))
}

/// The mean eigenvalue of Λ at the controlled point and the force capacity F_cap over both tasks' poses on
/// `spec`'s robot ([`sizing::measure`]).
fn derive(spec: &RobotSpec) -> (f64, f64) {
    let robot = spec.load().unwrap();
    let tool = robot.link_index(&spec.tool_link).unwrap();
    let mut data = RobotData::new(&robot);
    // Both tasks' controlled points differ (the tray, the iron's sole): the mean over all their poses.
    let (mut sum, mut count, mut capacity) = (0.0, 0usize, f64::INFINITY);
    for task in [Task::Tray, Task::Ironing] {
        let (setup, poses) = task_poses(spec, task);
        let point = Point3::from(setup.tool_point);
        let m = sizing::measure(&robot, &mut data, tool, &point, &poses).unwrap();
        println!(
            "{task:?}: Λ eigenvalues {:.2} to {:.2} kg, force capacity {:.1} N",
            m.inertia_range.0, m.inertia_range.1, m.force_capacity
        );
        sum += m.mean_inertia * poses.len() as f64;
        count += poses.len();
        capacity = capacity.min(m.force_capacity);
    }
    (sum / count as f64, capacity)
}

/// `given` is what [`derive`] gives on `spec`'s robot, rounded.
fn check_sizing(name: &str, spec: &RobotSpec, given: TaskSizing) {
    assert_eq!(spec.sizing, given, "{name}'s spec carries its sizing");
    let (mean, capacity) = derive(spec);
    let derived = TaskSizing::from_mass_and_force(given.virtual_mass, given.max_repulsion);
    println!(
        "{name}: mean Λ eigenvalue {mean:.3} kg, F_cap {capacity:.1} N; sizing {given:?}; from its m_T and f_max: κ ∈ [{:.1}, {:.1}]",
        derived.stiffness_min, derived.stiffness_max
    );
    // m_T is the mean eigenvalue of Λ to the 0.1 kg it is given in.
    assert!((given.virtual_mass - mean).abs() <= 0.05, "{name}: {mean}");
    // f_max leaves at least half the force capacity free.
    assert!(given.max_repulsion <= capacity / 2.0, "{name}: {capacity}");
    // The range is the one the hold and yield distances give.
    assert!((derived.stiffness_min - given.stiffness_min).abs() < 1e-9);
    assert!((derived.stiffness_max - given.stiffness_max).abs() < 1e-9);
}

#[test]
fn the_wam_sizing_is_derived_from_its_inertia_and_torque_limits() {
    check_sizing("WAM", &RobotSpec::wam(), sizing::WAM);
}

#[test]
fn the_panda_sizing_is_derived_from_its_inertia_and_torque_limits() {
    check_sizing("Panda", &RobotSpec::panda(), sizing::PANDA);
}

#[test]
fn the_fr3_sizing_is_derived_from_its_inertia_and_torque_limits() {
    check_sizing("FR3", &RobotSpec::fr3(), sizing::FR3);
}
