//! Experiment: one recorded QP solved again and again by one Clarabel solver, to separate
//! Clarabel's own time per iteration from the controller's surroundings.
use std::time::Instant;

use clarabel::solver::IPSolver;

fn main() -> anyhow::Result<()> {
    let recs =
        solver_bench::record::load_all(std::path::Path::new("target/solver-bench/recordings"))?;
    let robot = std::sync::Arc::new(tact_robot::wam::model()?);
    let rec = &recs[0];
    let setup =
        solver_bench::record::task_setup(&robot, &rec.run.task, rec.run.demos, rec.run.seed)?;
    let front = solver_bench::record::prioritized(&setup, tact_qp::Resolution::Strict, true)?;
    let mut settings = front.qp().clarabel_settings();
    settings.time_limit = f64::INFINITY;
    println!("refinement {}", settings.iterative_refinement_enable);
    for kind in ["hard", "safety", "task", "weighted"] {
        let mut per_iter = vec![];
        let mut per_solve = vec![];
        let mut its = vec![];
        for qc in recs.iter().flat_map(|r| r.qp_cycles.iter()).take(400) {
            for qp in qc
                .strict
                .iter()
                .chain(&qc.weighted)
                .filter(|q| q.problem == kind)
            {
                let mut s = solver_bench::bench::clarabel_solver(qp, &settings)?;
                s.solve();
                let mut best = f64::INFINITY;
                for _ in 0..30 {
                    s.update_b(&qp.b).ok();
                    let t = Instant::now();
                    s.solve();
                    best = best.min(t.elapsed().as_secs_f64() * 1e6);
                }
                let it = s.solution.iterations as f64;
                per_iter.push(best / it);
                per_solve.push(best);
                its.push(it);
            }
        }
        let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
        println!(
            "{kind}: {} QPs, best of 30: {:.1} µs per solve, {:.1} iterations, {:.2} µs per iteration",
            per_solve.len(),
            mean(&per_solve),
            mean(&its),
            mean(&per_iter)
        );
    }
    Ok(())
}
