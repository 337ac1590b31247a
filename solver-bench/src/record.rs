//! Recording: runs the simulated closed loop under mode (b) (strict, barrier on) and keeps every
//! cycle's state, and every `qp_stride`-th cycle's QP input and QPs.
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Instant;

use anyhow::Context;
use nalgebra::{DMatrix, DVector};
use tact_control::{
    CycleInput, CycleObserver, Observed, Prioritized, PrioritizedParams, Superposition,
};
use tact_qp::{LevelSolverKind, QpController, Resolution};
use tact_robot::RobotModel;
use tact_sim::controllers::task_params;
use tact_sim::run::{RunSettings, TaskSetup};
use tact_sim::scenario::{EARLY, Gaze, PushDirection, Scenario};
use tact_skill::Task;
use tact_study::{Reference, run_on_path};

use crate::format::{Active, Cycle, FORMAT, Head, Qp, QpCycle, Recording, RunInfo};

/// A run to record.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RunSpec {
    /// File stem.
    pub name: &'static str,
    pub task: Task,
    /// What the scenario is, in words (the file records it with its parameters).
    pub scenario_name: &'static str,
    /// The tact-sim scenario.
    pub scenario: Scenario,
    /// Mode (b)'s distance barrier.
    pub barrier: bool,
}

/// The two recorded runs, mode (b) strict with the barrier on: a tray run with an early
/// inattentive intrusion, the head 0.15 m beside the path at a quarter of it (the `intrude`
/// preset stands 0.3 m away, where the barrier never binds), and an ironing run with a 40 N push
/// across the strokes from 25 % to 75 % of the movement (the `push` preset pushes 10 N, which the
/// torque limits never notice).
pub const RUNS: [RunSpec; 2] = [
    RunSpec {
        name: "tray-early-inattentive",
        task: Task::Tray,
        scenario_name: "early-inattentive",
        scenario: Scenario::Intrude {
            head_at: EARLY,
            head_offset: 0.15,
            gaze: Gaze::Away,
        },
        barrier: true,
    },
    RunSpec {
        name: "ironing-push",
        task: Task::Ironing,
        scenario_name: "push",
        scenario: Scenario::Push {
            force: 40.0,
            direction: PushDirection::Parallel,
        },
        barrier: true,
    },
];

/// Cycles where only the barrier binds carry their QPs every this many cycles.
pub const BARRIER_STRIDE: usize = 5;

/// Options of a recording.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RecordOptions {
    /// Every `qp_stride`-th cycle carries its QPs.
    pub qp_stride: usize,
    /// Synthetic demonstrations and their seed.
    pub demos: usize,
    pub seed: u64,
    /// Motion-capture jitter seed.
    pub mocap_seed: u64,
}

impl Default for RecordOptions {
    fn default() -> Self {
        Self {
            qp_stride: 20,
            demos: 7,
            seed: 1,
            mocap_seed: 0,
        }
    }
}

fn task_name(t: Task) -> &'static str {
    match t {
        Task::Tray => "tray",
        Task::Ironing => "ironing",
    }
}

/// The task of a recording, learned again from its synthetic demonstrations (deterministic).
pub fn task_setup(
    robot: &Arc<RobotModel>,
    task: &str,
    demos: usize,
    seed: u64,
) -> anyhow::Result<TaskSetup> {
    let t = Task::parse(task).with_context(|| format!("unknown task {task}"))?;
    TaskSetup::synthetic(Arc::clone(robot), t, demos, seed)
        .with_context(|| format!("learning the {task} task"))
}

/// Mode (b) as the sim's controller factory builds it (strict or weighted, no wall-clock limit).
pub fn prioritized(
    setup: &TaskSetup,
    resolution: Resolution,
    barrier: bool,
) -> anyhow::Result<Prioritized> {
    let mut p = PrioritizedParams {
        barrier,
        ..PrioritizedParams::default()
    };
    p.qp.resolution = resolution;
    p.qp.solver.time_limit = f64::INFINITY;
    Ok(Prioritized::new(
        Arc::clone(&setup.robot),
        Arc::clone(&setup.skill),
        task_params(setup),
        p,
    )?)
}

/// Mode (a).
pub fn superposition(setup: &TaskSetup) -> anyhow::Result<Superposition> {
    Ok(Superposition::new(
        Arc::clone(&setup.robot),
        Arc::clone(&setup.skill),
        task_params(setup),
    )?)
}

/// A QP controller with mode (b)'s settings and the given resolution and primary solver.
pub fn shadow(of: &Prioritized, resolution: Resolution, solver: LevelSolverKind) -> QpController {
    let mut s = of.qp().settings().clone();
    s.resolution = resolution;
    s.level_solver = solver;
    QpController::new(of.qp().problem().clone(), s).expect("problem and settings already accepted")
}

/// Which constraints bind `tau` for `input` (the QP input as the cycle used it, of `problem`).
pub fn activity(
    problem: &tact_qp::QpProblem,
    input: &tact_qp::CycleInput,
    tau: &[f64],
    qp: &tact_qp::Telemetry,
) -> Active {
    let n = tau.len();
    let mut a = Active {
        hard_violation: qp.hard_violation,
        solver_calls: qp.solver_calls,
        ..Active::default()
    };
    for (i, &t) in tau.iter().enumerate() {
        let (tmin, tmax) = (problem.tau_min[i], problem.tau_max[i]);
        let (tp, d) = (input.tau_prev[i], problem.dtau_max(i));
        let (lo, hi) = (tmin.max(tp - d), tmax.min(tp + d));
        let w = if lo.is_finite() && hi.is_finite() {
            0.5 * (hi - lo)
        } else {
            1.0
        };
        let tol = 1e-6 * w.max(1e-9);
        if hi.is_finite() && t >= hi - tol {
            if hi == tmax {
                a.effort = true;
            } else {
                a.rate = true;
            }
        }
        if lo.is_finite() && t <= lo + tol {
            if lo == tmin {
                a.effort = true;
            } else {
                a.rate = true;
            }
        }
    }
    a.safety = input.safety.activity > 1e-3;
    let b = &input.barrier;
    if b.enabled {
        a.barrier_enabled = true;
        // q̈ = M⁻¹(τ − h).
        let m = input.mass.clone();
        let rhs = DVector::from_column_slice(tau) - &input.bias;
        let qdd = match m.cholesky() {
            Some(c) => c.solve(&rhs),
            None => DVector::from_element(n, f64::NAN),
        };
        let normal = b.normal.normalize();
        let j: &DMatrix<f64> = &input.safety.jacobian;
        let hd = normal.dot(&(j * &input.qdot - &b.head_velocity));
        let hdd = normal.dot(&(j * &qdd + &input.safety.jdot_qdot));
        let g = &problem.barrier;
        let margin = hdd + g.k1 * hd + g.k0 * (b.distance - g.d_min);
        a.barrier_margin = Some(margin);
        // Binding or violated; a NaN margin (M not factorable) counts as binding.
        a.barrier = margin.is_nan() || margin <= 1e-3;
    }
    a
}

/// Records each cycle of the closed-loop mode (b) controller it observes.
struct Recorder {
    strict_off: QpController,
    weighted_off: QpController,
    /// Same settings as the closed loop (fast paths on): checks that the QP input is recorded as
    /// the cycle used it.
    check: QpController,
    stride: usize,
    k: usize,
    /// The QP input's τ_prev when the cycle starts.
    tau_prev: DVector<f64>,
    cycles: Vec<Cycle>,
    qp_cycles: Vec<QpCycle>,
    replay_max_dtau: f64,
}

impl Recorder {
    fn new(of: &Prioritized, stride: usize) -> Self {
        Self {
            strict_off: shadow(of, Resolution::Strict, LevelSolverKind::Clarabel),
            weighted_off: shadow(of, Resolution::Weighted, LevelSolverKind::Clarabel),
            check: shadow(of, Resolution::Strict, LevelSolverKind::ActiveSet),
            stride: stride.max(1),
            k: 0,
            tau_prev: of.qp_input().tau_prev.clone(),
            cycles: Vec::new(),
            qp_cycles: Vec::new(),
            replay_max_dtau: 0.0,
        }
    }
}

fn exports(c: &QpController) -> Vec<Qp> {
    c.solved_last_cycle()
        .into_iter()
        .map(|p| Qp::from_export(&c.export(p)))
        .collect()
}

impl CycleObserver<Prioritized> for Recorder {
    fn before(&mut self, inner: &Prioritized, _input: &CycleInput<'_>) {
        // The QP input's τ_prev is the last command when the cycle starts (mode (a)'s torque of
        // the cycle in the first one); the controller overwrites it with the new command.
        self.tau_prev = inner.qp_input().tau_prev.clone();
    }

    fn after(&mut self, inner: &Prioritized, input: &CycleInput<'_>, torques: &[f64]) {
        let tau = torques.to_vec();
        let mut qin = inner.qp_input().clone();
        qin.tau_prev = if self.k == 0 {
            qin.tau_fallback.clone()
        } else {
            self.tau_prev.clone()
        };
        let check = self.check.solve(&qin).clone();
        let dtau = check
            .iter()
            .zip(&tau)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        self.replay_max_dtau = self.replay_max_dtau.max(dtau);
        let qp = inner.qp();
        let active = activity(qp.problem(), &qin, &tau, qp.telemetry());
        self.cycles.push(Cycle {
            k: self.k,
            time: input.time,
            q: DVector::from_column_slice(input.q),
            qd: DVector::from_column_slice(input.qd),
            head: input.head.as_ref().map(Head::from_sample),
            tau: tau.clone(),
            active,
        });
        // QPs every `stride` cycles, at every cycle where a torque limit binds or the level-1
        // rows are infeasible (rare), and at every fifth cycle where the barrier binds (it can
        // bind for seconds).
        let limits = active.effort || active.rate || active.hard_violation > 0.0;
        let binding = limits || active.barrier;
        let keep = self.k.is_multiple_of(self.stride)
            || limits
            || (active.barrier && self.k.is_multiple_of(BARRIER_STRIDE));
        if keep {
            let st = self.strict_off.solve(&qin).as_slice().to_vec();
            let strict = exports(&self.strict_off);
            let scaling = self.strict_off.torque_scaling();
            let wt = self.weighted_off.solve(&qin).as_slice().to_vec();
            let weighted = exports(&self.weighted_off);
            self.qp_cycles.push(QpCycle {
                k: self.k,
                binding,
                input: qin,
                torque_centre: scaling.centre,
                torque_half_width: scaling.half_width,
                strict,
                weighted,
                strict_tau: st,
                weighted_tau: wt,
            });
        }
        self.k += 1;
    }

    fn reset(&mut self) {
        self.k = 0;
        self.cycles.clear();
        self.qp_cycles.clear();
        self.replay_max_dtau = 0.0;
    }
}

/// What a recording run reports besides the recording.
#[derive(Debug, Clone, PartialEq)]
pub struct RecordReport {
    pub path: PathBuf,
    pub bytes: u64,
    pub cycles: usize,
    pub qp_cycles: usize,
    pub wall_s: f64,
    /// Largest |Δτ| between the closed-loop torque and tact-qp re-solving the recorded QP input
    /// (0: the recorded inputs are the ones the cycles used).
    pub replay_max_dtau: f64,
}

/// Records `spec` (its undisturbed reference first, when the scenario needs the path).
pub fn record_run(spec: &RunSpec, opts: &RecordOptions) -> anyhow::Result<(Recording, f64)> {
    let robot = Arc::new(tact_robot::wam::model()?);
    let task = task_name(spec.task);
    let setup = task_setup(&robot, task, opts.demos, opts.seed)?;
    let scenario = spec.scenario;
    scenario.validate().map_err(anyhow::Error::msg)?;
    let settings = RunSettings {
        seed: opts.mocap_seed,
        keep_log: false,
        ..RunSettings::default()
    };
    let scene = setup.build_scene()?;
    let needs_path = !matches!(scenario, Scenario::Push { .. } | Scenario::None);
    let reference = if needs_path {
        let mut c = prioritized(&setup, Resolution::Strict, spec.barrier)?;
        Some(Reference::run(&scene, &setup, &mut c, &settings)?)
    } else {
        None
    };
    let path = reference
        .as_ref()
        .map(|r| r.result().as_reference())
        .unwrap_or_default();
    let inner = prioritized(&setup, Resolution::Strict, spec.barrier)?;
    let recorder = Recorder::new(&inner, opts.qp_stride);
    let mut observed = Observed::new(inner, recorder);
    run_on_path(
        &scene,
        &setup,
        &mut observed,
        path,
        &scenario.into(),
        &settings,
    )
    .with_context(|| format!("the {} run", spec.name))?;
    let (inner, rec) = observed.into_parts();
    let recording = Recording {
        format: FORMAT.to_string(),
        run: RunInfo {
            name: spec.name.to_string(),
            task: task.to_string(),
            scenario: spec.scenario_name.to_string(),
            scenario_parameters: serde_json::to_value(spec.scenario)?,
            controller: "qp-strict".to_string(),
            barrier: spec.barrier,
            demos: opts.demos,
            seed: opts.seed,
            mocap_seed: opts.mocap_seed,
            dt: setup.scene.timestep,
            duration_s: setup.duration(),
            qp_stride: rec.stride,
        },
        n: robot.dof_count(),
        task_dim: inner.qp().task_dim(),
        problem: inner.qp().problem().clone(),
        cycles: rec.cycles,
        qp_cycles: rec.qp_cycles,
    };
    Ok((recording, rec.replay_max_dtau))
}

/// The file of a run in `dir`.
pub fn file_of(dir: &Path, spec: &RunSpec) -> PathBuf {
    dir.join(format!("{}.json", spec.name))
}

/// Records every run of [`RUNS`] into `dir`.
pub fn record_all(dir: &Path, opts: &RecordOptions) -> anyhow::Result<Vec<RecordReport>> {
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    let mut out = Vec::new();
    for spec in &RUNS {
        let started = Instant::now();
        let (rec, dtau) = record_run(spec, opts)?;
        let path = file_of(dir, spec);
        rec.save(&path)?;
        out.push(RecordReport {
            bytes: std::fs::metadata(&path)?.len(),
            path,
            cycles: rec.cycles.len(),
            qp_cycles: rec.qp_cycles.len(),
            wall_s: started.elapsed().as_secs_f64(),
            replay_max_dtau: dtau,
        });
    }
    Ok(out)
}

/// Loads every run of [`RUNS`] from `dir`.
pub fn load_all(dir: &Path) -> anyhow::Result<Vec<Recording>> {
    RUNS.iter()
        .map(|s| Recording::load(&file_of(dir, s)))
        .collect()
}

/// Whether `dir` holds every run in the current format.
pub fn present(dir: &Path) -> bool {
    RUNS.iter().all(|s| file_of(dir, s).is_file())
}
