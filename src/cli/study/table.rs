//! The tables of a study: one row per run (`runs.csv`, `runs.json`), and the comparison aggregated over
//! seeds (`summary.csv`, `summary.md`).
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;

use anyhow::{Context, bail};
use serde::{Deserialize, Serialize};
use tact::sim::metrics::Metrics;
use tact::sim::scenario::{Gaze, PushDirection, Scenario};

use super::engine::Job;

/// One run of a study, flat (a CSV row).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct RunRecord {
    /// Position in the study's job order.
    pub job: usize,
    pub task: String,
    pub controller: String,
    pub scenario: String,
    pub seed: u64,
    // The scenario's parameters (empty where they do not apply).
    pub head_at: Option<f64>,
    pub head_offset_m: Option<f64>,
    pub gaze: Option<String>,
    pub push_force_n: Option<f64>,
    pub push_dir: Option<String>,
    pub dropout_start: Option<f64>,
    pub dropout_duration: Option<f64>,
    // The metrics.
    pub completed: bool,
    pub completion_time_s: Option<f64>,
    pub min_head_distance_m: f64,
    pub final_error_m: f64,
    pub max_deviation_m: f64,
    pub peak_torque_nm: f64,
    pub risk_integral_s: f64,
    pub min_phase_rate: f64,
    pub fallbacks: u64,
    pub saturated_steps: u64,
    pub joint_limit_violation_rad: f64,
    pub cycle_us_p50: f64,
    pub cycle_us_p99: f64,
    pub cycle_us_max: f64,
    pub steps: usize,
    pub simulated_s: f64,
    /// Wall-clock time of the run \[s\].
    pub wall_s: f64,
}

fn gaze_name(g: Gaze) -> String {
    match g {
        Gaze::Toward => "toward",
        Gaze::Away => "away",
    }
    .into()
}

impl RunRecord {
    /// The record of `job`, which produced `metrics` in `wall_s` seconds with steps of `dt`.
    pub fn new(job: &Job, metrics: &Metrics, wall_s: f64, dt: f64) -> Self {
        let mut r = RunRecord {
            job: job.index,
            task: job.task.name().into(),
            controller: job.controller.label(),
            scenario: job.scenario.label.clone(),
            seed: job.seed,
            head_at: None,
            head_offset_m: None,
            gaze: None,
            push_force_n: None,
            push_dir: None,
            dropout_start: None,
            dropout_duration: None,
            completed: metrics.completion_time_s.is_some(),
            completion_time_s: metrics.completion_time_s,
            min_head_distance_m: metrics.min_head_distance_m,
            final_error_m: metrics.final_error_m,
            max_deviation_m: metrics.max_deviation_m,
            peak_torque_nm: metrics.peak_torque_nm,
            risk_integral_s: metrics.risk_integral_s,
            min_phase_rate: metrics.min_phase_rate,
            fallbacks: metrics.fallbacks,
            saturated_steps: metrics.saturated_steps,
            joint_limit_violation_rad: metrics.joint_limit_violation_rad,
            cycle_us_p50: metrics.cycle_us.p50,
            cycle_us_p99: metrics.cycle_us.p99,
            cycle_us_max: metrics.cycle_us.max,
            steps: metrics.steps,
            simulated_s: metrics.steps as f64 * dt,
            wall_s,
        };
        match job.scenario.scenario {
            Scenario::None => {}
            Scenario::Intrude {
                head_at,
                head_offset,
                gaze,
            } => {
                r.head_at = Some(head_at);
                r.head_offset_m = Some(head_offset);
                r.gaze = Some(gaze_name(gaze));
            }
            Scenario::WalkThrough { head_offset, gaze } => {
                r.head_offset_m = Some(head_offset);
                r.gaze = Some(gaze_name(gaze));
            }
            Scenario::Push { force, direction } => {
                r.push_force_n = Some(force);
                r.push_dir = Some(
                    match direction {
                        PushDirection::Parallel => "parallel",
                        PushDirection::Vertical => "vertical",
                    }
                    .into(),
                );
            }
            Scenario::TrackingDropout { start, duration } => {
                r.dropout_start = Some(start);
                r.dropout_duration = Some(duration);
            }
        }
        r
    }

    /// What identifies a run within a study.
    pub fn key(&self) -> (String, String, String, u64) {
        (
            self.task.clone(),
            self.controller.clone(),
            self.scenario.clone(),
            self.seed,
        )
    }
}

/// The column names of `runs.csv`, in order.
pub fn run_columns() -> Vec<String> {
    let mut w = csv::Writer::from_writer(Vec::new());
    let _ = w.serialize(RunRecord::default());
    let bytes = w.into_inner().unwrap_or_default();
    let text = String::from_utf8_lossy(&bytes);
    text.lines()
        .next()
        .unwrap_or("")
        .split(',')
        .map(String::from)
        .collect()
}

/// Writes `runs.csv`.
pub fn write_runs_csv(path: &Path, records: &[RunRecord]) -> anyhow::Result<()> {
    let mut w =
        csv::Writer::from_path(path).with_context(|| format!("creating {}", path.display()))?;
    if records.is_empty() {
        w.write_record(run_columns())?;
    }
    for r in records {
        w.serialize(r)?;
    }
    w.flush()
        .with_context(|| format!("writing {}", path.display()))?;
    Ok(())
}

/// Reads a `runs.csv`, refusing one whose columns are not this version's.
pub fn read_runs_csv(path: &Path) -> anyhow::Result<Vec<RunRecord>> {
    let mut r =
        csv::Reader::from_path(path).with_context(|| format!("opening {}", path.display()))?;
    let header: Vec<String> = r
        .headers()
        .with_context(|| format!("reading the header of {}", path.display()))?
        .iter()
        .map(String::from)
        .collect();
    let expected = run_columns();
    if header != expected {
        let missing: Vec<&str> = expected
            .iter()
            .filter(|c| !header.contains(c))
            .map(String::as_str)
            .collect();
        let extra: Vec<&str> = header
            .iter()
            .filter(|c| !expected.contains(c))
            .map(String::as_str)
            .collect();
        bail!(
            "{}: its columns do not match a study's runs.csv (missing: [{}]; unexpected: [{}]{})",
            path.display(),
            missing.join(", "),
            extra.join(", "),
            if missing.is_empty() && extra.is_empty() {
                "; the order differs"
            } else {
                ""
            }
        );
    }
    r.deserialize()
        .enumerate()
        .map(|(k, row)| row.with_context(|| format!("{}: row {}", path.display(), k + 2)))
        .collect()
}

/// A metric of the summary and its plot.
pub struct MetricDef {
    pub key: &'static str,
    pub label: &'static str,
    /// A short name for axes and table headers.
    pub short: &'static str,
    pub unit: &'static str,
    pub get: fn(&RunRecord) -> Option<f64>,
}

/// The metrics compared, in table order.
pub const METRICS: &[MetricDef] = &[
    MetricDef {
        key: "max_deviation_m",
        label: "max deviation from the undisturbed path",
        short: "max deviation",
        unit: "m",
        get: |r| Some(r.max_deviation_m),
    },
    MetricDef {
        key: "min_head_distance_m",
        label: "min head distance",
        short: "min head distance",
        unit: "m",
        get: |r| Some(r.min_head_distance_m),
    },
    MetricDef {
        key: "completion_time_s",
        label: "completion time",
        short: "completion time",
        unit: "s",
        get: |r| r.completion_time_s,
    },
    MetricDef {
        key: "final_error_m",
        label: "final error",
        short: "final error",
        unit: "m",
        get: |r| Some(r.final_error_m),
    },
    MetricDef {
        key: "min_phase_rate",
        label: "min phase rate α",
        short: "min α",
        unit: "1/s",
        get: |r| Some(r.min_phase_rate),
    },
    MetricDef {
        key: "risk_integral_s",
        label: "risk integral ∫r dt",
        short: "∫r dt",
        unit: "s",
        get: |r| Some(r.risk_integral_s),
    },
    MetricDef {
        key: "peak_torque_nm",
        label: "peak torque",
        short: "peak torque",
        unit: "N·m",
        get: |r| Some(r.peak_torque_nm),
    },
    MetricDef {
        key: "fallbacks",
        label: "fallbacks",
        short: "fallbacks",
        unit: "cycles",
        get: |r| Some(r.fallbacks as f64),
    },
    MetricDef {
        key: "saturated_steps",
        label: "saturated steps",
        short: "saturated steps",
        unit: "steps",
        get: |r| Some(r.saturated_steps as f64),
    },
    MetricDef {
        key: "joint_limit_violation_rad",
        label: "joint limit violation",
        short: "limit violation",
        unit: "rad",
        get: |r| Some(r.joint_limit_violation_rad),
    },
    MetricDef {
        key: "cycle_us_p50",
        label: "controller cycle time, median",
        short: "cycle p50",
        unit: "µs",
        get: |r| Some(r.cycle_us_p50),
    },
    MetricDef {
        key: "cycle_us_p99",
        label: "controller cycle time, 99th percentile",
        short: "cycle p99",
        unit: "µs",
        get: |r| Some(r.cycle_us_p99),
    },
    MetricDef {
        key: "cycle_us_max",
        label: "controller cycle time, max",
        short: "cycle max",
        unit: "µs",
        get: |r| Some(r.cycle_us_max),
    },
];

/// Mean and range of a metric over seeds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Stat {
    pub mean: f64,
    pub min: f64,
    pub max: f64,
    /// Runs that had a value (completion time: the runs that completed).
    pub n: usize,
}

/// One row of the summary: a task, controller and scenario over its seeds.
#[derive(Debug, Clone, PartialEq)]
pub struct SummaryRow {
    pub task: String,
    pub controller: String,
    pub scenario: String,
    pub runs: usize,
    pub completed: usize,
    /// One per [`METRICS`] entry; `None` when no run had a value.
    pub stats: Vec<Option<Stat>>,
}

/// The names in order of first appearance.
fn ordered<'a>(names: impl Iterator<Item = &'a str>) -> Vec<String> {
    let mut out: Vec<String> = Vec::new();
    for n in names {
        if !out.iter().any(|o| o == n) {
            out.push(n.to_string());
        }
    }
    out
}

/// The summary: what was run, and one row per task, scenario and controller.
#[derive(Debug, Clone, PartialEq)]
pub struct Summary {
    pub tasks: Vec<String>,
    pub controllers: Vec<String>,
    pub scenarios: Vec<String>,
    pub seeds: Vec<u64>,
    /// In task, scenario, controller order.
    pub rows: Vec<SummaryRow>,
}

impl Summary {
    /// Aggregates `records` (in job order) over seeds.
    pub fn new(records: &[RunRecord]) -> Self {
        let tasks = ordered(records.iter().map(|r| r.task.as_str()));
        let controllers = ordered(records.iter().map(|r| r.controller.as_str()));
        let scenarios = ordered(records.iter().map(|r| r.scenario.as_str()));
        let mut seeds: Vec<u64> = records.iter().map(|r| r.seed).collect();
        seeds.sort_unstable();
        seeds.dedup();
        let mut groups: BTreeMap<(usize, usize, usize), Vec<&RunRecord>> = BTreeMap::new();
        let pos = |list: &[String], v: &str| list.iter().position(|x| x == v).unwrap_or(0);
        for r in records {
            let key = (
                pos(&tasks, &r.task),
                pos(&scenarios, &r.scenario),
                pos(&controllers, &r.controller),
            );
            groups.entry(key).or_default().push(r);
        }
        let rows = groups
            .into_iter()
            .map(|((t, s, c), runs)| SummaryRow {
                task: tasks[t].clone(),
                controller: controllers[c].clone(),
                scenario: scenarios[s].clone(),
                runs: runs.len(),
                completed: runs.iter().filter(|r| r.completed).count(),
                stats: METRICS
                    .iter()
                    .map(|m| {
                        let values: Vec<f64> = runs.iter().filter_map(|r| (m.get)(r)).collect();
                        (!values.is_empty()).then(|| Stat {
                            mean: values.iter().sum::<f64>() / values.len() as f64,
                            min: values.iter().copied().fold(f64::INFINITY, f64::min),
                            max: values.iter().copied().fold(f64::NEG_INFINITY, f64::max),
                            n: values.len(),
                        })
                    })
                    .collect(),
            })
            .collect();
        Summary {
            tasks,
            controllers,
            scenarios,
            seeds,
            rows,
        }
    }

    /// The row of a task, controller and scenario.
    pub fn row(&self, task: &str, controller: &str, scenario: &str) -> Option<&SummaryRow> {
        self.rows
            .iter()
            .find(|r| r.task == task && r.controller == controller && r.scenario == scenario)
    }

    /// Writes `summary.csv`: per metric its mean, min and max over seeds.
    pub fn write_csv(&self, path: &Path) -> anyhow::Result<()> {
        let mut w =
            csv::Writer::from_path(path).with_context(|| format!("creating {}", path.display()))?;
        let mut header: Vec<String> = ["task", "controller", "scenario", "runs", "completed"]
            .map(String::from)
            .to_vec();
        for m in METRICS {
            for s in ["mean", "min", "max"] {
                header.push(format!("{}_{s}", m.key));
            }
        }
        w.write_record(&header)?;
        for row in &self.rows {
            let mut rec = vec![
                row.task.clone(),
                row.controller.clone(),
                row.scenario.clone(),
                row.runs.to_string(),
                row.completed.to_string(),
            ];
            for stat in &row.stats {
                match stat {
                    Some(s) => rec.extend([s.mean, s.min, s.max].map(|v| v.to_string())),
                    None => rec.extend(["", "", ""].map(String::from)),
                }
            }
            w.write_record(&rec)?;
        }
        w.flush()
            .with_context(|| format!("writing {}", path.display()))?;
        Ok(())
    }

    /// A Markdown table over `metrics` (indices into [`METRICS`]): of one task, or of every task with a
    /// task column. With `ranges`, cells of several seeds add their smallest and largest value.
    pub fn markdown_table(&self, task: Option<&str>, metrics: &[usize], ranges: bool) -> String {
        let mut md = String::new();
        if task.is_none() {
            md.push_str("| task ");
        }
        md.push_str("| scenario | controller | completed |");
        for &k in metrics {
            let _ = write!(md, " {} [{}] |", METRICS[k].short, METRICS[k].unit);
        }
        md.push('\n');
        if task.is_none() {
            md.push_str("| --- ");
        }
        md.push_str("| --- | --- | --- |");
        for _ in metrics {
            md.push_str(" ---: |");
        }
        md.push('\n');
        for row in self
            .rows
            .iter()
            .filter(|r| task.is_none_or(|t| r.task == t))
        {
            if task.is_none() {
                let _ = write!(md, "| {} ", row.task);
            }
            let _ = write!(
                md,
                "| {} | {} | {}/{} |",
                row.scenario, row.controller, row.completed, row.runs
            );
            for &k in metrics {
                let cell = match row.stats[k] {
                    None => "–".to_string(),
                    Some(s) if !ranges || s.n == 1 || s.min == s.max => fmt_num(s.mean),
                    Some(s) => format!(
                        "{} ({} – {})",
                        fmt_num(s.mean),
                        fmt_num(s.min),
                        fmt_num(s.max)
                    ),
                };
                let _ = write!(md, " {cell} |");
            }
            md.push('\n');
        }
        md
    }

    /// The comparison of the controllers on the metrics issue 6 names, means over seeds, every task in
    /// one table.
    pub fn comparison_table(&self) -> String {
        let keys = [
            "max_deviation_m",
            "min_head_distance_m",
            "completion_time_s",
            "final_error_m",
            "min_phase_rate",
            "risk_integral_s",
            "peak_torque_nm",
            "fallbacks",
            "cycle_us_p50",
            "cycle_us_p99",
        ];
        let metrics: Vec<usize> = keys
            .iter()
            .filter_map(|k| METRICS.iter().position(|m| m.key == *k))
            .collect();
        self.markdown_table(None, &metrics, false)
    }

    /// `summary.md`: the comparison, then one table per task over every metric.
    pub fn markdown(&self, made_by: &str) -> String {
        let mut md = String::from("# Study summary\n\n");
        let _ = writeln!(
            md,
            "Made by `{made_by}`. Tasks {}; controllers {}; scenarios {}; seeds {}. The deviation is \
             measured from the undisturbed run of the same task, controller and seed; completion time is \
             over the runs that completed.\n",
            self.tasks.join(", "),
            self.controllers.join(", "),
            self.scenarios.join(", "),
            seeds_text(&self.seeds)
        );
        md.push_str("Columns:");
        for m in METRICS.iter().filter(|m| m.short != m.label) {
            let _ = write!(md, " *{}* [{}]: {};", m.short, m.unit, m.label);
        }
        md.pop();
        md.push_str(".\n\n## Comparison\n\nMeans over seeds.\n\n");
        md.push_str(&self.comparison_table());
        md.push_str(
            "\n## Every metric\n\nThe mean over seeds, with the smallest and largest value in parentheses \
             where they differ.\n\n",
        );
        let all: Vec<usize> = (0..METRICS.len()).collect();
        for task in &self.tasks {
            let _ = writeln!(md, "### {task}\n");
            md.push_str(&self.markdown_table(Some(task), &all, true));
            md.push('\n');
        }
        md
    }
}

/// `1..=3` or `1, 4, 7`.
pub fn seeds_text(seeds: &[u64]) -> String {
    match seeds {
        [] => "none".into(),
        [one] => one.to_string(),
        [first, .., last] if (*last - *first) as usize + 1 == seeds.len() => {
            format!("{first}–{last}")
        }
        _ => seeds
            .iter()
            .map(u64::to_string)
            .collect::<Vec<_>>()
            .join(", "),
    }
}

/// A number for a table: about four significant digits.
pub fn fmt_num(v: f64) -> String {
    let a = v.abs();
    if v.is_nan() {
        "n/a".into()
    } else if v.is_infinite() {
        if v > 0.0 {
            "∞".into()
        } else {
            "−∞".into()
        }
    } else if v == 0.0 {
        "0".into()
    } else if v.fract() == 0.0 && a < 1e12 {
        format!("{v:.0}")
    } else if a >= 100.0 {
        format!("{v:.1}")
    } else if a >= 1.0 {
        format!("{v:.3}")
    } else if a >= 1e-3 {
        format!("{v:.4}")
    } else {
        format!("{v:.2e}")
    }
}
