//! Experiment: Clarabel on the recorded QPs under other settings (and optionally with the vacuous
//! rows 0·x ≤ b removed), against the reference settings (tact-qp's before issue 16: iterative
//! refinement on): time, iterations, and the largest torque change. Each QP gets a fresh solver,
//! so the times include a first solve's extra work; compare the configurations with each other.
//!
//! `cargo run --release -p solver-bench --example clarabel_tune [recordings dir]`
// Dense kernels index several arrays by the same loop variable.
#![allow(clippy::needless_range_loop)]
use std::path::PathBuf;
use std::time::Instant;

use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, SupportedConeT};
use solver_bench::format::{ConeBlock, Qp};
use solver_bench::stats::percentile;

struct Dense {
    nv: usize,
    p: Vec<Vec<f64>>,
    q: Vec<f64>,
    rows: Vec<(Vec<f64>, f64, bool)>, // (a, b, equality)
}

fn dense(qp: &Qp) -> Dense {
    let nv = qp.n;
    let mut p = vec![vec![0.0; nv]; nv];
    for j in 0..nv {
        for k in qp.P.colptr[j]..qp.P.colptr[j + 1] {
            p[qp.P.rowval[k]][j] = qp.P.nzval[k];
        }
    }
    let mut a = vec![vec![0.0; nv]; qp.m];
    for j in 0..nv {
        for k in qp.A.colptr[j]..qp.A.colptr[j + 1] {
            a[qp.A.rowval[k]][j] = qp.A.nzval[k];
        }
    }
    let mut eq = vec![false; qp.m];
    let mut r = 0;
    for c in &qp.cones {
        match *c {
            ConeBlock::Zero(k) => {
                eq[r..r + k].iter_mut().for_each(|e| *e = true);
                r += k
            }
            ConeBlock::Nonnegative(k) => r += k,
        }
    }
    Dense {
        nv,
        p,
        q: qp.q.clone(),
        rows: (0..qp.m).map(|i| (a[i].clone(), qp.b[i], eq[i])).collect(),
    }
}

/// Clarabel's data: P, q, A, b, cones.
type Problem = (
    CscMatrix<f64>,
    Vec<f64>,
    CscMatrix<f64>,
    Vec<f64>,
    Vec<SupportedConeT<f64>>,
);

/// The QP with only the rows `keep` says (equalities first: Clarabel's cones come in blocks).
fn build(d: &Dense, keep: &dyn Fn(usize) -> bool) -> Problem {
    let nv = d.nv;
    let rows: Vec<usize> = (0..d.rows.len()).filter(|&i| keep(i)).collect();
    let eqs: Vec<usize> = rows.iter().copied().filter(|&i| d.rows[i].2).collect();
    let ins: Vec<usize> = rows.iter().copied().filter(|&i| !d.rows[i].2).collect();
    let order: Vec<usize> = eqs.iter().chain(&ins).copied().collect();
    let mut pc = vec![0];
    let (mut pr, mut pv) = (vec![], vec![]);
    for j in 0..nv {
        for i in 0..=j {
            if d.p[i][j] != 0.0 || (i == j) {
                pr.push(i);
                pv.push(d.p[i][j]);
            }
        }
        pc.push(pr.len());
    }
    let mut ac = vec![0];
    let (mut ar, mut av) = (vec![], vec![]);
    for j in 0..nv {
        for (r, &i) in order.iter().enumerate() {
            if d.rows[i].0[j] != 0.0 {
                ar.push(r);
                av.push(d.rows[i].0[j]);
            }
        }
        ac.push(ar.len());
    }
    let b: Vec<f64> = order.iter().map(|&i| d.rows[i].1).collect();
    let mut cones = vec![];
    if !eqs.is_empty() {
        cones.push(SupportedConeT::ZeroConeT(eqs.len()));
    }
    if !ins.is_empty() {
        cones.push(SupportedConeT::NonnegativeConeT(ins.len()));
    }
    (
        CscMatrix::new(nv, nv, pc, pr, pv),
        d.q.clone(),
        CscMatrix::new(order.len(), nv, ac, ar, av),
        b,
        cones,
    )
}

/// Rows whose largest value over the bounds of the single-variable rows is below b.
fn implied_rows(d: &Dense) -> Vec<bool> {
    let nv = d.nv;
    let mut lo = vec![f64::NEG_INFINITY; nv];
    let mut hi = vec![f64::INFINITY; nv];
    let single = |a: &[f64]| {
        let nz: Vec<usize> = (0..a.len()).filter(|&j| a[j] != 0.0).collect();
        if nz.len() == 1 { Some(nz[0]) } else { None }
    };
    for (a, b, eq) in &d.rows {
        if *eq {
            continue;
        }
        if let Some(j) = single(a) {
            if a[j] > 0.0 {
                hi[j] = hi[j].min(b / a[j]);
            } else {
                lo[j] = lo[j].max(b / a[j]);
            }
        }
    }
    d.rows
        .iter()
        .map(|(a, b, eq)| {
            if *eq || single(a).is_some() {
                return a.iter().all(|&v| v == 0.0) && !*eq;
            }
            let mut top = 0.0;
            for j in 0..nv {
                top += if a[j] > 0.0 {
                    a[j] * hi[j]
                } else if a[j] < 0.0 {
                    a[j] * lo[j]
                } else {
                    0.0
                };
            }
            top.is_finite() && top <= b - 1e-9 * (1.0 + b.abs())
        })
        .collect()
}

fn base_settings() -> DefaultSettings<f64> {
    DefaultSettings {
        max_iter: 50,
        time_limit: f64::INFINITY,
        verbose: false,
        tol_gap_abs: 1e-8,
        tol_gap_rel: 1e-8,
        tol_feas: 1e-8,
        tol_ktratio: 1e-6,
        static_regularization_constant: 1e-10,
        iterative_refinement_enable: true,
        presolve_enable: false,
        equilibrate_enable: false,
        input_sparse_dropzeros: false,
        direct_solve_method: "qdldl".to_string(),
        max_threads: 1,
        ..DefaultSettings::default()
    }
}

fn main() -> anyhow::Result<()> {
    let dir = std::env::args()
        .nth(1)
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from("target/solver-bench/recordings"));
    let recs = solver_bench::record::load_all(&dir)?;
    let mut configs: Vec<(&str, DefaultSettings<f64>, bool)> = vec![];
    configs.push(("current", base_settings(), false));
    let mut s = base_settings();
    s.iterative_refinement_max_iter = 3;
    configs.push(("refine at most 3", s.clone(), false));
    s.iterative_refinement_max_iter = 1;
    configs.push(("refine at most 1", s.clone(), false));
    let mut s = base_settings();
    s.iterative_refinement_enable = false;
    configs.push(("no refinement", s.clone(), false));
    let mut s = base_settings();
    s.max_step_fraction = 0.995;
    configs.push(("step fraction 0.995", s.clone(), false));
    configs.push(("current again", base_settings(), false));
    let mut s = base_settings();
    s.iterative_refinement_enable = false;
    configs.push(("no refinement, implied rows removed", s.clone(), true));
    configs.push(("implied rows removed", base_settings(), true));
    if std::env::var("CYCLES").is_ok() {
        return cycles(&recs);
    }
    for problem in ["hard", "safety", "task", "posture", "weighted"] {
        let mut qps: Vec<(&Qp, &[f64])> = vec![];
        for r in &recs {
            for c in &r.qp_cycles {
                for qp in c
                    .strict
                    .iter()
                    .chain(&c.weighted)
                    .filter(|q| q.problem == problem)
                {
                    qps.push((qp, &c.torque_half_width));
                }
            }
        }
        if qps.is_empty() {
            continue;
        }
        println!("\n{problem}: {} QPs", qps.len());
        let mut reference: Vec<Vec<f64>> = vec![];
        let only = std::env::var("CONFIG").ok();
        for (name, settings, remove) in configs
            .iter()
            .filter(|c| only.as_deref().is_none_or(|o| c.0 == o))
        {
            let mut ns = vec![];
            let mut iters = vec![];
            let mut dtau: f64 = 0.0;
            let mut bad = 0;
            let mut rows = 0usize;
            for (k, (qp, hw)) in qps.iter().enumerate() {
                let d = dense(qp);
                let implied = implied_rows(&d);
                let keep = |i: usize| !*remove || !implied[i];
                let (p, q, a, b, cones) = build(&d, &keep);
                rows += a.m;
                let mut solver = DefaultSolver::new(&p, &q, &a, &b, &cones, settings.clone())
                    .map_err(|e| anyhow::anyhow!("{e}"))?;
                let t0 = Instant::now();
                solver.solve();
                ns.push(t0.elapsed().as_nanos() as u64);
                iters.push(solver.solution.iterations);
                if !matches!(
                    solver.solution.status,
                    clarabel::solver::SolverStatus::Solved
                ) {
                    bad += 1;
                }
                let x = solver.solution.x.clone();
                if reference.len() < qps.len() {
                    reference.push(x);
                } else {
                    for (i, w) in hw.iter().enumerate() {
                        dtau = dtau.max((x[i] - reference[k][i]).abs() * w);
                    }
                }
            }
            ns.sort_unstable();
            let mut it = iters.clone();
            it.sort_unstable();
            println!(
                "  {name:45} rows {:5.1}  p50 {:6.1}  p99 {:6.1}  p99.9 {:6.1}  max {:6.1} µs  iters p50 {:2} max {:2}  not solved {bad}  max|Δτ| {dtau:.2e} N·m",
                rows as f64 / qps.len() as f64,
                percentile(&ns, 0.5) * 1e-3,
                percentile(&ns, 0.99) * 1e-3,
                percentile(&ns, 0.999) * 1e-3,
                *ns.last().unwrap() as f64 * 1e-3,
                it[it.len() / 2],
                it.last().unwrap(),
            );
        }
    }
    Ok(())
}

/// Per cycle of a resolution: the sum of its levels' solve times under several configurations,
/// interleaved cycle by cycle (so that the machine's drift hits all of them alike).
fn cycles(recs: &[solver_bench::format::Recording]) -> anyhow::Result<()> {
    let mut configs: Vec<(String, DefaultSettings<f64>, bool)> = vec![];
    let mut s = base_settings();
    s.iterative_refinement_enable = false;
    configs.push(("tact-qp's settings".into(), s.clone(), false));
    configs.push(("implied rows removed".into(), s.clone(), true));
    for tol in [1e-7, 1e-6] {
        let mut t = s.clone();
        t.tol_gap_abs = tol;
        t.tol_gap_rel = tol;
        t.tol_feas = tol;
        configs.push((format!("removed, tolerances {tol:.0e}"), t.clone(), true));
    }
    for resolution in ["strict", "weighted"] {
        let k = configs.len();
        let mut ns = vec![vec![]; k];
        let mut iters = vec![vec![]; k];
        let mut rows = vec![0usize; k];
        let mut dtau = vec![0.0f64; k];
        for _pass in 0..3 {
            for r in recs {
                for c in &r.qp_cycles {
                    let list = if resolution == "strict" {
                        &c.strict
                    } else {
                        &c.weighted
                    };
                    for (ci, (_, settings, remove)) in configs.iter().enumerate() {
                        let (mut t, mut it) = (0u64, 0);
                        for qp in list {
                            let d = dense(qp);
                            let implied = implied_rows(&d);
                            let keep = |i: usize| !*remove || !implied[i];
                            let (p, q, a, b, cones) = build(&d, &keep);
                            rows[ci] += a.m;
                            let mut solver =
                                DefaultSolver::new(&p, &q, &a, &b, &cones, settings.clone())
                                    .map_err(|e| anyhow::anyhow!("{e}"))?;
                            let t0 = Instant::now();
                            solver.solve();
                            t += t0.elapsed().as_nanos() as u64;
                            it += solver.solution.iterations;
                            // The torque of the last level (P ≻ 0 there for the weighted QP).
                            if std::ptr::eq(qp, list.last().unwrap()) && qp.problem != "hard" {
                                for (i, w) in c.torque_half_width.iter().enumerate() {
                                    let dx = (solver.solution.x[i] - qp.clarabel.x[i]).abs();
                                    dtau[ci] = dtau[ci].max(dx * w);
                                }
                            }
                        }
                        ns[ci].push(t);
                        iters[ci].push(it);
                    }
                }
            }
        }
        for (ci, (name, _, _)) in configs.iter().enumerate() {
            let (v, it) = (&mut ns[ci], &mut iters[ci]);
            v.sort_unstable();
            it.sort_unstable();
            println!(
                "{resolution:8} {name:32} rows/cycle {:5.1}  p50 {:6.1}  p99 {:6.1}  p99.9 {:6.1} µs  iterations/cycle p50 {:2} max {:2}  max|Δτ| last level {:.1e} N·m",
                rows[ci] as f64 / v.len() as f64,
                percentile(v, 0.5) * 1e-3,
                percentile(v, 0.99) * 1e-3,
                percentile(v, 0.999) * 1e-3,
                it[it.len() / 2],
                it.last().unwrap(),
                dtau[ci],
            );
        }
    }
    Ok(())
}
