//! Which joint comes closest to (or passes) its limit in an undisturbed mode (a) run of each task.
use std::sync::Arc;
use tact_sim::controllers::{ControllerKind, ControllerOptions, build_controller};
use tact_sim::run::{RunSettings, TaskSetup, run};
use tact_sim::scenario::{Scenario, ScenarioPlan};
use tact_skill::Task;

fn main() {
    let robot = Arc::new(tact_robot::wam::model().unwrap());
    for task in [Task::Tray, Task::Ironing] {
        let setup = TaskSetup::synthetic(Arc::clone(&robot), task, 7, 1).unwrap();
        let mut c = build_controller(
            ControllerKind::Superposition,
            &setup,
            &ControllerOptions::default(),
        )
        .unwrap();
        let plan = ScenarioPlan::new(Scenario::None, setup.duration(), &[]);
        let r = run(&setup, c.as_mut(), &plan, None, &RunSettings::default()).unwrap();
        println!(
            "{task:?} start {:?}",
            setup
                .q_start
                .iter()
                .map(|v| (v * 100.0).round() / 100.0)
                .collect::<Vec<_>>()
        );
        println!(
            "  limits {:?}",
            robot
                .limits()
                .iter()
                .map(|l| (l.position_lower, l.position_upper))
                .collect::<Vec<_>>()
        );
        println!("  violation {}", r.metrics.joint_limit_violation_rad);
    }
}
