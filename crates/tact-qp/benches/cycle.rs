#![allow(
    clippy::needless_range_loop,
    clippy::type_complexity,
    clippy::too_many_arguments,
    clippy::field_reassign_with_default
)]
//! Whole-cycle timing of the prioritised QP controller (n = 7, 6-D task), strict and weighted,
//! on recorded closed-loop states (synthetic WAM-sized model, a user passing by) and on random
//! stress states, beside Clarabel's own solve time on the same QPs.
//!
//! `cargo bench -p tact-qp --bench cycle` prints a p50/p99/max table from a custom timing loop
//! and then runs the criterion benchmarks (medians).
#[path = "../tests/common/mod.rs"]
mod common;

use std::time::Instant;

use common::*;
use criterion::{Criterion, criterion_group, criterion_main};
use tact_qp::*;

/// The problems of the states of `states`: the recorded states have one, the random ones alternate
/// between the hard problem (even indices) and the nominal one (odd).
fn problems() -> (Vec<QpProblem>, Vec<QpProblem>) {
    (
        vec![record_problem(7, 6)],
        vec![
            problem(&Scenario::hard(), 7),
            problem(&Scenario::nominal(), 7),
        ],
    )
}

fn states(res: Resolution) -> (Vec<CycleInput>, Vec<CycleInput>) {
    let mut s = QpSettings::default();
    s.resolution = res;
    let mut rec = QpController::new(record_problem(7, 6), s).unwrap();
    let mut recorded = record(21, 400, &mut rec, true);
    recorded.extend(record(22, 400, &mut rec, false));
    let mut r = rng(23);
    let random = (0..400)
        .map(|k| {
            let mut inp = CycleInput::new(7, 6);
            fill(
                &mut r,
                &mut inp,
                &if k % 2 == 0 {
                    Scenario::hard()
                } else {
                    Scenario::nominal()
                },
            );
            inp
        })
        .collect();
    (recorded, random)
}

fn pct(v: &mut [f64], q: f64) -> f64 {
    v.sort_by(|a, b| a.partial_cmp(b).unwrap());
    v[((v.len() - 1) as f64 * q).round() as usize]
}

fn table() {
    println!(
        "\nwhole cycle [µs] (p50 / p99 / max), Clarabel's own solve time per cycle [µs] (p50 / p99 / max), mean solves per cycle"
    );
    for res in [Resolution::Strict, Resolution::Weighted] {
        let (recorded, random) = states(res);
        let (recorded_problems, random_problems) = problems();
        for (name, set, problems) in [
            ("recorded", &recorded, &recorded_problems),
            ("random", &random, &random_problems),
        ] {
            for solver in [LevelSolverKind::ActiveSet, LevelSolverKind::Clarabel] {
                let mut s = QpSettings::default();
                s.resolution = res;
                s.level_solver = solver;
                // A controller's problem is fixed: state k goes to controller k mod their number.
                let mut cs: Vec<QpController> = problems
                    .iter()
                    .map(|p| QpController::new(p.clone(), s.clone()).unwrap())
                    .collect();
                let count = cs.len();
                for (k, inp) in set.iter().enumerate() {
                    cs[k % count].solve(inp);
                }
                let (mut wall, mut solver, mut calls, mut fb) = (vec![], vec![], 0u64, 0u64);
                for _rep in 0..5 {
                    for (k, inp) in set.iter().enumerate() {
                        let c = &mut cs[k % count];
                        let t0 = Instant::now();
                        std::hint::black_box(c.solve(std::hint::black_box(inp)));
                        wall.push(t0.elapsed().as_secs_f64() * 1e6);
                        let t = c.telemetry();
                        solver.push(t.solver_time * 1e6);
                        calls += t.solver_calls as u64;
                        if t.outcome != Outcome::Optimal {
                            fb += 1;
                        }
                    }
                }
                let k = wall.len() as f64;
                println!(
                    "{:<8} {:<8} {:<10}: cycle {:6.1} / {:6.1} / {:7.1}   clarabel {:6.1} / {:6.1} / {:7.1}   {:.2} solves/cycle, {} fallbacks",
                    format!("{res:?}"),
                    name,
                    format!("{solver:?}"),
                    pct(&mut wall, 0.5),
                    pct(&mut wall, 0.99),
                    pct(&mut wall, 1.0),
                    pct(&mut solver, 0.5),
                    pct(&mut solver, 0.99),
                    pct(&mut solver, 1.0),
                    calls as f64 / k,
                    fb
                );
            }
        }
    }
    println!();
}

fn bench(c: &mut Criterion) {
    table();
    for res in [Resolution::Strict, Resolution::Weighted] {
        let (recorded, _) = states(res);
        let mut s = QpSettings::default();
        s.resolution = res;
        let mut ctrl = QpController::new(record_problem(7, 6), s).unwrap();
        let mut k = 0;
        c.bench_function(&format!("cycle/{res:?}/recorded"), |b| {
            b.iter(|| {
                k = (k + 1) % recorded.len();
                std::hint::black_box(ctrl.solve(&recorded[k]));
            })
        });
    }
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(30).warm_up_time(std::time::Duration::from_millis(500)).measurement_time(std::time::Duration::from_secs(2));
    targets = bench
}
criterion_main!(benches);
