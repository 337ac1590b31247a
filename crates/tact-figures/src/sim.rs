//! The closed-loop runs behind Figs. 3 to 5 and the new figure, set up exactly as `tests/claims.rs` sets
//! up its runs: both tasks learned from `tact_skill::synthetic::generate(task, 7, 1)` with the paper's
//! number of states, the controllers of `tact_sim::controllers` with their defaults, each scenario placed on
//! the undisturbed path of the same task and controller, `RunSettings::default()` (motion capture at 30 Hz
//! with its default latency and jitter, seed 0).
use std::sync::Arc;

use nalgebra::Vector3;
use rand::SeedableRng;
use rand::rngs::StdRng;
use tact_robot::RobotModel;
use tact_sim::controllers::{ControllerKind, ControllerOptions, build_controller};
use tact_sim::run::{RunResult, RunSettings, TaskSetup};
use tact_sim::scenario::Scenario;
use tact_skill::{ModelParts, SkillModel, Task};
use tact_study::{Disturbance, Silent, parallel_map, run_on_path};

use crate::{FigureError, Result, Settings};

/// The seed of the synthetic demonstrations (as in `tests/claims.rs`).
pub const DEMO_SEED: u64 = 1;
/// The seed of the attractor draws of the stochastic reproductions (as in `tests/claims.rs`, claim 1).
pub const ATTRACTOR_SEED: u64 = 3;
/// Stochastic reproductions per task (as in `tests/claims.rs`, claim 1).
pub const STOCHASTIC_RUNS: usize = 6;
/// In quick mode.
pub const QUICK_STOCHASTIC_RUNS: usize = 2;
/// In quick mode every run stops at this fraction of the movement's nominal duration.
pub const QUICK_FRACTION: f64 = 0.3;

/// The robot, both tasks learned, and how to run.
pub struct Lab {
    pub robot: Arc<RobotModel>,
    pub tray: TaskSetup,
    pub ironing: TaskSetup,
    pub run_settings: RunSettings,
    pub settings: Settings,
}

fn compute_err(figure: &'static str) -> impl Fn(String) -> FigureError {
    move |message| FigureError::Compute { figure, message }
}

impl Lab {
    /// Loads the WAM and learns both tasks.
    pub fn new(settings: &Settings) -> Result<Self> {
        let err = compute_err("set-up");
        let robot = Arc::new(tact_robot::wam::model().map_err(|e| err(e.to_string()))?);
        let setup = |task| {
            TaskSetup::synthetic(Arc::clone(&robot), task, 7, DEMO_SEED)
                .map_err(|e| err(e.to_string()))
        };
        let (tray, ironing) = (setup(Task::Tray)?, setup(Task::Ironing)?);
        let mut run_settings = RunSettings::default();
        if settings.quick {
            run_settings.max_time_factor = QUICK_FRACTION;
            run_settings.settle_time = 0.0;
        }
        Ok(Self {
            robot,
            tray,
            ironing,
            run_settings,
            settings: *settings,
        })
    }

    /// The set-up of `task`.
    pub fn setup(&self, task: Task) -> &TaskSetup {
        match task {
            Task::Tray => &self.tray,
            Task::Ironing => &self.ironing,
        }
    }

    /// The number of stochastic reproductions to run.
    pub fn stochastic_runs(&self) -> usize {
        if self.settings.quick {
            QUICK_STOCHASTIC_RUNS
        } else {
            STOCHASTIC_RUNS
        }
    }

    /// Runs every job on the lab's threads; the results in job order.
    pub fn run_all(&self, jobs: &[Job<'_>]) -> Result<Vec<RunResult>> {
        parallel_map(jobs, self.settings.threads, &Silent, |job| {
            job.run(&self.run_settings)
        })
    }
}

/// A closed-loop run to make.
#[derive(Clone)]
pub struct Job<'a> {
    pub setup: TaskSetup,
    pub kind: ControllerKind,
    pub options: ControllerOptions,
    pub scenario: Scenario,
    /// The undisturbed run of the same task and controller, on whose path the scenario is placed and
    /// from which the deviation is measured (`None` for the undisturbed run itself).
    pub reference: Option<&'a RunResult>,
    /// A push on the tool (world force \[N\], from and to \[s\]) replacing the scenario's.
    pub push: Option<(Vector3<f64>, f64, f64)>,
}

impl<'a> Job<'a> {
    /// A run of `scenario` under `kind` with default options.
    pub fn new(
        setup: &TaskSetup,
        kind: ControllerKind,
        scenario: Scenario,
        reference: Option<&'a RunResult>,
    ) -> Self {
        Self {
            setup: setup.clone(),
            kind,
            options: ControllerOptions::default(),
            scenario,
            reference,
            push: None,
        }
    }

    /// With the distance barrier of mode (b).
    pub fn with_barrier(mut self, barrier: bool) -> Self {
        self.options.barrier = barrier;
        self
    }

    /// Runs it: the undisturbed reference when it has none, else the scenario on its reference's path,
    /// both through tact-study (as `tests/claims.rs` runs them).
    pub fn run(&self, settings: &RunSettings) -> Result<RunResult> {
        let options = self.options;
        let mut controller = build_controller(self.kind, &self.setup, &options)
            .map_err(tact_study::StudyError::from)?;
        let scene = self
            .setup
            .build_scene()
            .map_err(tact_study::StudyError::from)?;
        let path = self
            .reference
            .map(RunResult::as_reference)
            .unwrap_or_default();
        let disturbance = Disturbance::from(self.scenario).with_push(self.push);
        let timed = run_on_path(
            &scene,
            &self.setup,
            controller.as_mut(),
            path,
            &disturbance,
            settings,
        )?;
        Ok(timed.run)
    }
}

/// `model` with its attractors replaced by `mu` (as `with_attractors` of `tests/claims.rs`).
pub fn with_attractors(model: &SkillModel, mu: Vec<f64>) -> Result<SkillModel> {
    let mut parts = ModelParts::new(
        model.dim(),
        mu,
        model.sigma().to_vec(),
        model.stiffness().to_vec(),
        model.mean_samples(),
        model.dt(),
    );
    parts.orientation = model.orientations().map(<[_]>::to_vec);
    parts.params = *model.params();
    parts.mean_start = model.mean_start().to_vec();
    SkillModel::from_parts(parts).map_err(|e| FigureError::Compute {
        figure: "stochastic reproductions",
        message: e.to_string(),
    })
}

/// `count` set-ups of `base` whose attractors are drawn from N(μ_i, Σ_i), in order from one RNG seeded
/// with [`ATTRACTOR_SEED`] (claim 1's draws).
pub fn stochastic_setups(base: &TaskSetup, count: usize) -> Result<Vec<TaskSetup>> {
    let mut rng = StdRng::seed_from_u64(ATTRACTOR_SEED);
    (0..count)
        .map(|_| {
            let mu = base
                .skill
                .sample_attractors(&mut rng)
                .map_err(|e| FigureError::Compute {
                    figure: "stochastic reproductions",
                    message: e.to_string(),
                })?;
            Ok(TaskSetup {
                skill: Arc::new(with_attractors(&base.skill, mu)?),
                ..base.clone()
            })
        })
        .collect()
}

/// Sim times of a run's log \[s\].
pub fn times(r: &RunResult) -> Vec<f64> {
    r.log.iter().map(|l| l.t).collect()
}
