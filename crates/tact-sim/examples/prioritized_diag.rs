//! Untracked diagnostics (not committed).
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
impl Controller for Spy {
    fn mode(&self) -> &'static str {
        self.inner.mode()
    }
    fn step(&mut self, input: &CycleInput<'_>) -> &[f64] {
        self.inner.step(input);
        let t = self.inner.qp().telemetry();
        let qi = self.inner.qp_input();
        if self.k % self.every == 0 && input.time >= self.from && input.time <= self.to {
            let r = |v: &[f64], s: f64| v.iter().map(|x| (x * s).round() / s).collect::<Vec<_>>();
            println!(
                "t {:.3} q {:?} qd {:?} tau {:?} fb {:?} lv {:?} hv {:.2} sv {:.2} calls {} r {:.3}",
                input.time,
                r(input.q, 100.0),
                r(input.qd, 100.0),
                r(self.inner.torques(), 10.0),
                r(qi.tau_fallback.as_slice(), 10.0),
                t.levels
                    .iter()
                    .map(|l| match l.status {
                        tact_qp::LevelStatus::NotRun => 'n',
                        tact_qp::LevelStatus::Inactive => 'i',
                        tact_qp::LevelStatus::FastPath => 'f',
                        tact_qp::LevelStatus::Solved => 'S',
                        tact_qp::LevelStatus::Failed(_) => 'X',
                    })
                    .collect::<String>(),
                t.hard_violation,
                t.safety_violation,
                t.solver_calls,
                self.inner.telemetry().risk
            );
        }
        if self.k % self.every == 0 && input.time >= self.from && input.time <= self.to {
            let n = 7;
            let tau = nalgebra::DVector::from_column_slice(self.inner.torques());
            let qdd = qi
                .mass
                .clone()
                .cholesky()
                .unwrap()
                .solve(&(&tau - &qi.bias));
            let mut flags = String::new();
            for i in 0..n {
                let lo = qi.tau_min[i].max(qi.tau_prev[i] - qi.dtau_max[i]);
                let hi = qi.tau_max[i].min(qi.tau_prev[i] + qi.dtau_max[i]);
                let c = if tau[i] >= hi - 1e-9 {
                    if hi == qi.tau_max[i] { 'T' } else { 'H' }
                } else if tau[i] <= lo + 1e-9 {
                    if lo == qi.tau_min[i] { 't' } else { 'L' }
                } else {
                    '.'
                };
                flags.push(c);
            }
            let vp: Vec<f64> = (0..n)
                .map(|i| ((qi.qdot[i] + qdd[i] * 1e-3) * 100.0).round() / 100.0)
                .collect();
            let ta = &qi.task.jacobian * &qdd + &qi.task.jdot_qdot;
            let te = (&ta - &qi.task.acc_des).norm();
            let j = &qi.task.jacobian;
            let sv = j.clone().svd(false, false).singular_values;
            let mut j5 = j.clone();
            j5.column_mut(4).fill(0.0);
            let sv5 = j5.svd(false, false).singular_values;
            let fbq = qi
                .mass
                .clone()
                .cholesky()
                .unwrap()
                .solve(&(&qi.tau_fallback - &qi.bias));
            println!(
                "     sv {:?} sv-J5 {:?} mode(a) qdd {:?}",
                sv.iter()
                    .map(|v| (v * 1000.0).round() / 1000.0)
                    .collect::<Vec<_>>(),
                sv5.iter()
                    .map(|v| (v * 1000.0).round() / 1000.0)
                    .collect::<Vec<_>>(),
                fbq.iter().map(|v| v.round()).collect::<Vec<_>>()
            );
            println!(
                "     box {flags} qdd {:?} v+ {:?} task err {:.3} |a*| {:.3}",
                qdd.iter().map(|v| v.round()).collect::<Vec<_>>(),
                vp,
                te,
                qi.task.acc_des.norm()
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
    let task = if args[2] == "tray" {
        Task::Tray
    } else {
        Task::Ironing
    };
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
    let inner =
        Prioritized::new(robot.clone(), setup.skill.clone(), task_params(&setup), p).unwrap();
    let mut spy = Spy {
        inner,
        k: 0,
        every,
        from,
        to,
    };
    let plan = if scen == "none" {
        ScenarioPlan::new(Scenario::None, setup.duration(), &[])
    } else {
        ScenarioPlan::new(
            Scenario::preset(scen).unwrap(),
            setup.duration(),
            &base.tool_path,
        )
    };
    if kind == ControllerKind::Superposition {
        let mut c = build_controller(kind, &setup, &ControllerOptions::default()).unwrap();
        let mut maxv = vec![0.0f64; 7];
        struct S<'a> {
            c: &'a mut dyn Controller,
            maxv: &'a mut Vec<f64>,
            qmin: Vec<f64>,
            qmax: Vec<f64>,
            prev: Vec<f64>,
            rate: Vec<f64>,
            over: Vec<usize>,
        }
        impl Controller for S<'_> {
            fn mode(&self) -> &'static str {
                "s"
            }
            fn step(&mut self, i: &CycleInput<'_>) -> &[f64] {
                for k in 0..7 {
                    self.maxv[k] = self.maxv[k].max(i.qd[k].abs());
                    self.qmin[k] = self.qmin[k].min(i.q[k]);
                    self.qmax[k] = self.qmax[k].max(i.q[k]);
                }
                let eff = [75.6, 101.7, 60.5, 28.8, 11.6, 11.6, 2.6];
                let t = self.c.step(i).to_vec();
                if i.time > 0.0 {
                    for k in 0..7 {
                        let r = (t[k] - self.prev[k]).abs() / eff[k];
                        self.rate[k] = self.rate[k].max(r);
                        if r > 0.05 {
                            self.over[k] += 1;
                        }
                    }
                }
                self.prev = t;
                self.c.torques()
            }
            fn torques(&self) -> &[f64] {
                self.c.torques()
            }
            fn telemetry(&self) -> &Telemetry {
                self.c.telemetry()
            }
            fn visit_mode_fields(&self, v: &mut dyn FnMut(&'static str, f64)) {
                self.c.visit_mode_fields(v)
            }
            fn reset(&mut self) {
                self.c.reset()
            }
        }
        let mut s = S {
            c: c.as_mut(),
            maxv: &mut maxv,
            qmin: vec![9.0; 7],
            qmax: vec![-9.0; 7],
            prev: vec![0.0; 7],
            rate: vec![0.0; 7],
            over: vec![0; 7],
        };
        let r = run(
            &setup,
            &mut s,
            &plan,
            Some(&base.tool_path),
            &RunSettings::default(),
        )
        .unwrap();
        println!("q range {:?} {:?}", s.qmin, s.qmax);
        println!(
            "max rate/effort per ms {:?} steps over 5% {:?}",
            s.rate, s.over
        );
        println!("max |qd| {:?}\n{:?}", maxv, r.metrics);
        return;
    }
    let r = run(
        &setup,
        &mut spy,
        &plan,
        Some(&base.tool_path),
        &RunSettings::default(),
    )
    .unwrap();
    println!("{:?}", r.metrics);
}
