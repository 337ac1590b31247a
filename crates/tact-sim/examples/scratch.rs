use std::sync::Arc;
use tact_control::{ControllerParams, Superposition};
use tact_sim::run::{RunSettings, TaskSetup, run};
use tact_sim::scenario::{Scenario, ScenarioPlan};
use tact_skill::Task;

fn main() {
    let robot = Arc::new(tact_robot::wam::model().unwrap());
    for task in [Task::Tray, Task::Ironing] {
        let setup = TaskSetup::synthetic(Arc::clone(&robot), task, 7, 1).unwrap();
        println!(
            "{task:?} q_start {:?} duration {}",
            setup.q_start,
            setup.duration()
        );
        let params = ControllerParams {
            tool_point: setup.tool_point,
            ..ControllerParams::default()
        };
        let mut c =
            Superposition::new(Arc::clone(&robot), Arc::clone(&setup.skill), params).unwrap();
        let t0 = std::time::Instant::now();
        let base = run(
            &setup,
            &mut c,
            &ScenarioPlan::new(Scenario::None, setup.duration(), &[]),
            None,
            &RunSettings::default(),
        )
        .unwrap();
        println!("  none: {:?} wall {:?}", base.metrics, t0.elapsed());
        for name in [
            "early-attentive",
            "early-inattentive",
            "late-attentive",
            "late-inattentive",
            "walk-through",
            "push",
            "tracking-dropout",
        ] {
            let mut sc = Scenario::preset(name).unwrap();
            if name == "push" && task == Task::Tray {
                continue;
            }
            if name == "push" {
                sc = Scenario::Push {
                    force: 10.0,
                    direction: tact_sim::scenario::PushDirection::Parallel,
                };
            }
            let plan = ScenarioPlan::new(sc, setup.duration(), &base.tool_path);
            let r = run(
                &setup,
                &mut c,
                &plan,
                Some(&base.tool_path),
                &RunSettings::default(),
            )
            .unwrap();
            let m = &r.metrics;
            println!(
                "  {name}: dev {:.4} mind {:.3} compl {:?} final {:.4} peak {:.1} riskint {:.3} minα {:.2} sat {}",
                m.max_deviation_m,
                m.min_head_distance_m,
                m.completion_time_s,
                m.final_error_m,
                m.peak_torque_nm,
                m.risk_integral_s,
                m.min_phase_rate,
                m.saturated_steps
            );
        }
    }
}
