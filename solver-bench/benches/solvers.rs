//! Criterion benches of the solver-bench items, for regression tracking: `cargo bench -p
//! solver-bench`. They run on the recordings in `$SOLVER_BENCH_RECORDINGS` (default
//! `target/solver-bench/recordings`), recording them first when they are missing. Each iteration
//! handles the next recorded state, cycle or QP, so a bench's figure is the mean over the
//! recorded ones.
use std::hint::black_box;
use std::path::PathBuf;
use std::sync::Arc;
use std::time::Duration;

use clarabel::solver::IPSolver;
use criterion::{Criterion, criterion_group, criterion_main};
use solver_bench::bench::{OSQP_CONFIGS, PROBLEMS, clarabel_solver, osqp_csc, osqp_problem};
use solver_bench::format::{Qp, Recording};
use solver_bench::record::{self, RecordOptions, prioritized, shadow, superposition, task_setup};
use tact_control::CycleInput;
use tact_control::InstrumentedController;
use tact_qp::Resolution;
use tact_robot::{RobotData, crba, factor, kinematics, rnea};
use tact_sim::mujoco_rs::mujoco_c;
use tact_sim::run::TaskSetup;

/// States, cycles and QPs per bench (the first of the recordings).
const STATES: usize = 2000;

fn recordings() -> Vec<Recording> {
    let dir = std::env::var_os("SOLVER_BENCH_RECORDINGS").map_or_else(
        || {
            PathBuf::from(concat!(
                env!("CARGO_MANIFEST_DIR"),
                "/../target/solver-bench/recordings"
            ))
        },
        PathBuf::from,
    );
    if !record::present(&dir) || record::load_all(&dir).is_err() {
        eprintln!("solver-bench benches: recording into {}", dir.display());
        record::record_all(&dir, &RecordOptions::default()).expect("recording");
    }
    record::load_all(&dir).expect("loading the recordings")
}

fn setups(recs: &[Recording]) -> Vec<TaskSetup> {
    let robot = Arc::new(tact_robot::wam::model().unwrap());
    recs.iter()
        .map(|r| task_setup(&robot, &r.run.task, r.run.demos, r.run.seed).unwrap())
        .collect()
}

/// Calls `f` on the items in turn, one per iteration.
fn cycling<T>(items: &[T], mut f: impl FnMut(&T) -> f64) -> impl FnMut() -> f64 {
    let mut k = 0;
    move || {
        let v = f(&items[k]);
        k = (k + 1) % items.len();
        v
    }
}

fn dynamics(c: &mut Criterion, recs: &[Recording]) {
    let states: Vec<(Vec<f64>, Vec<f64>, Vec<f64>)> = recs
        .iter()
        .flat_map(|r| {
            let dt = r.run.dt;
            r.cycles.windows(2).map(move |w| {
                let qdd = w[0]
                    .qd
                    .iter()
                    .zip(&w[1].qd)
                    .map(|(a, b)| (b - a) / dt)
                    .collect();
                (w[0].q.as_slice().to_vec(), w[0].qd.as_slice().to_vec(), qdd)
            })
        })
        .take(STATES)
        .collect();
    let model = tact_robot::wam::model().unwrap();
    let mut data = RobotData::new(&model);
    let mj = tact_sim::load_wam().unwrap();
    let mut md = mj.make_data();
    let mut out = [0.0; 7];
    let mut g = c.benchmark_group("rnea");
    g.bench_function("tact", |b| {
        b.iter(cycling(&states, |(q, qd, qdd)| {
            rnea::rnea(&model, &mut data, q, qd, qdd)[0]
        }))
    });
    g.bench_function("mujoco", |b| {
        b.iter(cycling(&states, |(q, qd, qdd)| {
            md.qpos_mut().copy_from_slice(q);
            md.qvel_mut().copy_from_slice(qd);
            md.qacc_mut().copy_from_slice(qdd);
            // SAFETY: MuJoCo's own model and data; `out` has nv entries.
            unsafe {
                mujoco_c::mj_kinematics(mj.ffi(), md.ffi_mut());
                mujoco_c::mj_comPos(mj.ffi(), md.ffi_mut());
                mujoco_c::mj_comVel(mj.ffi(), md.ffi_mut());
                mujoco_c::mj_rne(mj.ffi(), md.ffi_mut(), 1, out.as_mut_ptr());
            }
            out[0]
        }))
    });
    // Positions precomputed, at one recorded state (as benches/dynamics.rs at the root).
    let (q, qd, qdd) = &states[states.len() / 2];
    kinematics::forward_kinematics(&model, &mut data, q);
    rnea::rnea_at_current_kinematics(&model, &mut data, qd, qdd);
    g.bench_function("tact positions precomputed", |b| {
        b.iter(|| rnea::rnea_at_current_kinematics(&model, &mut data, black_box(qd), qdd)[0])
    });
    md.qpos_mut().copy_from_slice(q);
    md.qvel_mut().copy_from_slice(qd);
    md.qacc_mut().copy_from_slice(qdd);
    // SAFETY: as above.
    unsafe {
        mujoco_c::mj_kinematics(mj.ffi(), md.ffi_mut());
        mujoco_c::mj_comPos(mj.ffi(), md.ffi_mut());
    }
    g.bench_function("mujoco positions precomputed", |b| {
        b.iter(|| {
            // SAFETY: as above.
            unsafe {
                mujoco_c::mj_comVel(mj.ffi(), md.ffi_mut());
                mujoco_c::mj_rne(mj.ffi(), md.ffi_mut(), 1, out.as_mut_ptr());
            }
            black_box(out[0])
        })
    });
    g.finish();

    // CRBA + factorisation, as the crba/* rows of the run.
    let mut g = c.benchmark_group("crba");
    g.bench_function("tact", |b| {
        b.iter(cycling(&states, |(q, _, _)| {
            crba::mass_matrix(&model, &mut data, q);
            f64::from(u8::from(factor::factor_mass_matrix(&model, &mut data)))
        }))
    });
    g.bench_function("mujoco", |b| {
        b.iter(cycling(&states, |(q, _, _)| {
            md.qpos_mut().copy_from_slice(q);
            // SAFETY: MuJoCo's own model and data.
            unsafe {
                mujoco_c::mj_kinematics(mj.ffi(), md.ffi_mut());
                mujoco_c::mj_comPos(mj.ffi(), md.ffi_mut());
                mujoco_c::mj_crb(mj.ffi(), md.ffi_mut());
                mujoco_c::mj_factorM(mj.ffi(), md.ffi_mut());
                md.ffi().qLD.read()
            }
        }))
    });
    kinematics::forward_kinematics(&model, &mut data, q);
    crba::mass_matrix_at_current_kinematics(&model, &mut data);
    g.bench_function("tact positions precomputed", |b| {
        b.iter(|| {
            crba::mass_matrix_at_current_kinematics(&model, &mut data);
            factor::factor_mass_matrix(&model, &mut data)
        })
    });
    md.qpos_mut().copy_from_slice(q);
    // SAFETY: as above.
    unsafe {
        mujoco_c::mj_kinematics(mj.ffi(), md.ffi_mut());
        mujoco_c::mj_comPos(mj.ffi(), md.ffi_mut());
    }
    g.bench_function("mujoco positions precomputed", |b| {
        b.iter(|| {
            // SAFETY: as above.
            unsafe {
                mujoco_c::mj_crb(mj.ffi(), md.ffi_mut());
                mujoco_c::mj_factorM(mj.ffi(), md.ffi_mut());
                black_box(md.ffi().qLD.read())
            }
        })
    });
    g.finish();
}

/// Steps `ctrl` through the recorded cycles, one per iteration, resetting at the wrap.
fn bench_cycles<C: InstrumentedController>(
    g: &mut criterion::BenchmarkGroup<'_, criterion::measurement::WallTime>,
    name: &str,
    ctrl: &mut C,
    rec: &Recording,
) {
    let cycles = &rec.cycles[..rec.cycles.len().min(STATES)];
    let heads: Vec<_> = cycles.iter().map(|c| c.head.map(|h| h.sample())).collect();
    let mut k = 0;
    ctrl.reset();
    g.bench_function(name, |b| {
        b.iter(|| {
            if k == cycles.len() {
                ctrl.reset();
                k = 0;
            }
            let c = &cycles[k];
            let input = CycleInput {
                time: c.time,
                q: c.q.as_slice(),
                qd: c.qd.as_slice(),
                head: heads[k],
            };
            k += 1;
            ctrl.cycle(&input)[0]
        })
    });
}

fn cycles(c: &mut Criterion, recs: &[Recording], setups: &[TaskSetup]) {
    let mut g = c.benchmark_group("cycle");
    for (rec, setup) in recs.iter().zip(setups) {
        let name = &rec.run.name;
        let mut a = superposition(setup).unwrap();
        bench_cycles(&mut g, &format!("mode-a {name}"), &mut a, rec);
        for (res, label) in [
            (Resolution::Strict, "mode-b-strict"),
            (Resolution::Weighted, "mode-b-weighted"),
        ] {
            let mut b = prioritized(setup, res, rec.run.barrier).unwrap();
            bench_cycles(&mut g, &format!("{label} {name}"), &mut b, rec);
            b.qp_mut()
                .set_level_solver(tact_qp::LevelSolverKind::Clarabel);
            bench_cycles(&mut g, &format!("{label}-clarabel {name}"), &mut b, rec);
            let default_budget = tact_qp::QpSettings::default().budget.unwrap_or(1.0);
            for (fraction, budget) in [
                (default_budget, "budget-default"),
                (solver_bench::deadline::SMALL_BUDGET, "budget-small"),
            ] {
                let mut b = solver_bench::deadline::budgeted(setup, res, rec.run.barrier, fraction)
                    .unwrap();
                bench_cycles(&mut g, &format!("{label}-{budget} {name}"), &mut b, rec);
            }
        }
    }
    g.finish();

    let mut g = c.benchmark_group("qp-solve");
    for (res, label) in [
        (Resolution::Strict, "strict"),
        (Resolution::Weighted, "weighted"),
    ] {
        let inputs: Vec<tact_qp::CycleInput> = recs
            .iter()
            .flat_map(|r| r.qp_cycles.iter().map(|q| q.input.clone()))
            .collect();
        let front = prioritized(&setups[0], res, recs[0].run.barrier).unwrap();
        let mut qp = shadow(&front, res, tact_qp::LevelSolverKind::ActiveSet);
        g.bench_function(label, |b| b.iter(cycling(&inputs, |inp| qp.solve(inp)[0])));
    }
    g.finish();
}

fn solvers(c: &mut Criterion, recs: &[Recording], setups: &[TaskSetup]) {
    let settings = prioritized(&setups[0], Resolution::Strict, true)
        .unwrap()
        .qp()
        .clarabel_settings();
    for (id, res, problem, _) in PROBLEMS {
        let qps: Vec<&Qp> = recs
            .iter()
            .flat_map(|r| r.qp_cycles.iter())
            .flat_map(|q| {
                if res == Resolution::Strict {
                    q.strict.iter()
                } else {
                    q.weighted.iter()
                }
            })
            .filter(|q| q.problem == problem)
            .take(STATES)
            .collect();
        // One pattern per problem (the controller's pattern is fixed).
        let Some(first) = qps.first().copied() else {
            continue;
        };
        let qps: Vec<&Qp> = qps
            .into_iter()
            .filter(|q| q.P.same_pattern(&first.P) && q.A.same_pattern(&first.A))
            .collect();
        let mut g = c.benchmark_group(format!("qp/{id}"));
        let mut cl = clarabel_solver(first, &settings).unwrap();
        g.bench_function("clarabel", |b| {
            b.iter(cycling(&qps, |qp| {
                let _ = cl.update_P(&qp.P.nzval);
                let _ = cl.update_q(&qp.q);
                let _ = cl.update_A(&qp.A.nzval);
                let _ = cl.update_b(&qp.b);
                cl.solve();
                cl.solution.obj_val
            }))
        });
        for cfg in &OSQP_CONFIGS {
            let mut os = osqp_problem(first, cfg.eps).unwrap();
            g.bench_function(cfg.id, |b| {
                b.iter(cycling(&qps, |qp| {
                    os.update_P(osqp_csc(&qp.P));
                    os.update_A(osqp_csc(&qp.A));
                    os.update_lin_cost(&qp.q);
                    os.update_bounds(&qp.l, &qp.u);
                    os.solve().iter() as f64
                }))
            });
        }
        g.finish();
    }
}

fn all(c: &mut Criterion) {
    let recs = recordings();
    let setups = setups(&recs);
    dynamics(c, &recs);
    cycles(c, &recs, &setups);
    solvers(c, &recs, &setups);
}

criterion_group! {
    name = benches;
    config = Criterion::default()
        .sample_size(20)
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(2));
    targets = all
}
criterion_main!(benches);
