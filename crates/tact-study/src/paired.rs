//! The run every comparison is made of: the undisturbed reference of a task, controller and seed, then
//! the scenario placed on the reference's path (docs/method.md §6). The head is placed beside that path
//! and the deviation is measured from it, so a scenario means the same for every controller.
use std::time::Instant;

use nalgebra::Vector3;
use tact_control::Controller;
use tact_sim::run::{ReferencePath, RunResult, RunSettings, TaskSetup, run_in_scene};
use tact_sim::scenario::{Scenario, ScenarioPlan, ScenarioSpec};
use tact_sim::scene::Scene;

use crate::error::Result;

/// A scenario's description, and optionally a push of the caller's own replacing the description's:
/// the force (world frame) \[N\] from and to the given sim times \[s\].
#[derive(Debug, Clone, PartialEq)]
pub struct Disturbance {
    pub spec: ScenarioSpec,
    pub push: Option<(Vector3<f64>, f64, f64)>,
}

impl From<Scenario> for Disturbance {
    fn from(scenario: Scenario) -> Self {
        Self::from(scenario.spec())
    }
}

impl From<ScenarioSpec> for Disturbance {
    fn from(spec: ScenarioSpec) -> Self {
        Self { spec, push: None }
    }
}

impl Disturbance {
    /// No scenario, only a push of `force` from `from` to `to` \[s\].
    pub fn push(force: Vector3<f64>, from: f64, to: f64) -> Self {
        Self {
            spec: ScenarioSpec::default(),
            push: Some((force, from, to)),
        }
    }

    /// This one with `push` replacing the description's pushes, if given.
    pub fn with_push(mut self, push: Option<(Vector3<f64>, f64, f64)>) -> Self {
        self.push = push;
        self
    }

    /// Whether it disturbs the run at all.
    pub fn is_none(&self) -> bool {
        self.spec == ScenarioSpec::default() && self.push.is_none()
    }

    /// What it is, for messages: the preset's name, or the description's kind.
    pub fn name(&self) -> String {
        Scenario::from_spec(&self.spec).map_or_else(|| self.spec.kind(), |s| s.name().to_string())
    }
}

/// A run and its wall-clock time.
#[derive(Debug, Clone)]
pub struct Timed {
    pub run: RunResult,
    /// Wall-clock time of the run \[s\].
    pub wall_s: f64,
}

/// The undisturbed run of a task under a controller: the path every scenario of that pair is placed on.
#[derive(Debug, Clone)]
pub struct Reference(pub Timed);

fn timed(f: impl FnOnce() -> Result<RunResult>) -> Result<Timed> {
    let started = Instant::now();
    let run = f()?;
    Ok(Timed {
        run,
        wall_s: started.elapsed().as_secs_f64(),
    })
}

impl Reference {
    /// Runs `controller` on `setup` with nobody near ([`run_on_path`] on no path).
    pub fn run(
        scene: &Scene,
        setup: &TaskSetup,
        controller: &mut dyn Controller,
        settings: &RunSettings,
    ) -> Result<Self> {
        let none = Disturbance::from(Scenario::None);
        run_on_path(
            scene,
            setup,
            controller,
            ReferencePath::default(),
            &none,
            settings,
        )
        .map(Self)
    }

    /// The reference's run.
    pub fn result(&self) -> &RunResult {
        &self.0.run
    }

    /// The reference's tool path.
    pub fn path(&self) -> &[Vector3<f64>] {
        &self.0.run.tool_path
    }

    /// `disturbance` made concrete on this reference's path.
    pub fn plan(&self, setup: &TaskSetup, disturbance: &Disturbance) -> ScenarioPlan {
        plan_on_path(setup, self.path(), disturbance)
    }

    /// Runs `disturbance` on this reference's path ([`run_on_path`]).
    pub fn disturbed(
        &self,
        scene: &Scene,
        setup: &TaskSetup,
        controller: &mut dyn Controller,
        disturbance: &Disturbance,
        settings: &RunSettings,
    ) -> Result<Timed> {
        run_on_path(
            scene,
            setup,
            controller,
            self.0.run.as_reference(),
            disturbance,
            settings,
        )
    }
}

/// `disturbance` made concrete on `path`, the undisturbed tool path of `setup` (one point per control
/// period).
pub fn plan_on_path(
    setup: &TaskSetup,
    path: &[Vector3<f64>],
    disturbance: &Disturbance,
) -> ScenarioPlan {
    let mut plan = ScenarioPlan::from_spec(
        &disturbance.spec,
        setup.duration(),
        path,
        setup.scene.timestep,
    );
    if let Some(push) = disturbance.push {
        plan.pushes = vec![push];
    }
    plan
}

/// Runs `disturbance` placed on `reference`, the undisturbed run of the same task and controller
/// ([`RunResult::as_reference`]), and measures the deviation and the task quality against it (an empty
/// reference: no deviation measured, nobody placed). `controller` is reset first, so it may be the one
/// that ran the reference.
pub fn run_on_path(
    scene: &Scene,
    setup: &TaskSetup,
    controller: &mut dyn Controller,
    reference: ReferencePath<'_>,
    disturbance: &Disturbance,
    settings: &RunSettings,
) -> Result<Timed> {
    let plan = plan_on_path(setup, reference.points, disturbance);
    timed(|| {
        Ok(run_in_scene(
            scene, setup, controller, &plan, reference, settings,
        )?)
    })
    .map_err(|e| {
        e.in_run(if disturbance.is_none() {
            "the undisturbed run".to_string()
        } else {
            format!("the {} run", disturbance.name())
        })
    })
}

/// A reference and its disturbed run (`None` when the disturbance is none: the reference is the run).
#[derive(Debug, Clone)]
pub struct Paired {
    pub reference: Reference,
    pub disturbed: Option<Timed>,
}

impl Paired {
    /// The run the disturbance asked for: the disturbed one, or the reference itself.
    pub fn run(&self) -> &Timed {
        self.disturbed.as_ref().unwrap_or(&self.reference.0)
    }
}

/// The undisturbed reference of `setup` under `controller`, then `disturbance` on its path: the one
/// place this is done, for `tact simulate`, studies, figures, claims and benchmarks.
pub fn run_paired(
    scene: &Scene,
    setup: &TaskSetup,
    controller: &mut dyn Controller,
    disturbance: &Disturbance,
    settings: &RunSettings,
) -> Result<Paired> {
    let reference = Reference::run(scene, setup, controller, settings)?;
    let disturbed = if disturbance.is_none() {
        None
    } else {
        Some(reference.disturbed(scene, setup, controller, disturbance, settings)?)
    };
    Ok(Paired {
        reference,
        disturbed,
    })
}
