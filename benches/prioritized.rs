//! The whole mode (b) robot cycle (`Prioritized::step`: front end, mode (a)'s fallback torque, the QP's
//! input, the prioritised QPs), strict and weighted, on states recorded from closed-loop MuJoCo runs of
//! tact-sim (the tray with an early inattentive intrusion, the ironing with a push), beside Clarabel's own
//! solve time on the same QPs.
//!
//! `cargo bench --bench prioritized` (root package) first records the two runs (strict mode (b), the
//! simulator's defaults), then replays every recorded cycle's input (time, q, q̇, head sample) through a
//! fresh controller, in order, 5 times, and prints p50 / p99 / max of: the whole cycle (wall clock around
//! `step`), the QP part (`QpController::solve`), and Clarabel's own solve time summed over the cycle's
//! solves; with the fast paths on (the controller as it runs) and off (every level through Clarabel: the
//! same QPs solved by Clarabel alone). Then criterion measures the whole cycle on the same states.
//! The replay uses the real-time settings (Clarabel's 250 µs time limit per solve); fallbacks are counted.
use std::hint::black_box;
use std::time::{Duration, Instant};

use criterion::{Criterion, criterion_group, criterion_main};
use tact::control::InstrumentedController;
use tact_control::prioritized::PrioritizedParams;
use tact_control::{Controller, CycleInput, CycleObserver, HeadSample, Observed, Prioritized};
use tact_qp::{LevelSolverKind, Outcome, Resolution};
use tact_sim::controllers::task_params;
use tact_sim::run::{RunSettings, TaskSetup};
use tact_sim::scenario::{PushDirection, Scenario};
use tact_skill::Task;
use tact_study::Reference;

/// One cycle's input as the controller received it.
#[derive(Clone)]
struct Recorded {
    time: f64,
    q: Vec<f64>,
    qd: Vec<f64>,
    head: Option<HeadSample>,
}

/// Records the inputs of the controller it observes.
#[derive(Default)]
struct Inputs(Vec<Recorded>);

impl<C: Controller> CycleObserver<C> for Inputs {
    fn after(&mut self, _controller: &C, input: &CycleInput<'_>, _torques: &[f64]) {
        self.0.push(Recorded {
            time: input.time,
            q: input.q.to_vec(),
            qd: input.qd.to_vec(),
            head: input.head,
        });
    }
    fn reset(&mut self) {
        self.0.clear();
    }
}

fn mode_b(res: Resolution) -> PrioritizedParams {
    let mut p = PrioritizedParams::default();
    p.qp.resolution = res;
    p
}

/// The recorded cycles of one simulated run under strict mode (b) (the simulator's settings: no wall-clock
/// limit on Clarabel, so the run is deterministic).
fn record(setup: &TaskSetup, scenario: Scenario) -> Vec<Recorded> {
    let mut sim = mode_b(Resolution::Strict);
    sim.qp.solver.time_limit = f64::INFINITY;
    let make = || {
        Prioritized::new(
            setup.robot.clone(),
            setup.skill.clone(),
            task_params(setup),
            sim.clone(),
        )
        .unwrap()
    };
    let mut none = make();
    let scene = setup.build_scene().unwrap();
    let settings = RunSettings::default();
    let base = Reference::run(&scene, setup, &mut none, &settings).unwrap();
    let mut rec = Observed::new(make(), Inputs::default());
    let r = base
        .disturbed(&scene, setup, &mut rec, &scenario.into(), &settings)
        .unwrap()
        .run;
    assert_eq!(r.metrics.fallbacks, 0);
    rec.into_parts().1.0
}

struct Run {
    name: &'static str,
    setup: TaskSetup,
    states: Vec<Recorded>,
}

fn runs() -> Vec<Run> {
    let robot = tact_testkit::wam();
    let tray = TaskSetup::synthetic(robot.clone(), Task::Tray, 7, 1).unwrap();
    let iron = TaskSetup::synthetic(robot, Task::Ironing, 7, 1).unwrap();
    let tray_states = record(&tray, Scenario::preset("early-inattentive").unwrap());
    let iron_states = record(
        &iron,
        Scenario::Push {
            force: 10.0,
            direction: PushDirection::Parallel,
        },
    );
    vec![
        Run {
            name: "tray, early inattentive user",
            setup: tray,
            states: tray_states,
        },
        Run {
            name: "ironing, 10 N push",
            setup: iron,
            states: iron_states,
        },
    ]
}

fn controller(run: &Run, res: Resolution, solver: LevelSolverKind) -> Prioritized {
    let mut c = Prioritized::new(
        run.setup.robot.clone(),
        run.setup.skill.clone(),
        task_params(&run.setup),
        mode_b(res),
    )
    .unwrap();
    c.qp_mut().set_level_solver(solver);
    c
}

fn step(c: &mut Prioritized, s: &Recorded) -> f64 {
    c.cycle(&CycleInput {
        time: s.time,
        q: &s.q,
        qd: &s.qd,
        head: s.head,
    })[0]
}

fn pct(v: &mut [f64], q: f64) -> f64 {
    v.sort_by(f64::total_cmp);
    v[((v.len() - 1) as f64 * q).round() as usize]
}

fn table(runs: &[Run]) {
    println!(
        "\nmode (b) robot cycle on recorded closed-loop states, 5 passes [µs]: whole cycle p50 / p99 / max | \
         QP solve p50 / p99 / max | Clarabel per cycle p50 / p99 / max | solves per cycle | cycles with a \
         solver call | fallbacks | Clarabel solves per pass (hard, safety, task, posture, weighted)"
    );
    for run in runs {
        for res in [Resolution::Strict, Resolution::Weighted] {
            for solver in [LevelSolverKind::ActiveSet, LevelSolverKind::Clarabel] {
                let mut c = controller(run, res, solver);
                let (mut wall, mut qp, mut clar) = (vec![], vec![], vec![]);
                let (mut calls, mut with_calls, mut fallbacks) = (0u64, 0u64, 0u64);
                let mut per_level = [0u64; 5];
                for _pass in 0..5 {
                    c.reset();
                    for s in &run.states {
                        let t0 = Instant::now();
                        black_box(step(&mut c, black_box(s)));
                        wall.push(t0.elapsed().as_secs_f64() * 1e6);
                        let t = c.qp().telemetry();
                        qp.push(t.cycle_time * 1e6);
                        clar.push(t.solver_time * 1e6);
                        calls += u64::from(t.solver_calls);
                        with_calls += u64::from(t.solver_calls > 0);
                        fallbacks += u64::from(matches!(t.outcome, Outcome::Fallback(_)));
                        for (i, l) in t.levels.iter().chain([&t.weighted]).enumerate() {
                            per_level[i] += u64::from(l.solver_status.is_some());
                        }
                    }
                }
                let k = wall.len() as f64;
                println!(
                    "{:<30} {:<8} {:<10}: {:6.1} / {:6.1} / {:7.1} | {:6.1} / {:6.1} / {:7.1} | \
                     {:6.1} / {:6.1} / {:7.1} | {:.2} | {:5.1} % | {} | per level {:?}",
                    run.name,
                    format!("{res:?}"),
                    format!("{solver:?}"),
                    pct(&mut wall, 0.5),
                    pct(&mut wall, 0.99),
                    pct(&mut wall, 1.0),
                    pct(&mut qp, 0.5),
                    pct(&mut qp, 0.99),
                    pct(&mut qp, 1.0),
                    pct(&mut clar, 0.5),
                    pct(&mut clar, 0.99),
                    pct(&mut clar, 1.0),
                    calls as f64 / k,
                    100.0 * with_calls as f64 / k,
                    fallbacks,
                    per_level.map(|c| (c as f64 / 5.0).round() as u64)
                );
            }
        }
    }
    println!();
}

fn bench(c: &mut Criterion) {
    let runs = runs();
    table(&runs);
    for run in &runs {
        for res in [Resolution::Strict, Resolution::Weighted] {
            let mut ctrl = controller(run, res, LevelSolverKind::ActiveSet);
            let mut k = 0;
            c.bench_function(&format!("mode (b) {res:?} cycle/{}", run.name), |b| {
                b.iter(|| {
                    if k == 0 {
                        ctrl.reset();
                    }
                    let s = &run.states[k];
                    k = (k + 1) % run.states.len();
                    black_box(step(&mut ctrl, black_box(s)))
                })
            });
        }
    }
}

criterion_group! {
    name = benches;
    config = Criterion::default()
        .sample_size(30)
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(3));
    targets = bench
}
criterion_main!(benches);
