//! The file targets: every file the project reads, mutated from valid seeds that the project's own
//! writers made, and fed to its loader. An accepted file is then used as its consumer would (a
//! model's dynamics evaluated, a skill model sampled, a recording's QPs evaluated, a merge summarised,
//! a scenario planned), since a loader that accepts what its consumer cannot use only moves the crash.
use std::path::{Path, PathBuf};

use crate::mutate::{Rng, Syntax, mutate};
use crate::runner::{Outcome, Target, Worker};

/// A target made of seeds and a function that runs one mutant.
pub struct FileTarget {
    pub(crate) name: &'static str,
    pub(crate) syntax: Syntax,
    pub(crate) seeds: Vec<Vec<u8>>,
    pub(crate) exec: fn(&[u8], usize, &Path) -> Outcome,
}

struct FileWorker<'a> {
    target: &'a FileTarget,
    input: Vec<u8>,
    scratch: PathBuf,
}

impl Target for FileTarget {
    fn name(&self) -> &'static str {
        self.name
    }

    fn worker(&self, thread: usize) -> anyhow::Result<Box<dyn Worker + '_>> {
        let base = if Path::new("/dev/shm").is_dir() {
            PathBuf::from("/dev/shm")
        } else {
            std::env::temp_dir()
        };
        let scratch = base.join(format!(
            "tact-fuzz-{}-{}-{thread}",
            std::process::id(),
            self.name
        ));
        Ok(Box::new(FileWorker {
            target: self,
            input: Vec::new(),
            scratch,
        }))
    }
}

impl Worker for FileWorker<'_> {
    fn run(&mut self, rng: &mut Rng, _index: u64) -> Outcome {
        let which = rng.below(self.target.seeds.len());
        let seed = &self.target.seeds[which];
        // One input in 64 is a seed as written: the loaders must accept their own files.
        self.input = if rng.chance(1.0 / 64.0) {
            seed.clone()
        } else {
            mutate(seed, self.target.syntax, rng)
        };
        (self.target.exec)(&self.input, which, &self.scratch)
    }

    fn last_input(&self) -> Vec<u8> {
        self.input.clone()
    }
}

impl Drop for FileWorker<'_> {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.scratch);
    }
}

pub(crate) fn text(bytes: &[u8]) -> std::borrow::Cow<'_, str> {
    String::from_utf8_lossy(bytes)
}

pub(crate) fn all_finite<'a>(v: impl IntoIterator<Item = &'a f64>) -> bool {
    v.into_iter().all(|x| x.is_finite())
}

// --- URDF -------------------------------------------------------------------------------------------

const CHAIN3: &str = include_str!("../../crates/tact-sim/tests/robots/chain3.urdf");
const ARM6: &str = include_str!("../../crates/tact-sim/tests/robots/arm6.urdf");

pub fn urdf() -> FileTarget {
    FileTarget {
        name: "urdf",
        syntax: Syntax::Xml,
        seeds: vec![tact_robot::wam::URDF.into(), CHAIN3.into(), ARM6.into()],
        exec: exec_urdf,
    }
}

/// The WAM with its options (armature), the others with the defaults.
pub fn exec_urdf(bytes: &[u8], seed: usize, _: &Path) -> Outcome {
    use tact_robot::{RobotData, crba, rnea, urdf};
    let options = if seed == 0 {
        tact_robot::wam::options()
    } else {
        tact_robot::ModelOptions::default()
    };
    let model = match urdf::from_str(&text(bytes), &options) {
        Ok(m) => m,
        Err(e) => return Outcome::err(e.kind),
    };
    for l in model.links() {
        let i = &l.inertia;
        let iso = &l.joint_in_parent;
        if !(i.mass.is_finite()
            && all_finite(i.com.iter())
            && all_finite(i.inertia_about_com.iter())
            && all_finite(iso.translation.vector.iter())
            && all_finite(iso.rotation.coords.iter()))
        {
            return Outcome::Bad(format!("link {}: a non-finite inertia or origin", l.name));
        }
    }
    // Absent limits are ±∞ by design; NaN never is.
    for d in model.limits() {
        let v = [d.position_lower, d.position_upper, d.velocity, d.effort];
        if v.iter().any(|x| x.is_nan()) || d.position_lower > d.position_upper {
            return Outcome::Bad(format!("limits {d:?}"));
        }
    }
    if !all_finite(model.armature()) || !all_finite(model.gravity().iter()) {
        return Outcome::Bad("armature or gravity".into());
    }
    // The dynamics at the middle of the limits, at rest and moving.
    let q: Vec<f64> = model
        .limits()
        .iter()
        .map(|d| {
            let m = 0.5 * (d.position_lower + d.position_upper);
            if m.is_finite() { m } else { 0.3 }
        })
        .collect();
    let qd = vec![0.5; q.len()];
    let mut data = RobotData::new(&model);
    if !all_finite(rnea::bias_forces(&model, &mut data, &q, &qd).iter()) {
        return Outcome::Bad("bias forces".into());
    }
    if !all_finite(crba::mass_matrix(&model, &mut data, &q).iter()) {
        return Outcome::Bad("mass matrix".into());
    }
    Outcome::Ok
}

// --- Demonstrations CSV -----------------------------------------------------------------------------

fn demos(task: tact_skill::Task, count: usize) -> Vec<tact_skill::Demonstration> {
    tact_skill::synthetic::generate(task, count, 1).expect("the synthetic demonstrations build")
}

/// Every `keep`-th sample of each demonstration, so that seeds stay a few kB and mutants are fast.
fn thinned(demos: &[tact_skill::Demonstration], keep: usize) -> Vec<tact_skill::Demonstration> {
    demos
        .iter()
        .enumerate()
        .map(|(k, d)| {
            let dim = d.dim();
            let p: Vec<f64> = d
                .position()
                .chunks(dim)
                .step_by(keep)
                .flatten()
                .copied()
                .collect();
            let mut out =
                tact_skill::Demonstration::new(format!("d{k}"), dim, d.dt() * keep as f64, p)
                    .expect("a thinned demonstration is valid");
            if let Some(o) = d.orientation() {
                out = out
                    .with_orientation(o.iter().step_by(keep).copied().collect())
                    .expect("orientation of the same length");
            }
            out
        })
        .collect()
}

pub fn demos_csv() -> FileTarget {
    use tact_skill::{Task, demos_io};
    let tray = thinned(&demos(Task::Tray, 2), 20);
    let ironing = thinned(&demos(Task::Ironing, 2), 20);
    FileTarget {
        name: "demos-csv",
        syntax: Syntax::Csv,
        seeds: vec![
            demos_io::demos_to_csv(&tray).into_bytes(),
            demos_io::demos_to_csv(&ironing).into_bytes(),
        ],
        exec: exec_demos,
    }
}

pub fn exec_demos(bytes: &[u8], _: usize, _: &Path) -> Outcome {
    let demos = match tact_skill::demos_io::parse_demos(&text(bytes), "fuzz.csv") {
        Ok(d) => d,
        Err(e) => return Outcome::err(e),
    };
    for d in &demos {
        let checks = [
            ("dt", d.dt().is_finite() && d.dt() > 0.0),
            ("position", all_finite(d.position())),
            (
                "recorded velocity",
                d.recorded_velocity().is_none_or(all_finite),
            ),
            (
                "recorded acceleration",
                d.recorded_acceleration().is_none_or(all_finite),
            ),
            (
                "orientation",
                d.orientation()
                    .is_none_or(|o| all_finite(o.iter().flatten())),
            ),
            ("velocity", all_finite(&d.velocity())),
            ("acceleration", all_finite(&d.acceleration())),
        ];
        if let Some((what, _)) = checks.iter().find(|(_, ok)| !ok) {
            return Outcome::Bad(format!("a demonstration's {what}"));
        }
    }
    Outcome::Ok
}

// --- Skill model JSON -------------------------------------------------------------------------------

pub fn model_json() -> FileTarget {
    use tact_skill::{LearnParams, Task, learn};
    let model = |task: Task, states| {
        let params = LearnParams {
            states,
            ..LearnParams::default()
        };
        learn(&demos(task, 3), &params)
            .expect("the synthetic demonstrations learn")
            .to_json()
            .into_bytes()
    };
    FileTarget {
        name: "model-json",
        syntax: Syntax::Json,
        seeds: vec![model(Task::Tray, 3), model(Task::Ironing, 2)],
        exec: exec_model,
    }
}

pub fn exec_model(bytes: &[u8], _: usize, _: &Path) -> Outcome {
    let m = match tact_skill::SkillModel::from_json(&text(bytes), "fuzz.json") {
        Ok(m) => m,
        Err(e) => return Outcome::err(e),
    };
    let scalars = [
        m.kv(),
        m.alpha(),
        m.dt(),
        m.duration(),
        m.phase_duration(),
        m.phase_time_scale(),
        m.mean_samples(),
    ];
    // λ_min, λ_max and ρ are NaN when unknown (a model built by hand, or a file without them).
    let (lo, hi) = m.lambda_range();
    if [lo, hi, m.absolute_reg()].iter().any(|v| v.is_infinite()) {
        return Outcome::Bad("λ range or ρ infinite".into());
    }
    let stored = all_finite(&scalars)
        && all_finite(m.mu())
        && all_finite(m.sigma())
        && all_finite(m.stiffness())
        && all_finite(m.mean_start())
        && m.orientations()
            .is_none_or(|o| all_finite(o.iter().flatten()));
    if !stored {
        return Outcome::Bad("a stored value".into());
    }
    let dim = m.dim();
    let (mut k, mut s, mut x) = (vec![0.0; dim * dim], vec![0.0; dim * dim], vec![0.0; dim]);
    let d = m.duration();
    for t in [0.0, 0.37 * d, d, 2.0 * d, -1.0, 1e12] {
        if m.stiffness_at(t, &mut k).is_err()
            || m.covariance_at(t, &mut s).is_err()
            || m.attractor_at(t, &mut x).is_err()
        {
            return Outcome::Bad("a buffer of the model's own dimension refused".into());
        }
        let o = m.orientation_at(t);
        let checks = [
            ("stiffness", all_finite(&k)),
            ("covariance", all_finite(&s)),
            ("attractor", all_finite(&x)),
            ("orientation", o.is_none_or(|o| all_finite(&o))),
        ];
        if let Some((what, _)) = checks.iter().find(|(_, ok)| !ok) {
            return Outcome::Bad(format!("the model's {what} at t = {t}"));
        }
    }
    Outcome::Ok
}

// --- solver-bench recordings ------------------------------------------------------------------------

/// A recording of 3 joints with two cycles, one with its QPs: the shape `solver-bench record` writes,
/// small enough to mutate quickly.
fn recording() -> solver_bench::format::Recording {
    use solver_bench::format::*;
    let (n, m) = (3, 6);
    let mut input = tact_qp::CycleInput::new(n, m);
    input.q[1] = 0.25;
    input.mass[(0, 2)] = 0.1;
    input.mass[(2, 0)] = 0.1;
    let mut problem = tact_qp::QpProblem::new(n, m);
    problem.tau_max[1] = 12.5;
    problem.tau_min[1] = -12.5;
    // min ½ (2x₀² + x₁²) − x₀ s.t. x₀ + x₁ = 1, x₀ ≤ 0.8.
    let qp = Qp {
        problem: "hard".into(),
        n: 2,
        m: 2,
        P: SparseMatrix {
            nrows: 2,
            ncols: 2,
            colptr: vec![0, 1, 2],
            rowval: vec![0, 1],
            nzval: vec![2.0, 1.0],
        },
        q: vec![-1.0, 0.0],
        A: SparseMatrix {
            nrows: 2,
            ncols: 2,
            colptr: vec![0, 2, 3],
            rowval: vec![0, 1, 0],
            nzval: vec![1.0, 1.0, 1.0],
        },
        b: vec![1.0, 0.8],
        cones: vec![ConeBlock::Zero(1), ConeBlock::Nonnegative(1)],
        l: vec![1.0, -1e30],
        u: vec![1.0, 0.8],
        clarabel: ClarabelResult {
            status: "Solved".into(),
            iterations: 7,
            solve_time_s: 1e-5,
            x: vec![0.666_666_666_666_666_6, 0.333_333_333_333_333_4],
            objective: -0.222_222_222_222_222_2,
        },
    };
    let cycle = |k: usize| Cycle {
        k,
        time: k as f64 * 1e-3,
        q: input.q.clone(),
        qd: input.qdot.clone(),
        head: (k == 1).then(|| {
            Head::from_sample(&tact_risk::HeadSample::new(
                1e-3,
                tact_risk::HeadPose::new(
                    nalgebra::Vector3::new(0.5, 0.1, 1.2),
                    nalgebra::UnitQuaternion::identity(),
                ),
            ))
        }),
        tau: vec![0.5, -1.0, 0.0],
        active: Active::default(),
    };
    Recording {
        format: FORMAT.to_string(),
        run: RunInfo {
            name: "fuzz".into(),
            task: "tray".into(),
            scenario: "intrude".into(),
            scenario_parameters: serde_json::json!({"head_at": 0.5, "gaze": "away"}),
            controller: "qp-strict".into(),
            barrier: true,
            demos: 7,
            seed: 1,
            mocap_seed: 0,
            dt: 1e-3,
            duration_s: 3.0,
            qp_stride: 20,
        },
        n,
        task_dim: m,
        problem,
        cycles: vec![cycle(0), cycle(1)],
        qp_cycles: vec![QpCycle {
            k: 1,
            binding: true,
            input,
            torque_centre: vec![0.0; n],
            torque_half_width: vec![1.0; n],
            strict: vec![qp.clone()],
            weighted: vec![qp],
            strict_tau: vec![0.1; n],
            weighted_tau: vec![0.1; n],
        }],
    }
}

pub fn recording_json() -> FileTarget {
    let rec = recording();
    FileTarget {
        name: "recording",
        syntax: Syntax::Json,
        seeds: vec![
            serde_json::to_vec(&rec).expect("a recording serialises"),
            serde_json::to_vec_pretty(&rec).expect("a recording serialises"),
        ],
        exec: exec_recording,
    }
}

pub fn exec_recording(bytes: &[u8], _: usize, _: &Path) -> Outcome {
    let rec = match solver_bench::format::Recording::from_slice(bytes, Path::new("fuzz.json")) {
        Ok(r) => r,
        Err(e) => return Outcome::err(format!("{e:#}")),
    };
    // What `solver-bench bench` does with each QP: objective and violation at the recorded solution,
    // convexity, and OSQP's and Clarabel's matrices.
    let mut scratch = Vec::new();
    for c in &rec.qp_cycles {
        let _ = &rec.cycles[c.k];
        for qp in c.strict.iter().chain(&c.weighted) {
            let plain = all_finite(&qp.P.nzval)
                && all_finite(&qp.A.nzval)
                && all_finite(&qp.q)
                && all_finite(&qp.b)
                && all_finite(&qp.clarabel.x);
            if !plain {
                return Outcome::Bad("a QP entry".into());
            }
            let _ = qp.objective_at(&qp.clarabel.x);
            let _ = qp.violation_at(&qp.clarabel.x, &mut scratch);
            let _ = qp.strictly_convex();
            let _ = solver_bench::bench::osqp_csc(&qp.P);
        }
    }
    Outcome::Ok
}

// --- Study shards and merge -------------------------------------------------------------------------

/// Two shards of one study: the four files `tact study --shard` writes, in the order
/// `a/runs.csv`, `a/study.json`, `b/runs.csv`, `b/study.json`.
fn shards() -> Vec<Vec<u8>> {
    use tact_study::folder::StudyInfo;
    use tact_study::{RunRecord, Shard};
    let record = |job: usize, scenario: &str, seed: u64| RunRecord {
        job,
        task: "tray".into(),
        controller: if job.is_multiple_of(2) {
            "superposition"
        } else {
            "qp-strict"
        }
        .into(),
        scenario: scenario.into(),
        seed,
        head_at: (scenario == "intrude").then_some(0.5),
        head_offset_m: (scenario == "intrude").then_some(0.3),
        gaze: (scenario == "intrude").then(|| "away".into()),
        completed: job != 3,
        completion_time_s: (job != 3).then_some(3.1 + job as f64 * 0.01),
        min_head_distance_m: if scenario == "none" {
            f64::INFINITY
        } else {
            0.21
        },
        final_error_m: 0.003,
        max_deviation_m: 0.05 + job as f64 * 0.001,
        peak_torque_nm: 41.0,
        risk_integral_s: 0.4,
        min_phase_rate: 0.7,
        fallbacks: job as u64,
        saturated_steps: 12,
        joint_limit_violation_rad: 0.0,
        approach_speed_at_closest_m_per_s: 0.1,
        cycles_inside_protective_distance: 3,
        contact_while_approaching: 0,
        cycle_us_p50: 30.0,
        cycle_us_p99: 80.0,
        cycle_us_max: 200.0,
        steps: 3100,
        simulated_s: 3.1,
        wall_s: 2.0,
        ..RunRecord::default()
    };
    let info = |index| StudyInfo {
        tasks: vec!["tray".into()],
        controllers: vec!["superposition".into(), "qp-strict".into()],
        scenarios: vec!["none".into(), "intrude".into()],
        seeds: vec![1],
        latency_s: 0.02,
        push_force_n: None,
        rate_hz: 1000.0,
        jobs_total: 4,
        shard: Some(Shard { index, count: 2 }),
        robot: None,
        strategies: Vec::new(),
        scenario_details: Vec::new(),
        commit: Some("0123456789abcdef".into()),
        randomize: None,
        variations: Vec::new(),
    };
    let dir = std::env::temp_dir().join(format!("tact-fuzz-seed-{}", std::process::id()));
    let csv = |records: &[RunRecord]| {
        std::fs::create_dir_all(&dir).expect("a temporary folder");
        let p = dir.join("runs.csv");
        tact_study::record::write_runs_csv(&p, records).expect("runs.csv is written");
        let t = std::fs::read(&p).expect("runs.csv is read");
        let _ = std::fs::remove_dir_all(&dir);
        t
    };
    let json = |i: StudyInfo| serde_json::to_vec_pretty(&i).expect("study.json serialises");
    vec![
        csv(&[record(0, "none", 1), record(2, "intrude", 1)]),
        json(info(0)),
        csv(&[record(1, "none", 1), record(3, "intrude", 1)]),
        json(info(1)),
    ]
}

/// The study target mutates one of the four files (or two, or drops one); its input is the bundle.
pub struct StudyTarget {
    files: Vec<Vec<u8>>,
}

pub fn study() -> StudyTarget {
    StudyTarget { files: shards() }
}

struct StudyWorker<'a> {
    target: &'a StudyTarget,
    input: Vec<Option<Vec<u8>>>,
    scratch: PathBuf,
}

const STUDY_FILES: [&str; 4] = ["a/runs.csv", "a/study.json", "b/runs.csv", "b/study.json"];

impl Target for StudyTarget {
    fn name(&self) -> &'static str {
        "study-merge"
    }

    fn worker(&self, thread: usize) -> anyhow::Result<Box<dyn Worker + '_>> {
        let base = if Path::new("/dev/shm").is_dir() {
            PathBuf::from("/dev/shm")
        } else {
            std::env::temp_dir()
        };
        Ok(Box::new(StudyWorker {
            target: self,
            input: Vec::new(),
            scratch: base.join(format!("tact-fuzz-{}-study-{thread}", std::process::id())),
        }))
    }
}

impl Worker for StudyWorker<'_> {
    fn run(&mut self, rng: &mut Rng, _index: u64) -> Outcome {
        self.input = self.target.files.iter().cloned().map(Some).collect();
        for _ in 0..1 + usize::from(rng.chance(0.3)) {
            let k = rng.below(4);
            let syntax = if k.is_multiple_of(2) {
                Syntax::Csv
            } else {
                Syntax::Json
            };
            if rng.chance(0.03) {
                self.input[k] = None;
            } else if let Some(f) = &self.input[k] {
                self.input[k] = Some(mutate(f, syntax, rng));
            }
        }
        // A shard given twice, or the shards in the other order.
        let dirs: Vec<PathBuf> = match rng.below(20) {
            0 => vec![self.scratch.join("a"), self.scratch.join("a")],
            1 => vec![self.scratch.join("b"), self.scratch.join("a")],
            2 => vec![self.scratch.join("a")],
            _ => vec![self.scratch.join("a"), self.scratch.join("b")],
        };
        for (name, content) in STUDY_FILES.iter().zip(&self.input) {
            let p = self.scratch.join(name);
            let _ = std::fs::create_dir_all(p.parent().unwrap_or(&self.scratch));
            let written = match content {
                Some(c) => std::fs::write(&p, c),
                None => std::fs::remove_file(&p).or(Ok(())),
            };
            if let Err(e) = written {
                return Outcome::Err(format!("harness: writing {name}: {e}"));
            }
        }
        exec_merge(&dirs)
    }

    fn last_input(&self) -> Vec<u8> {
        let mut out = Vec::new();
        for (name, content) in STUDY_FILES.iter().zip(&self.input) {
            match content {
                Some(c) => {
                    out.extend(format!("==> {name} <==\n").bytes());
                    out.extend(c);
                    out.push(b'\n');
                }
                None => out.extend(format!("==> {name} (absent) <==\n").bytes()),
            }
        }
        out
    }
}

impl Drop for StudyWorker<'_> {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.scratch);
    }
}

/// `tact study merge`: the merge, then the summary of what it merged.
pub fn exec_merge(dirs: &[PathBuf]) -> Outcome {
    let merged = match tact_study::folder::merge(dirs) {
        Ok(m) => m,
        Err(e) => return Outcome::err(e),
    };
    for r in &merged.records {
        let v = [
            r.min_head_distance_m,
            r.final_error_m,
            r.max_deviation_m,
            r.peak_torque_nm,
            r.risk_integral_s,
            r.min_phase_rate,
            r.joint_limit_violation_rad,
            r.approach_speed_at_closest_m_per_s,
            r.cycle_us_p50,
            r.cycle_us_p99,
            r.cycle_us_max,
            r.simulated_s,
            r.wall_s,
        ];
        let opt = [
            r.head_at,
            r.head_offset_m,
            r.head_speed_m_per_s,
            r.push_force_n,
            r.dropout_start,
            r.dropout_duration,
            r.completion_time_s,
        ];
        // The distance to a head is +∞ without one; nothing else may be non-finite, and nothing NaN.
        if v.iter().chain(opt.iter().flatten()).any(|x| x.is_nan())
            || v[1..]
                .iter()
                .chain(opt.iter().flatten())
                .any(|x| x.is_infinite())
        {
            return Outcome::Bad("a run record".into());
        }
    }
    let i = &merged.info;
    if !(i.latency_s.is_finite() && i.rate_hz.is_finite())
        || i.push_force_n.is_some_and(|f| !f.is_finite())
    {
        return Outcome::Bad("the study's info".into());
    }
    let summary = tact_study::Summary::new(&merged.records);
    let _ = summary.markdown("tact-fuzz");
    Outcome::Ok
}

// --- Scenario parameters ----------------------------------------------------------------------------

/// `tact simulate`'s scenario flags, parsed as its CLI parses them.
#[derive(clap::Parser, Debug)]
struct ScenarioArgs {
    #[arg(long)]
    scenario: String,
    #[command(flatten)]
    overrides: tact_study::ScenarioOverrides,
}

pub struct ScenarioTarget;

struct ScenarioWorker {
    argv: Vec<String>,
}

impl Target for ScenarioTarget {
    fn name(&self) -> &'static str {
        "scenario"
    }

    fn worker(&self, _thread: usize) -> anyhow::Result<Box<dyn Worker + '_>> {
        Ok(Box::new(ScenarioWorker { argv: Vec::new() }))
    }
}

/// A value near a range's edges, non-finite, malformed, or anywhere.
fn value(rng: &mut Rng) -> String {
    match rng.below(4) {
        0 => rng.pick(crate::mutate::SPECIAL_NUMBERS).to_string(),
        1 => {
            let edge = *rng.pick(&[0.0, 1.0, 3.0, 200.0]);
            let eps = *rng.pick(&[0.0, 1e-12, -1e-12, 1e-3, -1e-3]);
            format!("{}", edge + eps)
        }
        2 => format!("{}", rng.range(-1.0, 4.0)),
        _ => format!("{:e}", rng.range(-300.0, 300.0).exp()),
    }
}

fn word(rng: &mut Rng, valid: &[&str]) -> String {
    let w = rng.pick(valid).to_string();
    if rng.chance(0.7) {
        w
    } else {
        String::from_utf8_lossy(&mutate(w.as_bytes(), Syntax::Csv, rng)).into_owned()
    }
}

impl Worker for ScenarioWorker {
    fn run(&mut self, rng: &mut Rng, _index: u64) -> Outcome {
        let names = tact_study::scenarios::names();
        self.argv = vec!["tact".into(), "--scenario".into(), word(rng, &names)];
        // Mostly the flags that apply, so that most inputs reach the range checks.
        for _ in 0..rng.below(5) {
            let flag = *rng.pick(&tact_study::scenarios::FLAGS);
            let v = match flag {
                "--gaze" => word(rng, &["toward", "away"]),
                "--push-dir" => word(rng, &["parallel", "vertical"]),
                _ => value(rng),
            };
            if rng.chance(0.5) {
                self.argv.push(format!("{flag}={v}"));
            } else {
                self.argv.extend([flag.to_string(), v]);
            }
        }
        let duration = *rng.pick(&[3.0, 12.0, 0.01, 1e-9, 1e6]);
        let step = *rng.pick(&[1e-3, 2e-3, 1e-2, 1e-6]);
        let points = *rng.pick(&[0usize, 1, 2, 50, 3000]);
        exec_scenario(&self.argv, duration, step, points)
    }

    fn last_input(&self) -> Vec<u8> {
        self.argv.join(" ").into_bytes()
    }
}

/// The flags parsed, the preset resolved and checked, then planned on a path of `points` points and
/// sampled over its run as the simulator samples it.
pub fn exec_scenario(argv: &[String], duration: f64, step: f64, points: usize) -> Outcome {
    use clap::Parser;
    use nalgebra::Vector3;
    let args = match ScenarioArgs::try_parse_from(argv) {
        Ok(a) => a,
        Err(e) => return Outcome::Err(format!("clap: {:?}", e.kind())),
    };
    let scenario = match tact_study::scenarios::resolve(&args.scenario, &args.overrides) {
        Ok(s) => s,
        Err(e) => return Outcome::err(e),
    };
    let path: Vec<Vector3<f64>> = (0..points)
        .map(|k| {
            let s = k as f64 / points.max(2) as f64;
            Vector3::new(0.5 + 0.1 * s, 0.4 - 0.8 * s, 0.5 + 0.05 * (6.0 * s).sin())
        })
        .collect();
    let plan = tact_sim::scenario::ScenarioPlan::new(scenario, duration, &path, step);
    for k in 0..=64 {
        let t = duration * 1.25 * k as f64 / 64.0;
        let pose = plan.head_pose(t);
        let _ = plan.visible(t);
        if !all_finite(pose.position.iter())
            || !all_finite(pose.orientation.coords.iter())
            || !all_finite(plan.push_at(t).iter())
        {
            return Outcome::Bad(format!("the plan at t = {t}"));
        }
    }
    Outcome::Ok
}
