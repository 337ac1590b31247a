//! Experiment: where the slow mode (b) cycles go. Replays the recorded cycles (fast paths on) and
//! groups each cycle's time by what the cycle did: per level its status, the unconstrained flag and
//! the Clarabel calls. `cargo run --release -p solver-bench --example tail -- strict|weighted [passes]`
use std::collections::BTreeMap;
use std::sync::Arc;

use solver_bench::record::{prioritized, task_setup};
use solver_bench::stats::{Samples, percentile};
use tact_qp::{LevelStatus, Resolution};

fn code(s: LevelStatus) -> char {
    match s {
        LevelStatus::NotRun => '-',
        LevelStatus::Inactive => 'i',
        LevelStatus::FastPath => 'f',
        LevelStatus::Solved => 'C',
        LevelStatus::Failed(_) => 'X',
    }
}

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().collect();
    let resolution = solver_bench::resolution_arg(args.get(1).map(String::as_str));
    let passes: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(5);
    let recs =
        solver_bench::record::load_all(std::path::Path::new("target/solver-bench/recordings"))?;
    let robot = Arc::new(tact_robot::wam::model()?);
    let mut groups: BTreeMap<String, Vec<u64>> = BTreeMap::new();
    let mut all = vec![];
    let mut qp_time = vec![];
    let mut per_cycle: BTreeMap<(String, usize), (String, Vec<u64>)> = BTreeMap::new();
    for rec in &recs {
        let setup = task_setup(&robot, &rec.run.task, rec.run.demos, rec.run.seed)?;
        let mut c = prioritized(&setup, resolution, rec.run.barrier)?;
        for _ in 0..passes {
            let mut s = Samples::default();
            let mut keys = vec![];
            let mut ks = vec![];
            solver_bench::bench::replay(&mut c, rec, rec.cycles.len(), &mut s, |k, c| {
                ks.push(k);
                let t = c.qp().telemetry();
                let mut k: String = t.levels.iter().map(|l| code(l.status)).collect();
                if resolution == Resolution::Weighted {
                    k.truncate(1);
                    k.push(code(t.weighted.status));
                }
                k.push_str(if t.unconstrained { " U" } else { " c" });
                k.push_str(if t.hard_violation > 0.0 { " s>0" } else { "" });
                if std::env::var("REC").is_ok() {
                    k = format!("{} {k}", &rec.run.name[..4]);
                }
                keys.push((k, t.cycle_time));
            });
            for ((k, qt), (ns, idx)) in keys.into_iter().zip(s.ns.into_iter().zip(ks)) {
                let e = per_cycle
                    .entry((rec.run.name.clone(), idx))
                    .or_insert_with(|| (k.clone(), vec![]));
                e.1.push(ns);
                groups.entry(k).or_default().push(ns);
                all.push(ns);
                qp_time.push((qt * 1e9) as u64);
            }
        }
    }
    all.sort_unstable();
    qp_time.sort_unstable();
    let p99 = percentile(&all, 0.99);
    println!(
        "{resolution:?}: {} cycles, p50 {:.1} p99 {:.1} p99.9 {:.1} µs; tact-qp solve alone p50 {:.1} p99 {:.1} p99.9 {:.1}",
        all.len(),
        percentile(&all, 0.5) * 1e-3,
        p99 * 1e-3,
        percentile(&all, 0.999) * 1e-3,
        percentile(&qp_time, 0.5) * 1e-3,
        percentile(&qp_time, 0.99) * 1e-3,
        percentile(&qp_time, 0.999) * 1e-3,
    );
    // Cycles slow in every pass: the code's, not the scheduler's.
    let mut slow: Vec<(u64, &(String, usize), &String)> = per_cycle
        .iter()
        .map(|(id, (k, v))| (*v.iter().min().unwrap(), id, k))
        .collect();
    slow.sort_by_key(|s| std::cmp::Reverse(s.0));
    println!("slowest cycles by their fastest pass:");
    for (ns, (rec, idx), k) in slow.iter().take(
        std::env::var("TOP")
            .ok()
            .and_then(|v| v.parse().ok())
            .unwrap_or(25),
    ) {
        println!("  {rec} cycle {idx}: {:.1} µs ({k})", *ns as f64 * 1e-3);
    }
    let above = slow.iter().filter(|s| s.0 > 25_000).count();
    println!(
        "cycles above 25 µs in every pass: {above} of {}",
        slow.len()
    );
    println!("levels (H S T P) U/c | cycles | p50 | p99 | max | cycles above the overall p99");
    for (k, mut v) in groups {
        v.sort_unstable();
        let above = v.iter().filter(|&&x| x as f64 > p99).count();
        println!(
            "{k:8} | {:6} | {:6.1} | {:6.1} | {:7.1} | {above}",
            v.len(),
            percentile(&v, 0.5) * 1e-3,
            percentile(&v, 0.99) * 1e-3,
            *v.last().unwrap() as f64 * 1e-3
        );
    }
    Ok(())
}
