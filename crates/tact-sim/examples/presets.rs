//! Runs every scenario preset on both tasks with one controller and prints the headline metrics.
//! `cargo run --release -p tact-sim --example presets -- [superposition|qp-strict|qp-weighted] [barrier]`
use std::sync::Arc;
use tact_sim::controllers::{ControllerKind, ControllerOptions, build_controller};
use tact_sim::run::{RunSettings, TaskSetup, run};
use tact_sim::scenario::{PushDirection, Scenario, ScenarioPlan};
use tact_skill::Task;

fn main() {
    let robot = Arc::new(tact_robot::wam::model().unwrap());
    let kind = ControllerKind::parse(&std::env::args().nth(1).unwrap_or("superposition".into()))
        .expect("controller name");
    let barrier = std::env::args().nth(2).is_some();
    for task in [Task::Tray, Task::Ironing] {
        let setup = TaskSetup::synthetic(Arc::clone(&robot), task, 7, 1).unwrap();
        let mut c = build_controller(
            kind,
            &setup,
            &ControllerOptions {
                barrier,
                ..Default::default()
            },
        )
        .unwrap();
        let t0 = std::time::Instant::now();
        let plan = ScenarioPlan::new(Scenario::None, setup.duration(), &[]);
        let base = run(&setup, c.as_mut(), &plan, None, &RunSettings::default()).unwrap();
        println!("{task:?} none: {:?} wall {:?}", base.metrics, t0.elapsed());
        let mut names = vec![
            "early-attentive",
            "early-inattentive",
            "late-attentive",
            "late-inattentive",
            "walk-through",
            "tracking-dropout",
        ];
        if task == Task::Ironing {
            names.push("push");
            names.push("push-vertical");
        }
        for name in names {
            let sc = match name {
                "push" => Scenario::Push {
                    force: 10.0,
                    direction: PushDirection::Parallel,
                },
                "push-vertical" => Scenario::Push {
                    force: 10.0,
                    direction: PushDirection::Vertical,
                },
                _ => Scenario::preset(name).unwrap(),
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
            let m = &r.metrics;
            println!(
                "  {name}: dev {:.4} mind {:.3} compl {:?} final {:.4} peak {:.1} riskint {:.3} minα {:.2} sat {} fb {} lim {:.3} p99 {:.1}",
                m.max_deviation_m,
                m.min_head_distance_m,
                m.completion_time_s,
                m.final_error_m,
                m.peak_torque_nm,
                m.risk_integral_s,
                m.min_phase_rate,
                m.saturated_steps,
                m.fallbacks,
                m.joint_limit_violation_rad,
                m.cycle_us.p99
            );
        }
    }
}
