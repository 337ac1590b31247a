//! Replays the recorded cycles through mode (b) in a loop (for a profiler):
//! `cargo run --release -p solver-bench --example replay_cycles -- strict|weighted [fast|slow] [passes]`
//! (`ONLY=ironing` replays only the recordings whose name starts so; `TORQUES=FILE` writes every
//! torque of the first pass to FILE as the bits of its f64, so that two builds compare with `cmp`;
//! `COMPARE=FILE` reads such a file of another build and fails when a torque of the first pass
//! differs from it by more than `TOL` N·m, default 0: bit for bit)
use std::io::Write;
use std::sync::Arc;

use solver_bench::record::{prioritized, task_setup};
use solver_bench::stats::Samples;
use tact_control::Instrumented;

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().collect();
    let resolution = solver_bench::resolution_arg(args.get(1).map(String::as_str));
    // `fast`: the active-set cascade (the default); `slow`: Clarabel on every level.
    let solver = if args.get(2).map(String::as_str) == Some("slow") {
        tact_qp::LevelSolverKind::Clarabel
    } else {
        tact_qp::LevelSolverKind::ActiveSet
    };
    let passes: usize = args.get(3).and_then(|s| s.parse().ok()).unwrap_or(5);
    let recs =
        solver_bench::record::load_all(std::path::Path::new("target/solver-bench/recordings"))?;
    let robot = Arc::new(tact_robot::wam::model()?);
    let mut s = Samples::default();
    let mut calls = 0u64;
    let mut per_level = [0u64; 5];
    let mut torques: Vec<u8> = Vec::new();
    // ONLY=name-prefix replays one recording.
    let only = std::env::var("ONLY").unwrap_or_default();
    for rec in recs.iter().filter(|r| r.run.name.starts_with(&only)) {
        let setup = task_setup(&robot, &rec.run.task, rec.run.demos, rec.run.seed)?;
        let mut c = prioritized(&setup, resolution, rec.run.barrier)?;
        c.qp_mut().set_level_solver(solver);
        for pass in 0..passes {
            solver_bench::bench::replay(&mut c, rec, rec.cycles.len(), &mut s, |_, c| {
                if pass == 0 {
                    torques.extend(c.torques().iter().flat_map(|v| v.to_bits().to_le_bytes()));
                }
                let t = c.qp().telemetry();
                calls += u64::from(t.solver_calls > 0);
                for (i, l) in t.levels.iter().chain([&t.weighted]).enumerate() {
                    per_level[i] += u64::from(l.status == tact_qp::LevelStatus::Solved);
                }
            });
        }
    }
    if let Ok(path) = std::env::var("TORQUES") {
        std::fs::File::create(&path)?.write_all(&torques)?;
    }
    if let Ok(path) = std::env::var("COMPARE") {
        let other = std::fs::read(&path)?;
        anyhow::ensure!(
            other.len() == torques.len(),
            "{path}: another number of torques"
        );
        let tol: f64 = std::env::var("TOL").map_or(Ok(0.0), |t| t.parse())?;
        let f = |b: &[u8]| f64::from_bits(u64::from_le_bytes(b.try_into().unwrap_or([0; 8])));
        let (mut max, mut differing) = (0.0f64, 0usize);
        for (a, b) in torques.chunks(8).zip(other.chunks(8)) {
            let d = (f(a) - f(b)).abs();
            differing += usize::from(a != b);
            max = max.max(if d.is_nan() { f64::INFINITY } else { d });
        }
        println!(
            "against {path}: {differing} torques differ, max |Δτ| = {max:.3e} N·m (TOL {tol:e})"
        );
        anyhow::ensure!(max <= tol, "max |Δτ| = {max:e} N·m > TOL = {tol:e}");
    }
    let r = s.row("cycles");
    println!(
        "{resolution:?} {solver:?}: {} cycles, p50 {:.2} p99 {:.2} p99.9 {:.2} max {:.1} µs, cycles with Clarabel {calls}, Clarabel solves per level (hard, safety, task, posture, weighted) {per_level:?}",
        r.count, r.p50_us, r.p99_us, r.p999_us, r.max_us
    );
    Ok(())
}
