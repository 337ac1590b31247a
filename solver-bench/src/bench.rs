//! The measurements of one run, on recorded cycles: rigid-body dynamics, whole control cycles of
//! each mode, tact-qp's solve alone, and Clarabel and OSQP on every exported QP.
use std::borrow::Cow;
use std::sync::Arc;
use std::time::Instant;

use anyhow::Context;
use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, SupportedConeT};
use serde::Serialize;
use tact_control::CycleInput;
use tact_qp::{LevelSolverKind, LevelStatus, QpController, Resolution};
use tact_robot::{RobotData, crba, factor, kinematics, rnea};
use tact_sim::mujoco_rs::mujoco_c;
use tact_sim::run::TaskSetup;

use crate::format::{ConeBlock, Qp, Recording};
use crate::machine::Machine;
use crate::record::{prioritized, shadow, superposition, task_setup};
use crate::stats::{Allocations, Row, Samples};
use tact_control::{Instrumented, InstrumentedController};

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

/// An OSQP configuration compared with Clarabel.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OsqpConfig {
    /// Row prefix, e.g. `osqp`.
    pub id: &'static str,
    /// Label in the table.
    pub label: &'static str,
    /// eps_abs = eps_rel.
    pub eps: f64,
}

/// OSQP at a tight tolerance (for agreement) and at its default tolerance (for speed).
pub const OSQP_CONFIGS: [OsqpConfig; 2] = [
    OsqpConfig {
        id: "osqp",
        label: "OSQP (eps 1e-6)",
        eps: 1e-6,
    },
    OsqpConfig {
        id: "osqp-1e-3",
        label: "OSQP (eps 1e-3)",
        eps: 1e-3,
    },
];

/// OSQP's settings in this bench: eps_abs = eps_rel = `eps`, polishing on, at most 10 000
/// iterations, cold-started like Clarabel (the QPs of one problem come from cycles 20 ms apart,
/// and warm starts from there measured slower), OSQP's defaults otherwise (adaptive ρ, 10
/// scaling iterations), no time limit.
pub fn osqp_settings(eps: f64) -> osqp::Settings {
    osqp::Settings::default()
        .verbose(false)
        .eps_abs(eps)
        .eps_rel(eps)
        .polish(true)
        .max_iter(10_000)
        .warm_start(false)
}

/// When an OSQP answer agrees with Clarabel's on a QP.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Tolerance {
    /// |f_osqp − f_clarabel| ≤ objective_abs + objective_rel·|f_clarabel|.
    pub objective_abs: f64,
    pub objective_rel: f64,
    /// OSQP's largest constraint violation (rows of l ≤ A x ≤ u).
    pub violation: f64,
    /// ‖x_osqp − x_clarabel‖∞ where P is positive definite (unique solution; x: scaled torques
    /// u ∈ [−1, 1], 1e-3 is 0.1 % of each joint's torque box, and slacks). Problems with a
    /// singular P (levels 1-3, whose optimum is a set) are compared by objective and
    /// feasibility alone.
    pub solution: f64,
}

pub const TOLERANCE: Tolerance = Tolerance {
    objective_abs: 1e-6,
    objective_rel: 1e-5,
    violation: 1e-5,
    solution: 1e-3,
};

/// Agreement of one OSQP configuration with Clarabel on one problem.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Agreement {
    /// `osqp` or `osqp-1e-3`.
    pub solver: String,
    pub problem: String,
    pub qps: usize,
    /// QPs whose P is positive definite (solution compared too).
    pub strictly_convex: usize,
    /// Clarabel's statuses on the replay, e.g. `("Solved", 410)`.
    pub clarabel_status: Vec<(String, usize)>,
    pub osqp_status: Vec<(String, usize)>,
    /// Largest ‖Δx‖∞ over the QPs with P ≻ 0, and over all.
    pub max_dx_strictly_convex: f64,
    pub max_dx: f64,
    /// Largest |Δτ| of the torque part (w ∘ Δu) [N·m], over all QPs.
    pub max_dtau_nm: f64,
    /// Largest |Δf|.
    pub max_dobjective: f64,
    pub max_violation_osqp: f64,
    pub max_violation_clarabel: f64,
    /// QPs outside [`TOLERANCE`], and why (a QP may count under several): no solution from
    /// OSQP (infeasibility or non-convexity claimed), objective off, constraints violated, and
    /// solution off while objective and feasibility agree (P ≻ 0 only: a flat, ill-conditioned
    /// objective).
    pub disagreements: usize,
    pub no_solution: usize,
    pub objective_off: usize,
    pub violation_off: usize,
    pub solution_off_only: usize,
}

/// One QP on which an OSQP configuration and Clarabel disagree beyond [`TOLERANCE`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Disagreement {
    pub solver: String,
    pub recording: String,
    pub cycle: usize,
    pub problem: String,
    pub clarabel_status: String,
    pub osqp_status: String,
    pub dx: f64,
    pub dobjective: f64,
    pub objective_clarabel: f64,
    pub violation_osqp: f64,
    pub strictly_convex: bool,
}

/// A ratio of two rows.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Ratio {
    pub name: String,
    pub numerator: String,
    pub denominator: String,
    pub p50: f64,
    pub p99: f64,
}

/// Fast paths of one mode.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FastPath {
    pub mode: String,
    pub cycles: usize,
    /// Cycles in which Clarabel never ran.
    pub cycles_without_solver: usize,
    pub hit_rate: f64,
    /// Per level (or the weighted QP): fast-path hits, Clarabel solves, inactive.
    pub levels: Vec<LevelFastPath>,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LevelFastPath {
    pub level: String,
    pub fast: usize,
    pub solved: usize,
    pub failed: usize,
    pub inactive: usize,
    /// fast / (fast + solved + failed).
    pub hit_rate: f64,
}

/// Fractions of cycles with active constraints.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ActiveFractions {
    pub recording: String,
    /// `all cycles` or `QP cycles`.
    pub over: String,
    pub cycles: usize,
    pub effort_limit: f64,
    pub rate_limit: f64,
    /// Effort or rate limit.
    pub torque_limits: f64,
    pub barrier_enabled: f64,
    pub barrier_active: f64,
    /// Level-1 rows not satisfiable (s* > 0).
    pub hard_infeasible: f64,
    pub safety_active: f64,
    /// Closed-loop cycles in which Clarabel ran.
    pub clarabel_called: f64,
}

/// Consistency checks of the run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Checks {
    /// max |τ_tact − (τ_mujoco + armature ∘ q̈)| over the RNEA states [N·m] (mj_rne leaves the
    /// armature out).
    pub rnea_max_diff_nm: f64,
    /// max |M_tact − M_mujoco| (entries, armature included in both) over the same states [kg·m²].
    pub mass_matrix_max_diff: f64,
    /// max |τ_replay − τ_recorded| of mode (b) strict replayed on the recorded states [N·m].
    pub replay_max_dtau_nm: f64,
    /// max |τ − τ_reference| [N·m] over every recorded QP input, strict and weighted, fast paths
    /// on and off: tact-qp's solver settings against [`reference_solver_settings`] (the settings
    /// before the tuning).
    pub reference_settings_max_dtau_nm: f64,
    /// max |x_replay − x_recorded| of Clarabel on the exported QPs.
    pub clarabel_replay_max_dx: f64,
    /// p50 and p99 of Clarabel's data update (update_P/q/A/b) alone, included in the
    /// `clarabel/*` rows \[µs\].
    pub clarabel_update_p50_us: f64,
    pub clarabel_update_p99_us: f64,
    /// Whether heap allocations were counted (the counting allocator is installed).
    pub allocations_counted: bool,
}

/// What a recording contributed.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RecordingSummary {
    pub name: String,
    pub task: String,
    pub scenario: String,
    pub cycles: usize,
    pub cycles_used: usize,
    pub qp_cycles: usize,
    pub qp_cycles_used: usize,
    pub qps_used: usize,
}

/// Everything a run measured.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Report {
    pub format: String,
    pub quick: bool,
    pub passes: usize,
    pub machine: Machine,
    pub recordings: Vec<RecordingSummary>,
    pub rows: Vec<Row>,
    pub ratios: Vec<Ratio>,
    pub allocations: Vec<Allocations>,
    pub fast_paths: Vec<FastPath>,
    /// Each checkpoint's attempts, hits and worth in time.
    pub checkpoints: Vec<crate::checkpoints::CheckpointStats>,
    pub active: Vec<ActiveFractions>,
    pub tolerance: Tolerance,
    pub agreement: Vec<Agreement>,
    pub disagreements: Vec<Disagreement>,
    pub checks: Checks,
    /// Whole undisturbed tray runs in MuJoCo per mode: the real-time factor.
    pub closed_loop: Vec<crate::closed_loop::ClosedLoop>,
    /// Mode (b) under its cycle budget (default and small).
    pub deadline: Vec<crate::deadline::DeadlineRun>,
    /// Problems of [`PROBLEMS`] that Clarabel never solved in the recordings (no rows for them).
    pub absent_problems: Vec<String>,
    pub wall_s: f64,
}

/// Rows every run has, in the order of the report (then `clarabel/<problem>` and
/// `<osqp config>/<problem>` for every problem of [`PROBLEMS`] that the recordings hold).
pub fn core_rows() -> Vec<String> {
    [
        "rnea/tact",
        "rnea/mujoco",
        "rnea/tact-positions-precomputed",
        "rnea/mujoco-positions-precomputed",
        "crba/tact",
        "crba/mujoco",
        "crba/tact-positions-precomputed",
        "crba/mujoco-positions-precomputed",
        "cycle/mode-a",
        "cycle/mode-b-strict",
        "cycle/mode-b-weighted",
        "cycle/mode-b-strict-fastest-pass",
        "cycle/mode-b-weighted-fastest-pass",
        "cycle/mode-b-strict-clarabel",
        "cycle/mode-b-weighted-clarabel",
        "cycle/mode-b-strict-budget-default",
        "cycle/mode-b-weighted-budget-default",
        "cycle/mode-b-strict-budget-small",
        "cycle/mode-b-weighted-budget-small",
        "qp-solve/strict",
        "qp-solve/weighted",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect()
}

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

fn level_stats(name: &str, s: &[LevelStatus]) -> LevelFastPath {
    let count = |f: &dyn Fn(&LevelStatus) -> bool| s.iter().filter(|x| f(x)).count();
    let fast = count(&|x| *x == LevelStatus::FastPath);
    let solved = count(&|x| *x == LevelStatus::Solved);
    let failed = count(&|x| matches!(x, LevelStatus::Failed(_)));
    let inactive = count(&|x| *x == LevelStatus::Inactive);
    let ran = fast + solved + failed;
    LevelFastPath {
        level: name.to_string(),
        fast,
        solved,
        failed,
        inactive,
        hit_rate: if ran > 0 {
            fast as f64 / ran as f64
        } else {
            f64::NAN
        },
    }
}

/// A Clarabel solver for an exported QP (its pattern and data), with the given settings.
pub fn clarabel_solver(
    qp: &Qp,
    settings: &DefaultSettings<f64>,
) -> anyhow::Result<DefaultSolver<f64>> {
    let mat = |m: &crate::format::SparseMatrix| {
        CscMatrix::new(
            m.nrows,
            m.ncols,
            m.colptr.clone(),
            m.rowval.clone(),
            m.nzval.clone(),
        )
    };
    let cones: Vec<SupportedConeT<f64>> = qp
        .cones
        .iter()
        .map(|c| match *c {
            ConeBlock::Zero(k) => SupportedConeT::ZeroConeT(k),
            ConeBlock::Nonnegative(k) => SupportedConeT::NonnegativeConeT(k),
        })
        .collect();
    DefaultSolver::new(
        &mat(&qp.P),
        &qp.q,
        &mat(&qp.A),
        &qp.b,
        &cones,
        settings.clone(),
    )
    .map_err(|e| anyhow::anyhow!("Clarabel refused an exported QP: {e}"))
}

/// An exported sparse matrix as OSQP's, borrowed.
pub fn osqp_csc(m: &crate::format::SparseMatrix) -> osqp::CscMatrix<'_> {
    osqp::CscMatrix {
        nrows: m.nrows,
        ncols: m.ncols,
        indptr: Cow::Borrowed(&m.colptr),
        indices: Cow::Borrowed(&m.rowval),
        data: Cow::Borrowed(&m.nzval),
    }
}

/// An OSQP problem for an exported QP with [`osqp_settings`]`(eps)`.
pub fn osqp_problem(qp: &Qp, eps: f64) -> anyhow::Result<osqp::Problem> {
    osqp::Problem::new(
        osqp_csc(&qp.P),
        &qp.q,
        osqp_csc(&qp.A),
        &qp.l,
        &qp.u,
        &osqp_settings(eps),
    )
    .map_err(|e| anyhow::anyhow!("OSQP refused an exported QP: {e:?}"))
}

/// One solver's answer on one QP.
#[derive(Debug, Clone)]
struct Answer {
    status: String,
    x: Vec<f64>,
}

fn osqp_answer(s: &osqp::Status<'_>) -> Answer {
    use osqp::Status as S;
    let (status, x) = match s {
        S::Solved(sol) => ("Solved", sol.x().to_vec()),
        S::SolvedInaccurate(sol) => ("SolvedInaccurate", sol.x().to_vec()),
        S::MaxIterationsReached(sol) => ("MaxIterationsReached", sol.x().to_vec()),
        S::TimeLimitReached(sol) => ("TimeLimitReached", sol.x().to_vec()),
        S::PrimalInfeasible(_) | S::PrimalInfeasibleInaccurate(_) => ("PrimalInfeasible", vec![]),
        S::DualInfeasible(_) | S::DualInfeasibleInaccurate(_) => ("DualInfeasible", vec![]),
        S::NonConvex(_) => ("NonConvex", vec![]),
        _ => ("Unknown", vec![]),
    };
    Answer {
        status: status.to_string(),
        x,
    }
}

fn tally(v: &[String]) -> Vec<(String, usize)> {
    let mut out: Vec<(String, usize)> = Vec::new();
    for s in v {
        match out.iter_mut().find(|(k, _)| k == s) {
            Some((_, c)) => *c += 1,
            None => out.push((s.clone(), 1)),
        }
    }
    out
}

fn frac(num: usize, den: usize) -> f64 {
    if den == 0 {
        f64::NAN
    } else {
        num as f64 / den as f64
    }
}

fn active_fractions(name: &str, over: &str, cycles: &[&crate::format::Cycle]) -> ActiveFractions {
    let n = cycles.len();
    let c = |f: &dyn Fn(&crate::format::Active) -> bool| {
        frac(cycles.iter().filter(|x| f(&x.active)).count(), n)
    };
    ActiveFractions {
        recording: name.to_string(),
        over: over.to_string(),
        cycles: n,
        effort_limit: c(&|a| a.effort),
        rate_limit: c(&|a| a.rate),
        torque_limits: c(&|a| a.effort || a.rate),
        barrier_enabled: c(&|a| a.barrier_enabled),
        barrier_active: c(&|a| a.barrier),
        hard_infeasible: c(&|a| a.hard_violation > 0.0),
        safety_active: c(&|a| a.safety),
        clarabel_called: c(&|a| a.solver_calls > 0),
    }
}

/// Agreement of one OSQP configuration's answers with Clarabel's on the QPs of one problem.
fn compare(
    solver: &str,
    problem: &str,
    qps: &[(&str, usize, &[f64], &Qp)],
    clarabel: &[Answer],
    osqp: &[Answer],
) -> (Agreement, Vec<Disagreement>) {
    let status = |v: &[Answer]| tally(&v.iter().map(|x| x.status.clone()).collect::<Vec<_>>());
    let mut a = Agreement {
        solver: solver.to_string(),
        problem: problem.to_string(),
        qps: qps.len(),
        strictly_convex: 0,
        clarabel_status: status(clarabel),
        osqp_status: status(osqp),
        max_dx_strictly_convex: 0.0,
        max_dx: 0.0,
        max_dtau_nm: 0.0,
        max_dobjective: 0.0,
        max_violation_osqp: 0.0,
        max_violation_clarabel: 0.0,
        disagreements: 0,
        no_solution: 0,
        objective_off: 0,
        violation_off: 0,
        solution_off_only: 0,
    };
    let mut out = Vec::new();
    let mut scratch = Vec::new();
    let t = TOLERANCE;
    for (((rec, k, half_width, qp), c), o) in qps.iter().zip(clarabel).zip(osqp) {
        let convex = qp.strictly_convex();
        a.strictly_convex += usize::from(convex);
        let fc = qp.objective_at(&c.x);
        a.max_violation_clarabel = a
            .max_violation_clarabel
            .max(qp.violation_at(&c.x, &mut scratch));
        let (dx, dtau, dobj, viol) = if o.x.len() == qp.n {
            let dx =
                c.x.iter()
                    .zip(&o.x)
                    .map(|(x, y)| (x - y).abs())
                    .fold(0.0, f64::max);
            let dtau = half_width
                .iter()
                .enumerate()
                .map(|(i, w)| w * (c.x[i] - o.x[i]).abs())
                .fold(0.0, f64::max);
            let fo = qp.objective_at(&o.x);
            (
                dx,
                dtau,
                (fo - fc).abs(),
                qp.violation_at(&o.x, &mut scratch),
            )
        } else {
            (f64::INFINITY, f64::INFINITY, f64::INFINITY, f64::INFINITY)
        };
        a.max_dx = a.max_dx.max(dx);
        a.max_dtau_nm = a.max_dtau_nm.max(dtau);
        if convex {
            a.max_dx_strictly_convex = a.max_dx_strictly_convex.max(dx);
        }
        a.max_dobjective = a.max_dobjective.max(dobj);
        a.max_violation_osqp = a.max_violation_osqp.max(viol);
        let objective_ok = dobj <= t.objective_abs + t.objective_rel * fc.abs();
        let violation_ok = viol <= t.violation;
        let solution_ok = !convex || dx <= t.solution;
        if !(objective_ok && violation_ok && solution_ok) {
            a.disagreements += 1;
            if o.x.len() != qp.n {
                a.no_solution += 1;
            } else {
                a.objective_off += usize::from(!objective_ok);
                a.violation_off += usize::from(!violation_ok);
                a.solution_off_only += usize::from(objective_ok && violation_ok);
            }
            out.push(Disagreement {
                solver: solver.to_string(),
                recording: rec.to_string(),
                cycle: *k,
                problem: problem.to_string(),
                clarabel_status: c.status.clone(),
                osqp_status: o.status.clone(),
                dx,
                dobjective: dobj,
                objective_clarabel: fc,
                violation_osqp: viol,
                strictly_convex: convex,
            });
        }
    }
    (a, out)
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
