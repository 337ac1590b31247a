//! The measurements of one run, on recorded cycles: rigid-body dynamics, whole control cycles of
//! each mode, tact-qp's solve alone, and Clarabel and OSQP on every exported QP.
use std::sync::Arc;
use std::time::Instant;

use anyhow::Context;
use clarabel::solver::IPSolver;
use tact_control::CycleInput;
use tact_qp::{LevelSolverKind, LevelStatus, QpController, Resolution};
use tact_robot::{RobotData, crba, factor, kinematics, rnea};
use tact_sim::mujoco_rs::mujoco_c;
use tact_sim::run::TaskSetup;

use crate::format::{Qp, Recording};
use crate::machine::Machine;
use crate::record::{prioritized, shadow, superposition, task_setup};
use crate::stats::Samples;
use tact_control::{Instrumented, InstrumentedController};

pub use crate::solvers::{
    Agreement, Disagreement, OSQP_CONFIGS, OsqpConfig, TOLERANCE, Tolerance, clarabel_solver,
    osqp_csc, osqp_problem, osqp_settings,
};
use crate::solvers::{Answer, compare, osqp_answer};

pub use crate::results::{
    ActiveFractions, Checks, FastPath, LevelFastPath, Ratio, RecordingSummary, Report, core_rows,
};
use crate::results::{active_fractions, frac, level_stats};

/// What to run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BenchOptions {
    /// A small subset (for CI): the first [`QUICK_CYCLES`] cycles of each recording and
    /// [`QUICK_QP_CYCLES`] of its QP cycles, one pass.
    pub quick: bool,
    /// Passes over the recorded cycles (every pass is measured).
    pub passes: usize,
    /// Mode (b)'s primary solver in every row but the `-clarabel` references (solver-bench's
    /// `--solver`).
    pub solver: LevelSolverKind,
}

impl BenchOptions {
    pub fn full() -> Self {
        Self {
            quick: false,
            passes: 5,
            solver: LevelSolverKind::ActiveSet,
        }
    }

    pub fn quick() -> Self {
        Self {
            quick: true,
            passes: 1,
            solver: LevelSolverKind::ActiveSet,
        }
    }
}

/// Cycles per recording in the quick subset (from the start of the run).
pub const QUICK_CYCLES: usize = 400;
/// QP cycles per recording in the quick subset (spread over the run).
pub const QUICK_QP_CYCLES: usize = 24;

/// The QP problems compared, as `(id, resolution, tact-qp problem name, label)`.
pub const PROBLEMS: [(&str, Resolution, &str, &str); 6] = [
    ("strict-hard", Resolution::Strict, "hard", "strict L1 hard"),
    (
        "strict-safety",
        Resolution::Strict,
        "safety",
        "strict L2 safety",
    ),
    ("strict-task", Resolution::Strict, "task", "strict L3 task"),
    (
        "strict-posture",
        Resolution::Strict,
        "posture",
        "strict L4 posture",
    ),
    (
        "weighted-hard",
        Resolution::Weighted,
        "hard",
        "weighted L1 hard",
    ),
    (
        "weighted-qp",
        Resolution::Weighted,
        "weighted",
        "weighted QP",
    ),
];

struct Prepared<'a> {
    rec: &'a Recording,
    setup: TaskSetup,
    cycles: usize,
    qp_cycles: Vec<usize>,
}

fn prepare<'a>(recs: &'a [Recording], opts: &BenchOptions) -> anyhow::Result<Vec<Prepared<'a>>> {
    let robot = Arc::new(tact_robot::wam::model()?);
    recs.iter()
        .map(|rec| {
            let setup = task_setup(&robot, &rec.run.task, rec.run.demos, rec.run.seed)?;
            let nq = rec.qp_cycles.len();
            let (cycles, qp_cycles) = if opts.quick {
                let m = QUICK_QP_CYCLES.min(nq);
                let qp = (0..m).map(|i| i * nq / m).collect();
                (QUICK_CYCLES.min(rec.cycles.len()), qp)
            } else {
                (rec.cycles.len(), (0..nq).collect())
            };
            Ok(Prepared {
                rec,
                setup,
                cycles,
                qp_cycles,
            })
        })
        .collect()
}

fn input_of(c: &crate::format::Cycle) -> (f64, Option<tact_risk::HeadSample>) {
    (c.time, c.head.map(|h| h.sample()))
}

/// Steps `c` (reset first) through the first `count` cycles of `rec`, timing each step; `after` sees each
/// cycle's index and the controller after its step.
pub fn replay<C: InstrumentedController>(
    c: &mut C,
    rec: &Recording,
    count: usize,
    samples: &mut Samples,
    mut after: impl FnMut(usize, &C),
) {
    c.reset();
    for cyc in rec.cycles.iter().take(count) {
        let (time, head) = input_of(cyc);
        let input = CycleInput {
            time,
            q: cyc.q.as_slice(),
            qd: cyc.qd.as_slice(),
            head,
        };
        samples.time(|| c.cycle(&input)[0]);
        after(cyc.k, c);
    }
}

/// tact-qp's solver settings before the tuning of issue 16 (iterative refinement on), the reference
/// of the accuracy check.
pub fn reference_solver_settings() -> tact_qp::SolverSettings {
    tact_qp::SolverSettings {
        iterative_refinement: true,
        time_limit: f64::INFINITY,
        ..tact_qp::SolverSettings::default()
    }
}

/// The largest iteration count of a cycle's Clarabel solves (0 without any).
fn max_iterations(t: &tact_qp::Telemetry) -> u32 {
    t.levels
        .iter()
        .chain([&t.weighted])
        .map(|l| l.iterations)
        .max()
        .unwrap_or(0)
}

/// Runs every measurement on `recs`. `progress` receives one line per section.
pub fn run(
    recs: &[Recording],
    opts: &BenchOptions,
    progress: &mut dyn FnMut(&str),
) -> anyhow::Result<Report> {
    let started = Instant::now();
    let mut machine = Machine::read();
    let passes = opts.passes.max(1);
    anyhow::ensure!(!recs.is_empty(), "no recordings");
    progress("learning the recordings' skills");
    let prepared = prepare(recs, opts)?;
    let mut rows = Vec::new();
    let mut allocations = Vec::new();
    let mut push = |name: &str, s: &Samples| {
        rows.push(s.row(name));
        allocations.push(s.allocations(name));
    };

    // ---------------------------------------------------------------------------------------
    // Rigid-body dynamics on the recorded states.
    progress("RNEA: tact and MuJoCo");
    let model = tact_robot::wam::model()?;
    let mut data = RobotData::new(&model);
    let mj = tact_sim::load_wam().context("MuJoCo's WAM")?;
    let mut md = mj.make_data();
    let n = model.dof_count();
    let mut states = Vec::new();
    for p in &prepared {
        let cs = &p.rec.cycles[..p.cycles];
        let dt = p.rec.run.dt;
        for (k, c) in cs.iter().enumerate() {
            let next = p.rec.cycles.get(k + 1).unwrap_or(c);
            let qdd: Vec<f64> = (0..n).map(|i| (next.qd[i] - c.qd[i]) / dt).collect();
            states.push((c.q.as_slice().to_vec(), c.qd.as_slice().to_vec(), qdd));
        }
    }
    let mut s_tact = Samples::with_capacity(states.len() * passes);
    let mut s_mj = Samples::with_capacity(states.len() * passes);
    let mut s_tact_pre = Samples::with_capacity(states.len() * passes);
    let mut s_mj_pre = Samples::with_capacity(states.len() * passes);
    let mut out = vec![0.0; n];
    let mut state = [vec![0.0; n], vec![0.0; n], vec![0.0; n]];
    let mut rnea_diff: f64 = 0.0;
    let armature = model.armature().to_vec();
    for pass in 0..passes {
        for (q_rec, qd_rec, qdd_rec) in &states {
            // Both sides read the state from warm buffers: MuJoCo's is copied into its mjData
            // before its timed calls, tact's into these.
            state[0].copy_from_slice(q_rec);
            state[1].copy_from_slice(qd_rec);
            state[2].copy_from_slice(qdd_rec);
            let [q, qd, qdd] = &state;
            s_tact.time(|| rnea::rnea(&model, &mut data, q, qd, qdd)[0]);
            md.qpos_mut().copy_from_slice(q);
            md.qvel_mut().copy_from_slice(qd);
            md.qacc_mut().copy_from_slice(qdd);
            // SAFETY: model and data are MuJoCo's own, sized for this model; `out` has nv entries.
            s_mj.time(|| unsafe {
                mujoco_c::mj_kinematics(mj.ffi(), md.ffi_mut());
                mujoco_c::mj_comPos(mj.ffi(), md.ffi_mut());
                mujoco_c::mj_comVel(mj.ffi(), md.ffi_mut());
                mujoco_c::mj_rne(mj.ffi(), md.ffi_mut(), 1, out.as_mut_ptr());
                out[0]
            });
            if pass == 0 {
                let t = rnea::rnea(&model, &mut data, q, qd, qdd);
                for i in 0..n {
                    rnea_diff = rnea_diff.max((t[i] - (out[i] + armature[i] * qdd[i])).abs());
                }
            }
            // Positions precomputed: the first call after the kinematics computes the position
            // stage (as mj_kinematics + mj_comPos), the timed call reuses it; the velocity and
            // acceleration passes are timed (mj_comVel + mj_rne).
            kinematics::forward_kinematics(&model, &mut data, q);
            rnea::rnea_at_current_kinematics(&model, &mut data, qd, qdd);
            s_tact_pre.time(|| rnea::rnea_at_current_kinematics(&model, &mut data, qd, qdd)[0]);
            // SAFETY: as above.
            s_mj_pre.time(|| unsafe {
                mujoco_c::mj_comVel(mj.ffi(), md.ffi_mut());
                mujoco_c::mj_rne(mj.ffi(), md.ffi_mut(), 1, out.as_mut_ptr());
                out[0]
            });
        }
    }
    push("rnea/tact", &s_tact);
    push("rnea/mujoco", &s_mj);
    push("rnea/tact-positions-precomputed", &s_tact_pre);
    push("rnea/mujoco-positions-precomputed", &s_mj_pre);

    // The mass matrix and its factorisation on the same states: tact's CRBA with its LᵀDL factor,
    // MuJoCo's mj_crb with mj_factorM (its LᵀDL, the same algorithm); from the state (the position
    // stages included) and with the positions precomputed.
    progress("CRBA and factorisation: tact and MuJoCo");
    let mut c_tact = Samples::with_capacity(states.len() * passes);
    let mut c_mj = Samples::with_capacity(states.len() * passes);
    let mut c_tact_pre = Samples::with_capacity(states.len() * passes);
    let mut c_mj_pre = Samples::with_capacity(states.len() * passes);
    let mut full_m = vec![0.0; n * n];
    let mut m_diff: f64 = 0.0;
    for pass in 0..passes {
        for (q_rec, _, _) in &states {
            // Warm inputs on both sides, as above.
            state[0].copy_from_slice(q_rec);
            let q = &state[0];
            c_tact.time(|| {
                crba::mass_matrix(&model, &mut data, q);
                f64::from(u8::from(factor::factor_mass_matrix(&model, &mut data)))
            });
            md.qpos_mut().copy_from_slice(q);
            // SAFETY: as above; qLD has the model's nC entries.
            c_mj.time(|| unsafe {
                mujoco_c::mj_kinematics(mj.ffi(), md.ffi_mut());
                mujoco_c::mj_comPos(mj.ffi(), md.ffi_mut());
                mujoco_c::mj_crb(mj.ffi(), md.ffi_mut());
                mujoco_c::mj_factorM(mj.ffi(), md.ffi_mut());
                md.ffi().qLD.read()
            });
            if pass == 0 {
                // SAFETY: `full_m` has nv × nv entries.
                unsafe { mujoco_c::mj_fullM(mj.ffi(), md.ffi(), full_m.as_mut_ptr()) };
                let m = data.mass_matrix();
                for i in 0..n {
                    for j in 0..n {
                        m_diff = m_diff.max((m[(i, j)] - full_m[i * n + j]).abs());
                    }
                }
            }
            // Positions precomputed: after the kinematics, the first call computes the position
            // stage (as mj_kinematics + mj_comPos), the timed call reuses it.
            kinematics::forward_kinematics(&model, &mut data, q);
            crba::mass_matrix_at_current_kinematics(&model, &mut data);
            c_tact_pre.time(|| {
                crba::mass_matrix_at_current_kinematics(&model, &mut data);
                f64::from(u8::from(factor::factor_mass_matrix(&model, &mut data)))
            });
            // SAFETY: as above.
            c_mj_pre.time(|| unsafe {
                mujoco_c::mj_crb(mj.ffi(), md.ffi_mut());
                mujoco_c::mj_factorM(mj.ffi(), md.ffi_mut());
                md.ffi().qLD.read()
            });
        }
    }
    push("crba/tact", &c_tact);
    push("crba/mujoco", &c_mj);
    push("crba/tact-positions-precomputed", &c_tact_pre);
    push("crba/mujoco-positions-precomputed", &c_mj_pre);

    // ---------------------------------------------------------------------------------------
    // Whole cycles.
    progress("mode (a) cycles");
    let total_cycles: usize = prepared.iter().map(|p| p.cycles).sum();
    let mut s = Samples::with_capacity(total_cycles * passes);
    for p in &prepared {
        let mut c = superposition(&p.setup)?;
        for _ in 0..passes {
            replay(&mut c, p.rec, p.cycles, &mut s, |_, _| {});
        }
    }
    push("cycle/mode-a", &s);

    let mut fast_paths = Vec::new();
    let mut replay_dtau: f64 = 0.0;
    for (resolution, fast, name) in [
        (Resolution::Strict, true, "cycle/mode-b-strict"),
        (Resolution::Weighted, true, "cycle/mode-b-weighted"),
        (Resolution::Strict, false, "cycle/mode-b-strict-clarabel"),
        (
            Resolution::Weighted,
            false,
            "cycle/mode-b-weighted-clarabel",
        ),
    ] {
        progress(name);
        let mut s = Samples::with_capacity(total_cycles * passes);
        let mut levels: Vec<Vec<LevelStatus>> = vec![Vec::new(); 5];
        let mut iterations = Vec::with_capacity(total_cycles * passes);
        let mut without = 0;
        let mut counted = 0;
        for p in &prepared {
            let mut c = prioritized(&p.setup, resolution, p.rec.run.barrier)?;
            c.qp_mut().set_level_solver(if fast {
                opts.solver
            } else {
                LevelSolverKind::Clarabel
            });
            for pass in 0..passes {
                replay(&mut c, p.rec, p.cycles, &mut s, |k, c| {
                    let t = c.qp().telemetry();
                    iterations.push(max_iterations(t));
                    if pass > 0 {
                        return;
                    }
                    counted += 1;
                    if t.solver_calls == 0 {
                        without += 1;
                    }
                    for (i, l) in t.levels.iter().enumerate() {
                        levels[i].push(l.status);
                    }
                    levels[4].push(t.weighted.status);
                    if fast
                        && resolution == Resolution::Strict
                        && opts.solver == LevelSolverKind::ActiveSet
                    {
                        let rec = &p.rec.cycles[k].tau;
                        for (a, b) in c.torques().iter().zip(rec) {
                            replay_dtau = replay_dtau.max((a - b).abs());
                        }
                    }
                });
            }
        }
        s.iterations = iterations;
        push(name, &s);
        if fast {
            let cycles: Vec<usize> = prepared.iter().map(|p| p.cycles).collect();
            if let Some(f) = s.fastest_pass(&cycles, passes) {
                push(&format!("{name}-fastest-pass"), &f);
            }
            let names: &[(usize, &str)] = if resolution == Resolution::Strict {
                &[
                    (0, "L1 hard"),
                    (1, "L2 safety"),
                    (2, "L3 task"),
                    (3, "L4 posture"),
                ]
            } else {
                &[(0, "L1 hard"), (4, "weighted QP")]
            };
            fast_paths.push(FastPath {
                mode: name.trim_start_matches("cycle/").to_string(),
                cycles: counted,
                cycles_without_solver: without,
                hit_rate: frac(without, counted),
                levels: names
                    .iter()
                    .map(|&(i, l)| level_stats(l, &levels[i]))
                    .collect(),
            });
        }
    }

    let replayed: Vec<_> = prepared
        .iter()
        .map(|p| crate::checkpoints::Replayed {
            rec: p.rec,
            setup: &p.setup,
            cycles: p.cycles,
        })
        .collect();
    let checkpoints = crate::checkpoints::measure(&replayed, passes, progress)?;

    // ---------------------------------------------------------------------------------------
    // The cycle budget: the controller as it runs on the robot, at the default budget and at an
    // artificially small one.
    let mut deadline = Vec::new();
    {
        let recs: Vec<_> = prepared
            .iter()
            .map(|p| (p.rec, &p.setup, p.cycles))
            .collect();
        let default_budget = tact_qp::QpSettings::default().budget.unwrap_or(1.0);
        for (resolution, fraction, name) in [
            (
                Resolution::Strict,
                default_budget,
                "cycle/mode-b-strict-budget-default",
            ),
            (
                Resolution::Weighted,
                default_budget,
                "cycle/mode-b-weighted-budget-default",
            ),
            (
                Resolution::Strict,
                crate::deadline::SMALL_BUDGET,
                "cycle/mode-b-strict-budget-small",
            ),
            (
                Resolution::Weighted,
                crate::deadline::SMALL_BUDGET,
                "cycle/mode-b-weighted-budget-small",
            ),
        ] {
            progress(name);
            let (s, run) =
                crate::deadline::replay_with_budget(&recs, resolution, fraction, passes, name)?;
            push(name, &s);
            deadline.push(run);
        }
    }

    // ---------------------------------------------------------------------------------------
    // tact-qp's solve() alone on the recorded QP inputs.
    progress("tact-qp solve() on the recorded QP inputs");
    let mut clarabel_settings = None;
    let mut reference_dtau: f64 = 0.0;
    for (resolution, name) in [
        (Resolution::Strict, "qp-solve/strict"),
        (Resolution::Weighted, "qp-solve/weighted"),
    ] {
        let total: usize = prepared.iter().map(|p| p.qp_cycles.len()).sum();
        let mut s = Samples::with_capacity(total * passes);
        for p in &prepared {
            let front = prioritized(&p.setup, resolution, p.rec.run.barrier)?;
            clarabel_settings.get_or_insert_with(|| front.qp().clarabel_settings());
            let mut qp: QpController = shadow(&front, resolution, opts.solver);
            let inputs: Vec<tact_qp::CycleInput> = p
                .qp_cycles
                .iter()
                .map(|&i| p.rec.qp_cycles[i].input.clone())
                .collect();
            for _ in 0..passes {
                for inp in &inputs {
                    s.time(|| qp.solve(inp)[0]);
                    s.iterations.push(max_iterations(qp.telemetry()));
                }
            }
            // The accuracy of the settings: every recorded QP input solved under them and under
            // the reference settings (tact-qp's before the tuning: iterative refinement on), with
            // Clarabel on every active level and with the active-set cascade.
            for solver in [LevelSolverKind::Clarabel, LevelSolverKind::ActiveSet] {
                let mut new = shadow(&front, resolution, solver);
                let mut settings = new.settings().clone();
                settings.solver = reference_solver_settings();
                let mut reference = QpController::new(new.problem().clone(), settings)?;
                for inp in &inputs {
                    let a = new.solve(inp).clone();
                    let b = reference.solve(inp);
                    for (x, y) in a.iter().zip(b.iter()) {
                        reference_dtau = reference_dtau.max((x - y).abs());
                    }
                }
            }
        }
        push(name, &s);
    }
    let clarabel_settings = clarabel_settings.context("no recording")?;

    // ---------------------------------------------------------------------------------------
    // Clarabel and OSQP on every exported QP.
    let mut agreement = Vec::new();
    let mut disagreements = Vec::new();
    let mut solver_rows: Vec<Vec<(String, Samples)>> = vec![Vec::new(); 1 + OSQP_CONFIGS.len()];
    let mut clarabel_replay_dx: f64 = 0.0;
    let mut s_update = Samples::default();
    let mut absent_problems = Vec::new();
    for (id, resolution, problem, _) in PROBLEMS {
        progress(&format!("Clarabel and OSQP: {id}"));
        // (recording, cycle, torque half-widths, QP) in recording order.
        let mut qps: Vec<(&str, usize, &[f64], &Qp)> = Vec::new();
        for p in &prepared {
            for &i in &p.qp_cycles {
                let qc = &p.rec.qp_cycles[i];
                let list = if resolution == Resolution::Strict {
                    &qc.strict
                } else {
                    &qc.weighted
                };
                for qp in list.iter().filter(|q| q.problem == problem) {
                    qps.push((&p.rec.run.name, qc.k, &qc.torque_half_width, qp));
                }
            }
        }
        if qps.is_empty() {
            absent_problems.push(id.to_string());
        }
        let mut s_c = Samples::with_capacity(qps.len() * passes);
        let mut c_answers: Vec<Answer> = Vec::with_capacity(qps.len());
        if let Some(&(_, _, _, first)) = qps.first() {
            let mut cl = clarabel_solver(first, &clarabel_settings)?;
            let mut pattern = first;
            for pass in 0..passes {
                for &(_, _, _, qp) in &qps {
                    if !(qp.P.same_pattern(&pattern.P) && qp.A.same_pattern(&pattern.A)) {
                        cl = clarabel_solver(qp, &clarabel_settings)?;
                        pattern = qp;
                    }
                    // Timed as one sample (update + solve, as for OSQP, whose update refactors),
                    // with the update's share kept apart.
                    let a0 = tact_alloc_count::allocations();
                    let t0 = Instant::now();
                    let ok = cl.update_P(&qp.P.nzval).is_ok()
                        && cl.update_q(&qp.q).is_ok()
                        && cl.update_A(&qp.A.nzval).is_ok()
                        && cl.update_b(&qp.b).is_ok();
                    let t1 = Instant::now();
                    if ok {
                        cl.solve();
                    }
                    let t2 = Instant::now();
                    let a1 = tact_alloc_count::allocations();
                    s_c.push((t2 - t0).as_nanos() as u64, a1 - a0);
                    s_c.iterations.push(cl.solution.iterations);
                    s_update.push((t1 - t0).as_nanos() as u64, 0);
                    if pass == 0 {
                        c_answers.push(Answer {
                            status: format!("{:?}", cl.solution.status),
                            x: cl.solution.x.clone(),
                        });
                    }
                }
            }
        }
        for ((_, _, _, qp), c) in qps.iter().zip(&c_answers) {
            for (x, y) in c.x.iter().zip(&qp.clarabel.x) {
                clarabel_replay_dx = clarabel_replay_dx.max((x - y).abs());
            }
        }
        solver_rows[0].push((format!("clarabel/{id}"), s_c));

        for (ci, cfg) in OSQP_CONFIGS.iter().enumerate() {
            let mut s_o = Samples::with_capacity(qps.len() * passes);
            let mut o_answers: Vec<Answer> = Vec::with_capacity(qps.len());
            if let Some(&(_, _, _, first)) = qps.first() {
                let mut os = osqp_problem(first, cfg.eps)?;
                let mut pattern = first;
                for pass in 0..passes {
                    for &(_, _, _, qp) in &qps {
                        if !(qp.P.same_pattern(&pattern.P) && qp.A.same_pattern(&pattern.A)) {
                            os = osqp_problem(qp, cfg.eps)?;
                            pattern = qp;
                        }
                        let (answer, iterations) = s_o.time(|| {
                            os.update_P(osqp_csc(&qp.P));
                            os.update_A(osqp_csc(&qp.A));
                            os.update_lin_cost(&qp.q);
                            os.update_bounds(&qp.l, &qp.u);
                            let st = os.solve();
                            ((pass == 0).then(|| osqp_answer(&st)), st.iter())
                        });
                        s_o.iterations.push(iterations);
                        if let Some(a) = answer {
                            o_answers.push(a);
                        }
                    }
                }
            }
            solver_rows[1 + ci].push((format!("{}/{id}", cfg.id), s_o));
            if !qps.is_empty() {
                let (a, d) = compare(cfg.id, id, &qps, &c_answers, &o_answers);
                agreement.push(a);
                disagreements.extend(d);
            }
        }
    }
    let order = |id: &str| {
        OSQP_CONFIGS
            .iter()
            .position(|c| c.id == id)
            .unwrap_or(usize::MAX)
    };
    disagreements.sort_by(|a, b| {
        order(&a.solver)
            .cmp(&order(&b.solver))
            .then(b.dobjective.total_cmp(&a.dobjective))
    });
    let update_row = s_update.row("clarabel data update");
    for (name, s) in solver_rows.iter().flatten() {
        if !s.is_empty() {
            push(name, s);
        }
    }

    // ---------------------------------------------------------------------------------------
    // The closed loop in MuJoCo.
    progress("closed-loop runs in MuJoCo");
    let closed_loop = crate::closed_loop::measure(if opts.quick { 1 } else { 3 })?;

    // ---------------------------------------------------------------------------------------
    // Ratios.
    let find = |name: &str| rows.iter().find(|r| r.name == name).cloned();
    let mut ratios = Vec::new();
    let mut ratio = |name: &str, num: &str, den: &str| {
        if let (Some(a), Some(b)) = (find(num), find(den)) {
            ratios.push(Ratio {
                name: name.to_string(),
                numerator: num.to_string(),
                denominator: den.to_string(),
                p50: a.p50_us / b.p50_us,
                p99: a.p99_us / b.p99_us,
            });
        }
    };
    ratio(
        "tact RNEA / MuJoCo (with kinematics)",
        "rnea/tact",
        "rnea/mujoco",
    );
    ratio(
        "tact RNEA / MuJoCo (positions precomputed)",
        "rnea/tact-positions-precomputed",
        "rnea/mujoco-positions-precomputed",
    );
    ratio(
        "tact CRBA + factor / MuJoCo mj_crb + mj_factorM (with kinematics)",
        "crba/tact",
        "crba/mujoco",
    );
    ratio(
        "tact CRBA + factor / MuJoCo mj_crb + mj_factorM (positions precomputed)",
        "crba/tact-positions-precomputed",
        "crba/mujoco-positions-precomputed",
    );
    ratio(
        "mode (a) cycle / MuJoCo RNEA",
        "cycle/mode-a",
        "rnea/mujoco",
    );
    ratio(
        "mode (b) strict cycle / mode (a) cycle",
        "cycle/mode-b-strict",
        "cycle/mode-a",
    );
    ratio(
        "mode (b) weighted cycle / mode (a) cycle",
        "cycle/mode-b-weighted",
        "cycle/mode-a",
    );
    for cfg in &OSQP_CONFIGS {
        for (id, _, _, label) in PROBLEMS {
            ratio(
                &format!("{} / Clarabel, {label}", cfg.label),
                &format!("{}/{id}", cfg.id),
                &format!("clarabel/{id}"),
            );
        }
    }

    // ---------------------------------------------------------------------------------------
    // Active constraints and summaries.
    let mut active = Vec::new();
    let mut recordings = Vec::new();
    for p in &prepared {
        let all: Vec<_> = p.rec.cycles.iter().collect();
        active.push(active_fractions(&p.rec.run.name, "all cycles", &all));
        let qcs: Vec<_> = p.rec.qp_cycles.iter().map(|q| &p.rec.cycles[q.k]).collect();
        active.push(active_fractions(&p.rec.run.name, "QP cycles", &qcs));
        recordings.push(RecordingSummary {
            name: p.rec.run.name.clone(),
            task: p.rec.run.task.clone(),
            scenario: p.rec.run.scenario.clone(),
            cycles: p.rec.cycles.len(),
            cycles_used: p.cycles,
            qp_cycles: p.rec.qp_cycles.len(),
            qp_cycles_used: p.qp_cycles.len(),
            qps_used: p
                .qp_cycles
                .iter()
                .map(|&i| p.rec.qp_cycles[i].strict.len() + p.rec.qp_cycles[i].weighted.len())
                .sum(),
        });
    }

    Ok(Report {
        format: "solver-bench-results/1".to_string(),
        quick: opts.quick,
        passes,
        machine: {
            machine.load_end = crate::machine::load_average();
            machine
        },
        recordings,
        rows,
        ratios,
        allocations,
        fast_paths,
        checkpoints,
        active,
        tolerance: TOLERANCE,
        agreement,
        disagreements,
        checks: Checks {
            rnea_max_diff_nm: rnea_diff,
            mass_matrix_max_diff: m_diff,
            replay_max_dtau_nm: replay_dtau,
            reference_settings_max_dtau_nm: reference_dtau,
            clarabel_replay_max_dx: clarabel_replay_dx,
            clarabel_update_p50_us: update_row.p50_us,
            clarabel_update_p99_us: update_row.p99_us,
            allocations_counted: crate::allocations_counted(),
        },
        deadline,
        closed_loop,
        absent_problems,
        wall_s: started.elapsed().as_secs_f64(),
    })
}
