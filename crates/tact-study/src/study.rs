//! A study: the cross product of tasks, controllers, scenarios and seeds, run in parallel. Each task is
//! learned once per seed and its scene built once; the undisturbed reference of each task, controller
//! and seed runs once and serves every scenario of that triple (docs/method.md §6).
use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;
use std::sync::Arc;

use serde::{Deserialize, Serialize};
use tact_sim::RobotSpec;
use tact_sim::mocap::MocapSettings;
use tact_sim::run::{DEFAULT_RATE, RunSettings, TaskSetup};
use tact_sim::scene::Scene;
use tact_skill::{SkillModel, Task};

use crate::controllers::StudyController;
use crate::error::{Result, StudyError};
use crate::paired::{Disturbance, Reference, Timed};
use crate::parallel::{Progress, parallel_map};
use crate::randomize::{Variation, Varied};
use crate::record::RunRecord;
use crate::scenarios::NamedScenario;

/// What a study compares.
#[derive(Debug, Clone)]
pub struct StudySpec {
    /// The robot every task runs on ([`RobotSpec::wam`] by default).
    pub robot: RobotSpec,
    pub tasks: Vec<Task>,
    pub controllers: Vec<StudyController>,
    pub scenarios: Vec<NamedScenario>,
    /// Each seed learns every task from its own synthetic demonstrations and draws its own
    /// motion-capture jitter.
    pub seeds: Vec<u64>,
    /// Synthetic demonstrations per task and seed. Default 7, the paper's.
    pub demonstrations: usize,
    /// The control rate of every run \[Hz\]. Default 1000.
    pub rate: f64,
    /// Motion-capture latency \[s\]. Default tact-sim's (20 ms).
    pub latency: f64,
    /// The force of every push scenario \[N\], replacing its preset's; `None` keeps them.
    pub push_force: Option<f64>,
    /// `--randomize N`: N variations of every scenario per task and seed, drawn from the seed
    /// ([`crate::randomize`]; `walk-through` and `intrude` only). `None`: each scenario as it is.
    pub randomize: Option<usize>,
}

impl StudySpec {
    /// A study of `controllers` on the WAM's two tasks, under `scenarios`, seed 1, at the defaults.
    pub fn new(
        robot: RobotSpec,
        controllers: Vec<StudyController>,
        scenarios: Vec<NamedScenario>,
    ) -> Self {
        Self {
            robot,
            tasks: vec![Task::Tray, Task::Ironing],
            controllers,
            scenarios,
            seeds: vec![1],
            demonstrations: tact_skill::synthetic::DEFAULT_COUNT,
            rate: DEFAULT_RATE,
            latency: MocapSettings::default().latency,
            push_force: None,
            randomize: None,
        }
    }
}

/// One run of a study.
#[derive(Debug, Clone, PartialEq)]
pub struct Job {
    /// Position in the study's deterministic job order.
    pub index: usize,
    pub task: Task,
    pub controller: StudyController,
    pub scenario: NamedScenario,
    pub seed: u64,
    /// The scenario's drawn variation, in a randomised study.
    pub variation: Option<Variation>,
}

impl Job {
    /// `task / controller / scenario / seed N[ / variation I]`, for messages.
    pub fn describe(&self) -> String {
        let mut s = format!(
            "{} / {} / {} / seed {}",
            self.task.name(),
            self.controller.label(),
            self.scenario.label,
            self.seed
        );
        if let Some(v) = &self.variation {
            s.push_str(&format!(" / variation {}", v.index));
        }
        s
    }

    /// What the run is disturbed by: the variation's description, or the scenario's.
    pub fn disturbance(&self) -> Disturbance {
        match &self.variation {
            Some(v) => Disturbance::from(v.spec()),
            None => self.scenario.disturbance(),
        }
    }

    /// Whether the run is its undisturbed reference.
    pub fn is_undisturbed(&self) -> bool {
        self.variation.is_none() && self.scenario.is_undisturbed()
    }
}

/// `--shard i/n`: the jobs i, i + n, i + 2n, … of the study's job order (0 ≤ i < n).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    pub index: usize,
    pub count: usize,
}

impl Shard {
    /// Reads `i/n`.
    pub fn parse(s: &str) -> std::result::Result<Self, String> {
        let bad = || {
            format!(
                "`{s}` is not a shard i/n with 0 ≤ i < n (e.g. 0/4, 1/4, 2/4, 3/4 for four slices)"
            )
        };
        let (i, n) = s.split_once('/').ok_or_else(bad)?;
        let index: usize = i.trim().parse().map_err(|_| bad())?;
        let count: usize = n.trim().parse().map_err(|_| bad())?;
        if count == 0 || index >= count {
            return Err(bad());
        }
        Ok(Shard { index, count })
    }

    /// Whether the job at `index` is in this shard.
    pub fn holds(&self, index: usize) -> bool {
        index % self.count == self.index
    }
}

/// A study ready to run: its spec checked, its jobs in order.
#[derive(Debug, Clone)]
pub struct Study {
    spec: StudySpec,
    jobs: Vec<Job>,
}

fn unique<T>(items: &[T], what: &str, name: impl Fn(&T) -> String) -> Result<()> {
    for (k, a) in items.iter().enumerate() {
        if items[..k].iter().any(|b| name(b) == name(a)) {
            return Err(StudyError::Spec(format!(
                "{what} `{}` is listed twice",
                name(a)
            )));
        }
    }
    Ok(())
}

impl Study {
    /// Checks `spec` (no name twice, scenarios in range, a rate tact-sim runs, only scenarios that vary
    /// when randomised) and lays out the cross product in its deterministic order: task, controller,
    /// scenario, seed, variation (innermost). A variation depends on the scenario, the seed and its
    /// index only, so every controller (and task) runs the same ones.
    pub fn new(mut spec: StudySpec) -> Result<Self> {
        unique(&spec.tasks, "task", |t| t.name().into())?;
        unique(&spec.controllers, "controller", |c| c.label().into())?;
        unique(&spec.scenarios, "scenario", |s| s.label.clone())?;
        unique(&spec.seeds, "seed", u64::to_string)?;
        if !tact_sim::run::RATES.contains(&spec.rate) {
            return Err(StudyError::Spec(format!(
                "a control rate of {} Hz is outside {}..={} Hz",
                spec.rate,
                tact_sim::run::RATES.start(),
                tact_sim::run::RATES.end()
            )));
        }
        for s in &mut spec.scenarios {
            if let Some(f) = spec.push_force {
                s.set_push_force(f);
            }
            s.validate()?;
            if s.spec().payload.is_some() {
                return Err(StudyError::Spec(format!(
                    "scenario `{}` declares a payload: a study runs every scenario with each task's own \
                     (the tray's, the iron's); run it with `tact simulate`",
                    s.label
                )));
            }
            if !s.spec().controller.is_empty() {
                return Err(StudyError::Spec(format!(
                    "scenario `{}` sets controller parameters ([controller]): a study runs every \
                     controller with its own; run it with `tact simulate`",
                    s.label
                )));
            }
        }
        let varied = match spec.randomize {
            None => None,
            Some(0) => {
                return Err(StudyError::Spec(
                    "--randomize takes a number of variations ≥ 1".into(),
                ));
            }
            Some(n) => Some((
                n,
                spec.scenarios
                    .iter()
                    .map(Varied::of)
                    .collect::<Result<Vec<_>>>()?,
            )),
        };
        let mut jobs = Vec::new();
        for &task in &spec.tasks {
            for controller in &spec.controllers {
                for (k, scenario) in spec.scenarios.iter().enumerate() {
                    for &seed in &spec.seeds {
                        let variations: Vec<Option<Variation>> = match &varied {
                            None => vec![None],
                            Some((n, kinds)) => Variation::draw_many(kinds[k], seed, *n)
                                .into_iter()
                                .map(Some)
                                .collect(),
                        };
                        for variation in variations {
                            jobs.push(Job {
                                index: jobs.len(),
                                task,
                                controller: controller.clone(),
                                scenario: scenario.clone(),
                                seed,
                                variation,
                            });
                        }
                    }
                }
            }
        }
        Ok(Self { spec, jobs })
    }

    /// Keeps the jobs `keep` accepts and numbers them again (a study that skips some combinations).
    pub fn retain(mut self, keep: impl Fn(&Job) -> bool) -> Self {
        self.jobs.retain(keep);
        for (k, j) in self.jobs.iter_mut().enumerate() {
            j.index = k;
        }
        self
    }

    pub fn spec(&self) -> &StudySpec {
        &self.spec
    }

    /// Every job, in order.
    pub fn jobs(&self) -> &[Job] {
        &self.jobs
    }

    /// `study.json` for this study, or for its `shard`.
    pub fn info(&self, shard: Option<Shard>) -> crate::folder::StudyInfo {
        crate::folder::StudyInfo {
            tasks: self.spec.tasks.iter().map(|t| t.name().into()).collect(),
            controllers: self
                .spec
                .controllers
                .iter()
                .map(|c| c.label().into())
                .collect(),
            scenarios: self
                .spec
                .scenarios
                .iter()
                .map(|s| s.label.clone())
                .collect(),
            seeds: self.spec.seeds.clone(),
            latency_s: self.spec.latency,
            push_force_n: self.spec.push_force,
            rate_hz: self.spec.rate,
            jobs_total: self.jobs.len(),
            shard,
            robot: Some(robot_record(&self.spec.robot)),
            strategies: self
                .spec
                .controllers
                .iter()
                .map(|c| crate::folder::StrategyRecord {
                    label: c.label().into(),
                    params: c.params(),
                })
                .collect(),
            scenario_details: self
                .spec
                .scenarios
                .iter()
                .map(|s| crate::folder::ScenarioRecord {
                    label: s.label.clone(),
                    scenario: crate::scenarios::spec_parameters(&s.spec()),
                    file: s.file.as_ref().map(|f| f.path.display().to_string()),
                    content: s.text().map(str::to_string),
                })
                .collect(),
            commit: Some(crate::folder::built_commit().to_string()),
            randomize: self.spec.randomize,
            variations: self.variations().iter().map(Variation::record).collect(),
        }
    }

    /// Every variation of a randomised study, once each (in job order of their first run).
    pub fn variations(&self) -> Vec<Variation> {
        let mut seen = BTreeSet::new();
        self.jobs
            .iter()
            .filter_map(|j| j.variation)
            .filter(|v| seen.insert((v.scenario, v.seed, v.index)))
            .collect()
    }

    /// Runs the jobs of `shard` (all of them for `None`) on `threads` workers and returns one record per
    /// job, in job order. Every controller is built once for the first set-up before anything runs, so
    /// that a controller that cannot be built fails the study at once.
    pub fn run(
        &self,
        shard: Option<Shard>,
        threads: usize,
        progress: &dyn Progress,
    ) -> Result<Vec<RunRecord>> {
        self.run_profiled(shard, threads, progress)
            .map(|(records, _)| records)
    }

    /// [`Study::run`], and where its time went besides the runs: the learning, the scenes, the
    /// undisturbed references (each record carries its own run's [`tact_sim::run::RunProfile`]).
    pub fn run_profiled(
        &self,
        shard: Option<Shard>,
        threads: usize,
        progress: &dyn Progress,
    ) -> Result<(Vec<RunRecord>, StudyProfile)> {
        let started = std::time::Instant::now();
        let jobs: Vec<&Job> = self
            .jobs
            .iter()
            .filter(|j| shard.is_none_or(|s| s.holds(j.index)))
            .collect();
        let setups = self.learn(&jobs, threads)?;
        if let Some(setup) = setups.values().next() {
            for c in &self.spec.controllers {
                c.build(setup)?;
            }
        }
        let learned = std::time::Instant::now();
        let mut scenes: BTreeMap<Task, Scene> = BTreeMap::new();
        for (&(task, _), setup) in &setups {
            if let std::collections::btree_map::Entry::Vacant(slot) = scenes.entry(task) {
                slot.insert(setup.build_scene()?);
            }
        }
        let built = std::time::Instant::now();
        let lab = Lab {
            setups: &setups,
            scenes: &scenes,
            latency: self.spec.latency,
            settings: |seed| RunSettings {
                mocap: MocapSettings {
                    latency: self.spec.latency,
                    ..MocapSettings::default()
                },
                seed,
                keep_log: false,
                ..RunSettings::default()
            },
        };
        let (records, references) = lab.execute(&jobs, threads, progress)?;
        let profile = StudyProfile {
            learn_s: (learned - started).as_secs_f64(),
            scenes_s: (built - learned).as_secs_f64(),
            references: references.references,
            references_wall_s: references.references_wall_s,
            references_profile: references.references_profile,
            runs_profile: references.runs,
            wall_s: started.elapsed().as_secs_f64(),
        };
        Ok((records, profile))
    }

    /// Learns the task of every (task, seed) of `jobs` once.
    fn learn(&self, jobs: &[&Job], threads: usize) -> Result<BTreeMap<(Task, u64), TaskSetup>> {
        let keys: Vec<(Task, u64)> = jobs
            .iter()
            .map(|j| (j.task, j.seed))
            .collect::<BTreeSet<_>>()
            .into_iter()
            .collect();
        let setups = parallel_map(&keys, threads, &crate::parallel::Silent, |&(task, seed)| {
            task_setup(
                &self.spec.robot,
                task,
                seed,
                self.spec.demonstrations,
                None,
                self.spec.rate,
            )
        })?;
        Ok(keys.into_iter().zip(setups).collect())
    }
}

/// `task` learned from `demonstrations` synthetic demonstrations of `seed`, or from the skill file
/// `model`, placed on `robot` and run at `rate` Hz.
pub fn task_setup(
    robot: &RobotSpec,
    task: Task,
    seed: u64,
    demonstrations: usize,
    model: Option<&Path>,
    rate: f64,
) -> Result<TaskSetup> {
    let setup = match model {
        None => TaskSetup::synthetic_for(robot, task, demonstrations, seed).map_err(|e| {
            StudyError::from(e).in_run(format!("learning the {} task (seed {seed})", task.name()))
        })?,
        Some(path) => {
            let skill = SkillModel::load(path).map_err(|e| {
                StudyError::Spec(format!("loading the skill {}: {e}", path.display()))
            })?;
            TaskSetup::from_skill_for(robot, task, Arc::new(skill)).map_err(|e| {
                StudyError::from(e).in_run(format!("placing the skill {}", path.display()))
            })?
        }
    };
    Ok(setup.with_rate(rate)?)
}

/// Where a study's time went outside its runs' own profiles.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct StudyProfile {
    /// Learning the tasks and building each controller once \[s\] (wall).
    pub learn_s: f64,
    /// Building the scenes \[s\] (wall).
    pub scenes_s: f64,
    /// The undisturbed references run (one per task, controller and seed), the sum of their wall times
    /// \[s\] and of their profiles.
    pub references: usize,
    pub references_wall_s: f64,
    pub references_profile: tact_sim::run::RunProfile,
    /// The study's runs (one per record), section by section, summed.
    pub runs_profile: tact_sim::run::RunProfile,
    /// The whole study \[s\] (wall).
    pub wall_s: f64,
}

/// What [`Lab::execute`] measured besides the records: the references (how many, their wall time's sum,
/// their profile) and the records' runs' profile.
struct RunCosts {
    references: usize,
    references_wall_s: f64,
    references_profile: tact_sim::run::RunProfile,
    runs: tact_sim::run::RunProfile,
}

/// What the runs share: the set-ups, the scenes and the run settings per seed.
struct Lab<'a, F: Fn(u64) -> RunSettings + Sync> {
    setups: &'a BTreeMap<(Task, u64), TaskSetup>,
    scenes: &'a BTreeMap<Task, Scene>,
    /// The study's motion-capture latency \[s\] (a scenario's own replaces it in its runs).
    latency: f64,
    settings: F,
}

/// The reference a job's scenario is placed on: one per task, controller and seed.
type RefKey = (Task, String, u64);

fn ref_key(job: &Job) -> RefKey {
    (job.task, job.controller.label().to_string(), job.seed)
}

impl<F: Fn(u64) -> RunSettings + Sync> Lab<'_, F> {
    fn setup(&self, job: &Job) -> Result<&TaskSetup> {
        self.setups
            .get(&(job.task, job.seed))
            .ok_or_else(|| StudyError::Spec(format!("no set-up for {}", job.describe())))
    }

    fn scene(&self, job: &Job) -> Result<&Scene> {
        self.scenes
            .get(&job.task)
            .ok_or_else(|| StudyError::Spec(format!("no scene for {}", job.describe())))
    }

    /// The set-up of `job`'s runs, its controllers configured for the latency the run simulates: the
    /// scenario's own (`tracking.latency`, a variation's draw), else the study's.
    fn configured(
        &self,
        job: &Job,
        latency: Option<f64>,
    ) -> Result<std::borrow::Cow<'_, TaskSetup>> {
        let setup = self.setup(job)?;
        let latency = latency.unwrap_or(self.latency);
        Ok(if setup.latency == latency {
            std::borrow::Cow::Borrowed(setup)
        } else {
            std::borrow::Cow::Owned(setup.clone().with_latency(latency))
        })
    }

    fn reference(&self, job: &Job) -> Result<Reference> {
        let setup = &*self.configured(job, None)?;
        let mut controller = job.controller.build(setup)?;
        Reference::run(
            self.scene(job)?,
            setup,
            controller.as_mut(),
            &(self.settings)(job.seed),
        )
        .map_err(|e| e.in_run(job.describe()))
    }

    fn disturbed(&self, job: &Job, reference: &Reference) -> Result<Timed> {
        let disturbance = job.disturbance();
        let setup = &*self.configured(job, disturbance.spec.tracking.latency)?;
        let mut controller = job.controller.build(setup)?;
        reference
            .disturbed(
                self.scene(job)?,
                setup,
                controller.as_mut(),
                &disturbance,
                &(self.settings)(job.seed),
            )
            .map_err(|e| e.in_run(job.describe()))
    }

    /// The records of `jobs`, and the references run (how many, their wall time's sum and profile) and the
    /// profile of the records' runs (a reference that is a job's run counted again).
    fn execute(
        &self,
        jobs: &[&Job],
        threads: usize,
        progress: &dyn Progress,
    ) -> Result<(Vec<RunRecord>, RunCosts)> {
        let mut seen = BTreeSet::new();
        let ref_jobs: Vec<&Job> = jobs
            .iter()
            .copied()
            .filter(|j| seen.insert(ref_key(j)))
            .collect();
        let disturbed: Vec<&Job> = jobs
            .iter()
            .copied()
            .filter(|j| !j.is_undisturbed())
            .collect();
        progress.add((ref_jobs.len() + disturbed.len()) as u64);
        let references = parallel_map(&ref_jobs, threads, progress, |job| self.reference(job))?;
        let mut reference_profile = tact_sim::run::RunProfile::default();
        for r in &references {
            reference_profile.add(&r.0.run.profile);
        }
        let reference_cost = (
            references.len(),
            references.iter().map(|r| r.0.wall_s).sum::<f64>(),
            reference_profile,
        );
        let references: BTreeMap<RefKey, Reference> = ref_jobs
            .iter()
            .map(|j| ref_key(j))
            .zip(references)
            .collect();
        let results = parallel_map(&disturbed, threads, progress, |job| {
            let reference = references
                .get(&ref_key(job))
                .ok_or_else(|| StudyError::Spec(format!("no reference for {}", job.describe())))?;
            let initial = match job.variation {
                Some(_) => Some(initial_head_distance(
                    self.setup(job)?,
                    &reference.plan(self.setup(job)?, &job.disturbance()),
                )),
                None => None,
            };
            Ok::<_, StudyError>((self.disturbed(job, reference)?, initial))
        })?;
        progress.finish();
        let mut by_index: BTreeMap<usize, (Timed, Option<f64>)> =
            disturbed.iter().map(|j| j.index).zip(results).collect();
        jobs.iter()
            .map(|job| {
                let dt = self.setup(job)?.scene.timestep;
                let (run, initial) = match by_index.remove(&job.index) {
                    Some(r) => r,
                    None => references
                        .get(&ref_key(job))
                        .map(|r| (r.0.clone(), None))
                        .ok_or_else(|| {
                            StudyError::Spec(format!("no reference for {}", job.describe()))
                        })?,
                };
                let mut record = RunRecord::new(job, &run.run.metrics, run.wall_s, dt);
                record.initial_head_distance_m = initial;
                Ok((record, run.run.profile))
            })
            .collect::<Result<Vec<_>>>()
            .map(|rows| {
                let mut runs = tact_sim::run::RunProfile::default();
                for (_, p) in &rows {
                    runs.add(p);
                }
                let records = rows.into_iter().map(|(r, _)| r).collect();
                let costs = RunCosts {
                    references: reference_cost.0,
                    references_wall_s: reference_cost.1,
                    references_profile: reference_cost.2,
                    runs,
                };
                (records, costs)
            })
    }
}

/// The true head's distance to the bare geometry at t = 0 under `plan`, the robot at `setup`'s start
/// configuration \[m\] (+∞ when there is no head or no geometry).
pub fn initial_head_distance(setup: &TaskSetup, plan: &tact_sim::scenario::ScenarioPlan) -> f64 {
    let mut data = tact_robot::RobotData::new(&setup.robot);
    tact_robot::kinematics::forward_kinematics(&setup.robot, &mut data, &setup.q_start);
    let head = nalgebra::Point3::from(plan.head_pose(0.0).position);
    tact_robot::collision::closest_point(&setup.robot, &mut data, &head, 0.0)
        .map_or(f64::INFINITY, |c| c.distance)
}

/// What `study.json` says of the robot; the digest of a URDF that cannot be read is `unreadable`.
fn robot_record(robot: &RobotSpec) -> crate::folder::RobotRecord {
    crate::folder::RobotRecord {
        urdf: robot.urdf.file().display().to_string(),
        urdf_fnv1a64: robot.urdf.text().map_or_else(
            |_| "unreadable".into(),
            |t| crate::folder::fnv1a64(t.as_bytes()),
        ),
        tool_link: robot.tool_link.clone(),
        armature: robot.armature.clone(),
        joint_damping: robot.joint_damping.clone(),
        joint_friction: robot.joint_friction.clone(),
    }
}
