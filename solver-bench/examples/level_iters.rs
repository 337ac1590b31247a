//! Experiment: Clarabel's iterations and solve time per level with Clarabel on every level.
//! `cargo run --release -p solver-bench --example level_iters -- strict|weighted`
use std::sync::Arc;

use solver_bench::record::{prioritized, task_setup};
use solver_bench::stats::{Samples, percentile};
use tact_qp::LevelStatus;

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().collect();
    let resolution = solver_bench::resolution_arg(args.get(1).map(String::as_str));
    let recs =
        solver_bench::record::load_all(std::path::Path::new("target/solver-bench/recordings"))?;
    let robot = Arc::new(tact_robot::wam::model()?);
    let mut iters: [Vec<u64>; 5] = Default::default();
    let mut times: [Vec<u64>; 5] = Default::default();
    let mut s = Samples::default();
    for rec in &recs {
        let setup = task_setup(&robot, &rec.run.task, rec.run.demos, rec.run.seed)?;
        let mut c = prioritized(&setup, resolution, rec.run.barrier)?;
        c.qp_mut()
            .set_level_solver(tact_qp::LevelSolverKind::Clarabel);
        solver_bench::bench::replay(&mut c, rec, rec.cycles.len(), &mut s, |_, c| {
            let t = c.qp().telemetry();
            for (i, l) in t.levels.iter().chain([&t.weighted]).enumerate() {
                if l.status == LevelStatus::Solved {
                    iters[i].push(u64::from(l.iterations));
                    times[i].push((l.solve_time * 1e9) as u64);
                }
            }
        });
    }
    for (i, name) in ["hard", "safety", "task", "posture", "weighted"]
        .iter()
        .enumerate()
    {
        if iters[i].is_empty() {
            continue;
        }
        let (it, tm) = (&mut iters[i], &mut times[i]);
        it.sort();
        tm.sort();
        println!(
            "{name}: {} solves, iterations p50 {} p99 {} max {}, time p50 {:.1} p99 {:.1} µs, per iteration {:.2} µs",
            it.len(),
            percentile(it, 0.5),
            percentile(it, 0.99),
            it[it.len() - 1],
            percentile(tm, 0.5) / 1e3,
            percentile(tm, 0.99) / 1e3,
            tm.iter().sum::<u64>() as f64 / 1e3 / it.iter().sum::<u64>() as f64
        );
    }
    Ok(())
}
