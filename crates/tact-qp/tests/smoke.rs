mod common;
use common::*;
use tact_qp::*;

fn stats(res: Resolution, sc: Scenario, fast: bool, seed: u64) {
    let n = 7;
    let mut s = QpSettings::default();
    s.resolution = res;
    s.fast_paths = fast;
    s.solver.time_limit = 0.05;
    let mut c = QpController::new(n, sc.task_dim, s).unwrap();
    let mut inp = CycleInput::new(n, sc.task_dim);
    let mut r = rng(seed);
    let mut fb = 0;
    let mut calls = 0;
    let mut iters = vec![];
    let mut times = vec![];
    let mut bv: f64 = 0.0;
    let mut jl: f64 = 0.0;
    let mut stime = 0.0;
    let mut statuses = std::collections::HashMap::new();
    for _ in 0..2000 {
        fill(&mut r, &mut inp, &sc);
        let tau = c.solve(&inp).clone();
        let t = c.telemetry();
        if let Outcome::Fallback(k) = t.outcome {
            fb += 1;
            *statuses
                .entry(format!(
                    "{k:?} {:?}",
                    t.levels.iter().map(|l| l.status).collect::<Vec<_>>()
                ))
                .or_insert(0) += 1;
        }
        calls += t.solver_calls;
        stime += t.solver_time;
        for l in t.levels.iter().chain([&t.weighted]) {
            if l.iterations > 0 {
                iters.push(l.iterations);
            }
        }
        times.push(t.cycle_time);
        bv = bv.max(box_violation(&inp, &tau));
        if t.hard_violation == 0.0 {
            jl = jl.max(joint_limit_violation(&inp, &tau));
        }
    }
    times.sort_by(|a, b| a.partial_cmp(b).unwrap());
    let mean_it = iters.iter().sum::<u32>() as f64 / iters.len().max(1) as f64;
    println!(
        "  per-call {:.1}us per-iter {:.2}us",
        stime / calls as f64 * 1e6,
        stime / iters.iter().sum::<u32>() as f64 * 1e6
    );
    println!(
        "{res:?} fast={fast} fallbacks={fb} calls={calls} mean_iter={mean_it:.1} max_iter={:?} p50={:.1}us p99={:.1}us max={:.1}us boxviol={bv:.2e} jlviol={jl:.2e}",
        iters.iter().max(),
        times[1000] * 1e6,
        times[1980] * 1e6,
        times[1999] * 1e6
    );
    for (k, v) in statuses.iter().take(5) {
        println!("   {v} x {k}");
    }
}

#[test]
fn smoke() {
    for sc in [Scenario::nominal(), Scenario::hard()] {
        for res in [Resolution::Strict, Resolution::Weighted] {
            for fast in [true, false] {
                stats(res, sc, fast, 1);
            }
        }
    }
}
