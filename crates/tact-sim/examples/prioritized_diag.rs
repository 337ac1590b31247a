//! Diagnostics of mode (b) in closed loop (temporary).
use std::sync::Arc;
use tact_control::{Controller, CycleInput, Prioritized, PrioritizedParams, Telemetry};
use tact_sim::controllers::{ControllerKind, ControllerOptions, build_controller, task_params};
use tact_sim::run::{RunSettings, TaskSetup, run};
use tact_sim::scenario::{Scenario, ScenarioPlan};
use tact_skill::Task;

struct Spy {
    inner: Prioritized,
    k: usize,
    every: usize,
    from: f64,
    to: f64,
}
fn r(v: &[f64], s: f64) -> Vec<f64> {
    v.iter().map(|x| (x * s).round() / s).collect()
}
impl Controller for Spy {
    fn mode(&self) -> &'static str {
        self.inner.mode()
    }
    fn step(&mut self, input: &CycleInput<'_>) -> &[f64] {
        self.inner.step(input);
        let t = self.inner.qp().telemetry();
        let qi = self.inner.qp_input();
        if self.k % self.every == 0 && input.time >= self.from && input.time <= self.to {
            let lv: String = t
                .levels
                .iter()
                .map(|l| match l.status {
                    tact_qp::LevelStatus::NotRun => 'n',
                    tact_qp::LevelStatus::Inactive => 'i',
                    tact_qp::LevelStatus::FastPath => 'f',
                    tact_qp::LevelStatus::Solved => 'S',
                    tact_qp::LevelStatus::Failed(_) => 'X',
                })
                .collect();
            println!(
                "t {:.3} q {:?} qd {:?} tau {:?} fb {:?} lv {lv} hv {:.2} sv {:.2} r {:.3} link {:?} d {:.3}",
                input.time,
                r(input.q, 100.0),
                r(input.qd, 100.0),
                r(self.inner.torques(), 10.0),
                r(qi.tau_fallback.as_slice(), 10.0),
                t.hard_violation,
                t.safety_violation,
                self.inner.telemetry().risk,
                self.inner.telemetry().closest_link,
                self.inner.telemetry().distance,
            );
            let n = 7;
            let tau = nalgebra::DVector::from_column_slice(self.inner.torques());
            let ch = qi.mass.clone().cholesky().unwrap();
            let qdd = ch.solve(&(&tau - &qi.bias));
            let fbq = ch.solve(&(&qi.tau_fallback - &qi.bias));
            let mut flags = String::new();
            for i in 0..n {
                let lo = qi.tau_min[i].max(qi.tau_prev[i] - qi.dtau_max[i]);
                let hi = qi.tau_max[i].min(qi.tau_prev[i] + qi.dtau_max[i]);
                flags.push(if tau[i] >= hi - 1e-9 {
                    if hi == qi.tau_max[i] { 'T' } else { 'H' }
                } else if tau[i] <= lo + 1e-9 {
                    if lo == qi.tau_min[i] { 't' } else { 'L' }
                } else {
                    '.'
                });
            }
            let e = &qi.task.jacobian * &qdd + &qi.task.jdot_qdot - &qi.task.acc_des;
            let ea = &qi.task.jacobian * &fbq + &qi.task.jdot_qdot - &qi.task.acc_des;
            let ahat = &qi.safety.direction / qi.safety.direction.norm().max(1e-12);
            let so = ahat.dot(&(&qi.safety.jacobian * &qdd + &qi.safety.jdot_qdot - &qi.safety.acc_des));
            let soa = ahat.dot(&(&qi.safety.jacobian * &fbq + &qi.safety.jdot_qdot - &qi.safety.acc_des));
            println!(
                "     box {flags} qdd {:?} (a) {:?} e {:?} e(a) {:?} s {so:.3} s(a) {soa:.3} fw {:.3}/{:.3}",
                r(qdd.as_slice(), 1.0),
                r(fbq.as_slice(), 1.0),
                r(e.as_slice(), 100.0),
                r(ea.as_slice(), 100.0),
                e.dot(&(&qi.task.weight * &e)),
                ea.dot(&(&qi.task.weight * &ea)),
            );
        }
        self.k += 1;
        self.inner.torques()
    }
    fn torques(&self) -> &[f64] {
        self.inner.torques()
    }
    fn telemetry(&self) -> &Telemetry {
        self.inner.telemetry()
    }
    fn visit_mode_fields(&self, visit: &mut dyn FnMut(&'static str, f64)) {
        self.inner.visit_mode_fields(visit)
    }
    fn reset(&mut self) {
        self.inner.reset();
        self.k = 0;
    }
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let robot = Arc::new(tact_robot::wam::model().unwrap());
    let kind = ControllerKind::parse(&args[1]).unwrap();
    let task = if args[2] == "tray" { Task::Tray } else { Task::Ironing };
    let scen = &args[3];
    let every: usize = args.get(4).map(|s| s.parse().unwrap()).unwrap_or(100);
    let from: f64 = args.get(5).map(|s| s.parse().unwrap()).unwrap_or(0.0);
    let to: f64 = args.get(6).map(|s| s.parse().unwrap()).unwrap_or(100.0);
    let setup = TaskSetup::synthetic(Arc::clone(&robot), task, 7, 1).unwrap();
    let mut c = build_controller(kind, &setup, &ControllerOptions::default()).unwrap();
    let plan = ScenarioPlan::new(Scenario::None, setup.duration(), &[]);
    let base = run(&setup, c.as_mut(), &plan, None, &RunSettings::default()).unwrap();
    let mut p = PrioritizedParams::default();
    p.qp.resolution = if kind == ControllerKind::QpWeighted {
        tact_qp::Resolution::Weighted
    } else {
        tact_qp::Resolution::Strict
    };
    p.qp.solver.time_limit = f64::INFINITY;
    if std::env::var("PLAIN").is_ok() { p.task_metric = tact_control::prioritized::TaskMetric::Plain; }
    if std::env::var("FULLSAFE").is_ok() { p.qp.safety_axes = tact_qp::SafetyAxes::Normal; }
    if std::env::var("NOFAST").is_ok() { p.qp.fast_paths = false; }
    let inner = Prioritized::new(robot.clone(), setup.skill.clone(), task_params(&setup), p).unwrap();
    let mut spy = Spy { inner, k: 0, every, from, to };
    let plan = if scen == "none" {
        ScenarioPlan::new(Scenario::None, setup.duration(), &[])
    } else {
        ScenarioPlan::new(Scenario::preset(scen).unwrap(), setup.duration(), &base.tool_path)
    };
    let res = run(&setup, &mut spy, &plan, Some(&base.tool_path), &RunSettings::default()).unwrap();
    println!("{:?}", res.metrics);
}
