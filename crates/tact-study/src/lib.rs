//! Comparison studies of tact's controllers in MuJoCo (docs/method.md §6).
//!
//! | module | concept |
//! | --- | --- |
//! | [`campaign`] | the randomised safety campaign: its study, counts, table and figures |
//! | [`scenarios`] | the scenario presets by name, a preset's values overridden |
//! | [`controllers`] | the controllers compared: tact's modes by name, or a user's own [`tact_control::Controller`] |
//! | [`paired`] | the undisturbed reference, then the scenario on its path: [`run_paired`] |
//! | [`study`] | the cross product of tasks, controllers, scenarios and seeds, run in parallel, sharded |
//! | [`record`] | one row per run: `runs.csv`, `runs.json` |
//! | [`summary`] | the comparison over seeds: `summary.csv`, `summary.md` |
//! | [`plots`] | one figure per metric, SVG and PNG |
//! | [`randomize`] | randomised studies: variations of `walk-through`, `intrude` and the families drawn from the seed |
//! | [`families`] | the campaign's families: heads that start outside d_min + margin and come in |
//! | [`profile`] | where a campaign's time goes |
//! | [`folder`] | a study's folder, and the merge of its shards |
//! | [`report`] | one run's `metrics.json` and `log.csv` |
//! | [`parallel`] | work over threads, progress reporting |
//!
//! A small study from Rust, with a controller of one's own next to mode (a): a wrapper that scales mode
//! (a)'s torques by a gain (1 here, so that the two runs must agree to the bit).
//!
//! ```
//! use tact_control::{Controller, CycleInput, Instrumented, InstrumentedController};
//! use tact_sim::controllers::{ControllerKind, ControllerOptions, build_controller};
//! use tact_study::{NamedScenario, Silent, Study, StudyController, StudySpec};
//!
//! /// Mode (a) with its torques scaled by a gain: a user's own controller. It implements the minimal
//! /// contract (step, reset) and lends the study mode (a)'s report (phase, risk, distance).
//! struct Scaled {
//!     inner: Box<dyn InstrumentedController + Send>,
//!     gain: f64,
//! }
//!
//! impl Controller for Scaled {
//!     fn step(&mut self, input: &CycleInput<'_>, torques: &mut [f64]) {
//!         self.inner.step(input, torques);
//!         torques.iter_mut().for_each(|t| *t *= self.gain);
//!     }
//!     fn reset(&mut self) { self.inner.reset() }
//!     fn instrumented(&self) -> Option<&dyn Instrumented> { Some(&*self.inner) }
//! }
//!
//! let robot = tact_sim::RobotSpec::wam();
//! let mine = StudyController::custom("scaled-superposition", |setup| {
//!     let inner = build_controller(ControllerKind::Superposition, setup, &ControllerOptions::default())?;
//!     Ok(Box::new(Scaled { inner, gain: 1.0 }))
//! });
//! let builtin = StudyController::builtin(ControllerKind::Superposition, ControllerOptions::default());
//! let mut spec = StudySpec::new(robot, vec![builtin, mine], vec![NamedScenario::preset("late-inattentive")?]);
//! spec.tasks = vec![tact_skill::Task::Tray];
//! let records = Study::new(spec)?.run(None, 2, &Silent)?;
//! assert_eq!(records.len(), 2);
//! // A gain of 1 is mode (a) itself: the same run, to the last bit.
//! assert_eq!(records[0].max_deviation_m, records[1].max_deviation_m);
//! assert!(records.iter().all(|r| r.completed));
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
pub mod campaign;
pub mod controllers;
pub mod error;
pub mod families;
pub mod folder;
pub mod paired;
pub mod parallel;
pub mod plots;
pub mod profile;
pub mod randomize;
pub mod record;
pub mod report;
pub mod scenarios;
pub mod sensitivity;
pub mod study;
pub mod summary;
pub mod tradeoff;

pub use controllers::{BoxedController, StudyController};
pub use error::{BuildError, Result, StudyError};
pub use paired::{Disturbance, Paired, Reference, Timed, run_on_path, run_paired};
pub use parallel::{Progress, Silent, TerminalBar, parallel_map};
pub use randomize::{FAMILIES, RANGES, Variation, Varied};
pub use record::RunRecord;
pub use scenarios::{NamedScenario, ScenarioOverrides};
pub use study::{Job, Shard, Study, StudyProfile, StudySpec};
pub use summary::Summary;
