//! Deviation of mode (a) on the tray for a user looking away at several phases of the path.
use std::sync::Arc;
use tact_sim::controllers::{ControllerKind, ControllerOptions, build_controller};
use tact_sim::run::{RunSettings, TaskSetup, run};
use tact_sim::scenario::{Gaze, Scenario, ScenarioPlan};
use tact_skill::Task;

fn main() {
    let robot = Arc::new(tact_robot::wam::model().unwrap());
    let setup = TaskSetup::synthetic(Arc::clone(&robot), Task::Tray, 7, 1).unwrap();
    let mut c = build_controller(
        ControllerKind::Superposition,
        &setup,
        &ControllerOptions::default(),
    )
    .unwrap();
    let base = run(
        &setup,
        c.as_mut(),
        &ScenarioPlan::new(Scenario::None, setup.duration(), &[]),
        None,
        &RunSettings::default(),
    )
    .unwrap();
    for f in [0.1, 0.2, 0.25, 0.35, 0.45, 0.6, 0.7, 0.8, 0.9] {
        let sc = Scenario::Intrude {
            head_at: f,
            head_offset: 0.3,
            gaze: Gaze::Away,
        };
        let plan = ScenarioPlan::new(sc, setup.duration(), &base.tool_path);
        let r = run(
            &setup,
            c.as_mut(),
            &plan,
            Some(&base.tool_path),
            &RunSettings::default(),
        )
        .unwrap();
        println!(
            "head_at {f}: dev {:.1} mm riskint {:.2} final {:.1} mm",
            r.metrics.max_deviation_m * 1e3,
            r.metrics.risk_integral_s,
            r.metrics.final_error_m * 1e3
        );
    }
}
