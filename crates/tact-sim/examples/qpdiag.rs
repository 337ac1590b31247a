//! Diagnoses mode (b)'s fallbacks on one intrusion run.
use std::sync::Arc;
use tact_control::{Controller, ControllerParams, CycleInput, Prioritized, PrioritizedParams};
use tact_sim::run::TaskSetup;
use tact_skill::Task;

fn main() {
    let robot = Arc::new(tact_robot::wam::model().unwrap());
    let setup = TaskSetup::synthetic(Arc::clone(&robot), Task::Tray, 7, 1).unwrap();
    let params = ControllerParams {
        tool_point: setup.tool_point,
        ..ControllerParams::default()
    };
    let mut c = Prioritized::new(
        robot.clone(),
        setup.skill.clone(),
        params,
        PrioritizedParams::default(),
    )
    .unwrap();
    let q = setup.q_start.clone();
    let qd = vec![0.0; 7];
    let head = tact_risk::HeadPose::new(
        nalgebra::Vector3::new(0.7, 0.5, 0.5),
        nalgebra::UnitQuaternion::identity(),
    );
    for k in 0..5 {
        let s = (k == 0).then(|| tact_risk::HeadSample::new(0.0, head));
        c.step(&CycleInput {
            time: k as f64 * 1e-3,
            q: &q,
            qd: &qd,
            head: s,
        });
        let t = c.qp().telemetry();
        println!(
            "r {:.3} outcome {:?} levels {:?} fb {:?} viol {}",
            c.telemetry().risk,
            t.outcome,
            t.levels
                .iter()
                .map(|l| (l.status, l.iterations))
                .collect::<Vec<_>>(),
            t.fallbacks,
            t.hard_violation
        );
    }
    {
        let plan0 = tact_sim::scenario::ScenarioPlan::new(
            tact_sim::scenario::Scenario::None,
            setup.duration(),
            &[],
        );
        let base = tact_sim::run::run(&setup, &mut c, &plan0, None, &Default::default()).unwrap();
        for row in base.log.iter().step_by(150) {
            println!(
                "t {:.3} tau {:?} mode {:?}",
                row.t,
                row.tau.map(|v| (v * 10.0).round() / 10.0),
                &row.mode[..10]
            );
        }
    }
    for name in ["none", "early-attentive"] {
        let plan0 = tact_sim::scenario::ScenarioPlan::new(
            tact_sim::scenario::Scenario::None,
            setup.duration(),
            &[],
        );
        let base = tact_sim::run::run(&setup, &mut c, &plan0, None, &Default::default()).unwrap();
        let plan = tact_sim::scenario::ScenarioPlan::new(
            tact_sim::scenario::Scenario::preset(name).unwrap(),
            setup.duration(),
            &base.tool_path,
        );
        let before = c.qp().telemetry().fallbacks;
        let r = tact_sim::run::run(
            &setup,
            &mut c,
            &plan,
            Some(&base.tool_path),
            &Default::default(),
        )
        .unwrap();
        println!(
            "{name}: before {before:?}\n after {:?} steps {}",
            c.qp().telemetry().fallbacks,
            r.metrics.steps
        );
        let first = r.log.iter().position(|row| row.mode[0] > 0.5);
        if let Some(k) = first {
            println!(
                "first fallback at t={} fields {:?} {:?}",
                r.log[k].t, r.mode_fields, r.log[k].mode
            );
        }
    }
}

#[allow(dead_code)]
fn unused() {}
