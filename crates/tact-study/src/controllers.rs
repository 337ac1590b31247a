//! The controllers a study compares: tact's own modes by name, or any [`Controller`] of the user's, each
//! under a label that names its runs.
use std::fmt;
use std::sync::Arc;

use tact_control::Controller;
use tact_sim::controllers::{ControllerKind, ControllerOptions, ParamTable, build_controller_with};
use tact_sim::run::TaskSetup;

use crate::error::{BuildError, Result, StudyError};

/// A boxed controller that a study can run on its worker threads.
pub type BoxedController = Box<dyn Controller + Send>;

type Factory = dyn Fn(&TaskSetup) -> Result<BoxedController, BuildError> + Send + Sync;

/// A controller of a study: a label and how to build it for a task. A study builds a fresh controller
/// for every run.
#[derive(Clone)]
pub struct StudyController {
    label: String,
    /// The built-in mode it is, if it is one (for the records).
    builtin: Option<(ControllerKind, ControllerOptions)>,
    /// A built-in's parameter tree beyond its options (`tact simulate --params`, `--param`).
    tree: ParamTable,
    factory: Arc<Factory>,
}

impl fmt::Debug for StudyController {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("StudyController")
            .field("label", &self.label)
            .field("builtin", &self.builtin)
            .finish_non_exhaustive()
    }
}

impl PartialEq for StudyController {
    /// Two controllers are the same when their labels are: the label identifies a study's runs.
    fn eq(&self, other: &Self) -> bool {
        self.label == other.label
    }
}

/// A built-in mode's label: its name, `+barrier` when the barrier is on.
pub fn label(kind: ControllerKind, barrier: bool) -> String {
    if barrier {
        format!("{}+barrier", kind.name())
    } else {
        kind.name().to_string()
    }
}

impl StudyController {
    /// One of tact's modes with `options` (the barrier applies to mode (b) only and is ignored by mode
    /// (a), whose label then has no `+barrier`).
    pub fn builtin(kind: ControllerKind, options: ControllerOptions) -> Self {
        Self::builtin_with(kind, options, ParamTable::new())
    }

    /// One of tact's modes with `options` and the parameter tree `tree` laid over its parameters
    /// ([`tact_sim::controllers::build_controller_with`]; recorded in `study.json`).
    pub fn builtin_with(
        kind: ControllerKind,
        options: ControllerOptions,
        tree: ParamTable,
    ) -> Self {
        let options = ControllerOptions {
            barrier: options.barrier && kind.is_qp(),
            ..options
        };
        let params = tree.clone();
        Self {
            label: label(kind, options.barrier),
            builtin: Some((kind, options)),
            tree,
            factory: Arc::new(move |setup: &TaskSetup| {
                build_controller_with(kind, setup, &options, &params)
                    .map(|c| c as BoxedController)
                    .map_err(BuildError::from)
            }),
        }
    }

    /// A controller of the user's own, under `label`, built for each run by `build`.
    pub fn custom(
        label: impl Into<String>,
        build: impl Fn(&TaskSetup) -> Result<BoxedController, BuildError> + Send + Sync + 'static,
    ) -> Self {
        Self {
            label: label.into(),
            builtin: None,
            tree: ParamTable::new(),
            factory: Arc::new(build),
        }
    }

    /// This controller under another label (a built-in at one of several settings, such as
    /// `impedance@250`).
    pub fn with_label(mut self, label: impl Into<String>) -> Self {
        self.label = label.into();
        self
    }

    /// The label of its runs.
    pub fn label(&self) -> &str {
        &self.label
    }

    /// The built-in mode and its options, if it is one of tact's.
    pub fn builtin_kind(&self) -> Option<(ControllerKind, ControllerOptions)> {
        self.builtin
    }

    /// Its parameters for `study.json`: a built-in's kind and options, `null` for a user's own.
    pub fn params(&self) -> serde_json::Value {
        match self.builtin {
            Some((kind, options)) => {
                let mut v = tact_sim::controllers::describe(kind, &options);
                if !self.tree.is_empty() {
                    v["params"] = serde_json::Value::Object(self.tree.clone());
                }
                v
            }
            None => serde_json::Value::Null,
        }
    }

    /// A fresh controller for `setup`.
    pub fn build(&self, setup: &TaskSetup) -> Result<BoxedController> {
        (self.factory)(setup).map_err(|source| StudyError::Controller {
            controller: self.label.clone(),
            source,
        })
    }
}
