//! What one run writes (`tact simulate`): `metrics.json`, the run and what it was, and `log.csv`, one
//! row per control cycle.
use std::fs;
use std::io::{BufWriter, Write};
use std::path::Path;

use serde::Serialize;
use tact_sim::metrics::Metrics;
use tact_sim::run::RunResult;
use tact_sim::scenario::{Scenario, ScenarioFile};

use crate::error::{Result, StudyError};
use crate::paired::Timed;
use crate::scenarios::{parameters, spec_parameters};

/// `metrics.json`.
#[derive(Debug, Clone, Serialize)]
pub struct RunReport<'a> {
    /// The robot's URDF.
    pub robot: String,
    /// Its degrees of freedom.
    pub dofs: usize,
    pub task: &'static str,
    pub controller: &'a str,
    pub barrier: bool,
    /// The name the scenario was given (e.g. `push-vertical`).
    pub scenario: &'a str,
    /// Its kind (`push`).
    pub scenario_kind: &'static str,
    pub parameters: serde_json::Value,
    pub seed: u64,
    /// The skill file, or `null` for synthetic demonstrations of `seed`.
    pub model: Option<String>,
    pub latency_s: f64,
    /// The control rate \[Hz\]: the controller's period and MuJoCo's step are 1/rate.
    pub rate_hz: f64,
    pub nominal_duration_s: f64,
    pub simulated_s: f64,
    pub wall_s: f64,
    pub real_time_factor: f64,
    pub mode_fields: &'a [&'static str],
    #[serde(flatten)]
    pub metrics: &'a Metrics,
}

/// What a run was, for its report.
#[derive(Debug, Clone, Copy)]
pub struct RunDescription<'a> {
    pub robot: &'a Path,
    pub dofs: usize,
    pub task: &'static str,
    pub controller: &'a str,
    pub barrier: bool,
    pub scenario_label: &'a str,
    pub scenario: Scenario,
    /// The scenario file it was read from, if it was: the report shows the file's description.
    pub file: Option<&'a ScenarioFile>,
    pub seed: u64,
    pub model: Option<&'a Path>,
    pub latency_s: f64,
    pub rate_hz: f64,
    pub nominal_duration_s: f64,
}

impl<'a> RunReport<'a> {
    /// The report of `run`, described by `what`.
    pub fn new(what: &RunDescription<'a>, run: &'a Timed) -> Self {
        let simulated = run.run.metrics.steps as f64 / what.rate_hz;
        RunReport {
            robot: what.robot.display().to_string(),
            dofs: what.dofs,
            task: what.task,
            controller: what.controller,
            barrier: what.barrier,
            scenario: what.scenario_label,
            scenario_kind: match what.file {
                Some(_) => "file",
                None => what.scenario.name(),
            },
            parameters: match what.file {
                Some(f) => spec_parameters(&f.spec),
                None => parameters(&what.scenario),
            },
            seed: what.seed,
            model: what.model.map(|p| p.display().to_string()),
            latency_s: what.latency_s,
            rate_hz: what.rate_hz,
            nominal_duration_s: what.nominal_duration_s,
            simulated_s: simulated,
            wall_s: run.wall_s,
            real_time_factor: simulated / run.wall_s.max(1e-9),
            mode_fields: &run.run.mode_fields,
            metrics: &run.run.metrics,
        }
    }

    /// Writes it as JSON.
    pub fn write(&self, path: &Path) -> Result<()> {
        let text = serde_json::to_string_pretty(self).map_err(StudyError::json(path))?;
        fs::write(path, text + "\n").map_err(StudyError::io(path))
    }
}

/// Writes the per-cycle log of `result`: time, phase, r, α, d, the tool, x_O, the head, the torques
/// τ1..τn, the cycle's outcome and the mode's own fields ([`RunResult::log_columns`]).
pub fn write_log(path: &Path, result: &RunResult) -> Result<()> {
    let file = fs::File::create(path).map_err(StudyError::io(path))?;
    let mut w = BufWriter::new(file);
    let io = StudyError::io(path);
    let mut rows = || -> std::io::Result<()> {
        writeln!(w, "{}", result.log_columns().join(","))?;
        for row in &result.log {
            for (k, v) in row.values().enumerate() {
                if k > 0 {
                    w.write_all(b",")?;
                }
                write!(w, "{v}")?;
            }
            w.write_all(b"\n")?;
        }
        w.flush()
    };
    rows().map_err(io)
}
