//! Runs every scenario preset on both tasks with one controller and prints the headline metrics.
//! `cargo run --release -p tact-study --example presets -- [superposition|qp-strict|qp-weighted] [barrier]`
use std::sync::Arc;

use tact_sim::controllers::{ControllerKind, ControllerOptions};
use tact_sim::run::{RunSettings, TaskSetup};
use tact_skill::Task;
use tact_study::{Disturbance, Reference, StudyController, scenarios};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let robot = Arc::new(tact_robot::wam::model()?);
    let name = std::env::args().nth(1).unwrap_or("superposition".into());
    let kind = ControllerKind::parse(&name).ok_or(format!("no controller named {name}"))?;
    let barrier = std::env::args().nth(2).is_some();
    let controller = StudyController::builtin(
        kind,
        ControllerOptions {
            barrier,
            ..Default::default()
        },
    );
    let settings = RunSettings::default();
    for task in [Task::Tray, Task::Ironing] {
        let setup = TaskSetup::synthetic(Arc::clone(&robot), task, 7, 1)?;
        let scene = setup.build_scene()?;
        let mut c = controller.build(&setup)?;
        let reference = Reference::run(&scene, &setup, c.as_mut(), &settings)?;
        println!(
            "{task:?} none: {:?} wall {:.2} s",
            reference.result().metrics,
            reference.0.wall_s
        );
        let mut names = vec![
            "early-attentive",
            "early-inattentive",
            "late-attentive",
            "late-inattentive",
            "walk-through",
            "tracking-dropout",
        ];
        if task == Task::Ironing {
            names.extend(["push-parallel", "push-vertical"]);
        }
        for name in names {
            let scenario = scenarios::preset(name).ok_or(format!("no preset {name}"))?;
            let run = reference.disturbed(
                &scene,
                &setup,
                c.as_mut(),
                &Disturbance::from(scenario),
                &settings,
            )?;
            let m = &run.run.metrics;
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
    Ok(())
}
