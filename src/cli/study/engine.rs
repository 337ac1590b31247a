//! Running a list of jobs in parallel: the tasks are learned once per seed, the scenes built once per
//! task, the undisturbed reference of each task, controller and seed run once and reused by every
//! scenario of that triple.
use std::collections::{BTreeMap, BTreeSet};
use std::io::IsTerminal;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Instant;

use anyhow::{Context, anyhow};
use indicatif::{ProgressBar, ProgressStyle};
use tact::sim::controllers::{ControllerKind, ControllerOptions, build_controller};
use tact::sim::metrics::Metrics;
use tact::sim::mocap::MocapSettings;
use tact::sim::run::{RunResult, RunSettings, TaskSetup, run_in_scene};
use tact::sim::scenario::{Scenario, ScenarioPlan};
use tact::sim::scene::Scene;

use super::table::RunRecord;
use crate::cli::simulate::{TaskName, controller_label, task_scene, task_setup, wam};

/// A controller and whether its barrier is on (mode (b) only).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct ControllerVariant {
    pub kind: ControllerKind,
    pub barrier: bool,
}

impl ControllerVariant {
    pub fn label(&self) -> String {
        controller_label(self.kind, self.barrier)
    }
    pub fn options(&self) -> ControllerOptions {
        ControllerOptions {
            barrier: self.barrier,
            ..ControllerOptions::default()
        }
    }
}

/// A named scenario (the name a study was given, e.g. `push-vertical`).
#[derive(Debug, Clone, PartialEq)]
pub struct ScenarioVariant {
    pub label: String,
    pub scenario: Scenario,
}

/// One run of a study.
#[derive(Debug, Clone, PartialEq)]
pub struct Job {
    /// Position in the study's deterministic job order.
    pub index: usize,
    pub task: TaskName,
    pub controller: ControllerVariant,
    pub scenario: ScenarioVariant,
    pub seed: u64,
}

/// How to run the jobs.
#[derive(Debug, Clone, Copy)]
pub struct EngineSettings {
    /// Worker threads.
    pub jobs: usize,
    /// Motion-capture latency \[s\].
    pub latency: f64,
    /// Show a progress bar (on a terminal only).
    pub progress: bool,
}

/// The cross product in its deterministic order: task, controller, scenario, seed (innermost).
pub fn cross_product(
    tasks: &[TaskName],
    controllers: &[ControllerVariant],
    scenarios: &[ScenarioVariant],
    seeds: &[u64],
) -> Vec<Job> {
    let mut jobs = Vec::new();
    for &task in tasks {
        for &controller in controllers {
            for scenario in scenarios {
                for &seed in seeds {
                    jobs.push(Job {
                        index: jobs.len(),
                        task,
                        controller,
                        scenario: scenario.clone(),
                        seed,
                    });
                }
            }
        }
    }
    jobs
}

/// Whether `controller` can be built for a task; the error of the first failure otherwise.
pub fn probe_controller(controller: ControllerVariant, setup: &TaskSetup) -> anyhow::Result<()> {
    build_controller(controller.kind, setup, &controller.options())
        .map(drop)
        .map_err(|e| anyhow!("controller {}: {e}", controller.label()))
}

/// Learns the task of every (task, seed) of `jobs` once, to run at `rate` Hz.
pub fn learn_tasks(
    jobs: &[Job],
    threads: usize,
    rate: f64,
) -> anyhow::Result<BTreeMap<(TaskName, u64), Arc<TaskSetup>>> {
    let robot = wam()?;
    let keys: Vec<(TaskName, u64)> = jobs
        .iter()
        .map(|j| (j.task, j.seed))
        .collect::<BTreeSet<_>>()
        .into_iter()
        .collect();
    let setups = parallel_map(&keys, threads, None, |&(task, seed)| {
        task_setup(&robot, task, seed, None, rate).map(Arc::new)
    })?;
    Ok(keys.into_iter().zip(setups).collect())
}

type RefKey = (TaskName, &'static str, bool, u64);

struct Reference {
    result: RunResult,
    wall_s: f64,
}

/// Runs `jobs` and returns one record per job, in job order.
pub fn execute(
    jobs: &[Job],
    setups: &BTreeMap<(TaskName, u64), Arc<TaskSetup>>,
    settings: &EngineSettings,
) -> anyhow::Result<Vec<RunRecord>> {
    let threads = settings.jobs.max(1);
    let mut scenes: BTreeMap<TaskName, Scene> = BTreeMap::new();
    for job in jobs {
        if let std::collections::btree_map::Entry::Vacant(slot) = scenes.entry(job.task) {
            slot.insert(task_scene(setup_of(setups, job)?)?);
        }
    }
    let run_settings = |seed: u64| RunSettings {
        mocap: MocapSettings {
            latency: settings.latency,
            ..MocapSettings::default()
        },
        seed,
        keep_log: false,
        ..RunSettings::default()
    };
    // The references needed, one per task, controller and seed.
    let mut ref_jobs: Vec<&Job> = Vec::new();
    let mut seen = BTreeSet::new();
    for job in jobs {
        if seen.insert(ref_key(job)) {
            ref_jobs.push(job);
        }
    }
    let disturbed: Vec<&Job> = jobs
        .iter()
        .filter(|j| j.scenario.scenario != Scenario::None)
        .collect();
    let bar = progress_bar((ref_jobs.len() + disturbed.len()) as u64, settings.progress);
    let references = parallel_map(&ref_jobs, threads, Some(&bar), |job| {
        let setup = setup_of(setups, job)?;
        let scene = &scenes[&job.task];
        let mut controller =
            build_controller(job.controller.kind, setup, &job.controller.options())?;
        let started = Instant::now();
        let plan = ScenarioPlan::new(Scenario::None, setup.duration(), &[]);
        let r = run_in_scene(
            scene,
            setup,
            controller.as_mut(),
            &plan,
            None,
            &run_settings(job.seed),
        )
        .with_context(|| describe(job, "the undisturbed run"))?;
        Ok(Reference {
            result: r,
            wall_s: started.elapsed().as_secs_f64(),
        })
    })?;
    let references: BTreeMap<RefKey, Reference> = ref_jobs
        .iter()
        .map(|j| ref_key(j))
        .zip(references)
        .collect();
    let results = parallel_map(&disturbed, threads, Some(&bar), |job| {
        let setup = setup_of(setups, job)?;
        let scene = &scenes[&job.task];
        let reference = &references[&ref_key(job)];
        let mut controller =
            build_controller(job.controller.kind, setup, &job.controller.options())?;
        let started = Instant::now();
        let plan = ScenarioPlan::new(
            job.scenario.scenario,
            setup.duration(),
            &reference.result.tool_path,
        );
        let r = run_in_scene(
            scene,
            setup,
            controller.as_mut(),
            &plan,
            Some(&reference.result.tool_path),
            &run_settings(job.seed),
        )
        .with_context(|| describe(job, "the run"))?;
        Ok((r.metrics, started.elapsed().as_secs_f64()))
    })?;
    bar.finish_and_clear();
    let mut disturbed_results = disturbed.iter().map(|j| j.index).zip(results);
    let mut by_index: BTreeMap<usize, (Metrics, f64)> = BTreeMap::new();
    for (index, result) in &mut disturbed_results {
        by_index.insert(index, result);
    }
    jobs.iter()
        .map(|job| {
            let setup = setup_of(setups, job)?;
            let dt = setup.scene.timestep;
            let (metrics, wall) = match by_index.remove(&job.index) {
                Some(r) => r,
                None => {
                    let r = &references[&ref_key(job)];
                    (r.result.metrics.clone(), r.wall_s)
                }
            };
            Ok(RunRecord::new(job, &metrics, wall, dt))
        })
        .collect()
}

fn ref_key(job: &Job) -> RefKey {
    (
        job.task,
        job.controller.kind.name(),
        job.controller.barrier,
        job.seed,
    )
}

fn setup_of<'a>(
    setups: &'a BTreeMap<(TaskName, u64), Arc<TaskSetup>>,
    job: &Job,
) -> anyhow::Result<&'a TaskSetup> {
    setups
        .get(&(job.task, job.seed))
        .map(|s| &**s)
        .ok_or_else(|| anyhow!("no set-up for {} seed {}", job.task.name(), job.seed))
}

fn describe(job: &Job, what: &str) -> String {
    format!(
        "{what} of {} / {} / {} / seed {}",
        job.task.name(),
        job.controller.label(),
        job.scenario.label,
        job.seed
    )
}

fn progress_bar(total: u64, wanted: bool) -> ProgressBar {
    if !wanted || !std::io::stderr().is_terminal() {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::new(total);
    if let Ok(style) = ProgressStyle::with_template(
        "{spinner} [{elapsed_precise}] {bar:40} {pos}/{len} runs (eta {eta})",
    ) {
        bar.set_style(style);
    }
    bar
}

/// `f` over `items` on `threads` workers, results in item order. Stops at the first error.
fn parallel_map<T: Sync, R: Send>(
    items: &[T],
    threads: usize,
    bar: Option<&ProgressBar>,
    f: impl Fn(&T) -> anyhow::Result<R> + Sync,
) -> anyhow::Result<Vec<R>> {
    let next = AtomicUsize::new(0);
    let failed = std::sync::atomic::AtomicBool::new(false);
    let results: Mutex<Vec<Option<anyhow::Result<R>>>> =
        Mutex::new((0..items.len()).map(|_| None).collect());
    std::thread::scope(|scope| {
        for _ in 0..threads.min(items.len()).max(1) {
            scope.spawn(|| {
                loop {
                    if failed.load(Ordering::Relaxed) {
                        break;
                    }
                    let k = next.fetch_add(1, Ordering::Relaxed);
                    let Some(item) = items.get(k) else { break };
                    let r = f(item);
                    if r.is_err() {
                        failed.store(true, Ordering::Relaxed);
                    }
                    if let Some(bar) = bar {
                        bar.inc(1);
                    }
                    if let Ok(mut all) = results.lock() {
                        all[k] = Some(r);
                    }
                }
            });
        }
    });
    let all = results
        .into_inner()
        .map_err(|_| anyhow!("a worker thread panicked"))?;
    // The first error in item order, if any; otherwise every result.
    let mut out = Vec::with_capacity(items.len());
    for r in all {
        match r {
            Some(Ok(v)) => out.push(v),
            Some(Err(e)) => return Err(e),
            None => {}
        }
    }
    if out.len() != items.len() {
        return Err(anyhow!("a run was not done (a worker stopped early)"));
    }
    Ok(out)
}
