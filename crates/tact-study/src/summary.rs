//! The comparison aggregated over seeds (`summary.csv`, `summary.md`): per task, scenario and controller
//! the mean and range of every metric.
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;

use crate::error::{Result, StudyError};
use crate::record::RunRecord;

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
        key: "stopped_s",
        label: "time stopped (α < 0.02 1/s)",
        short: "stopped",
        unit: "s",
        get: |r| Some(r.stopped_s),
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
        key: "cycles_inside_protective_distance",
        label: "cycles with the true head inside d_min",
        short: "inside d_min",
        unit: "cycles",
        get: |r| Some(r.cycles_inside_protective_distance as f64),
    },
    MetricDef {
        key: "contact_while_approaching",
        label: "cycles in contact while the robot approached",
        short: "contact approaching",
        unit: "cycles",
        get: |r| Some(r.contact_while_approaching as f64),
    },
    MetricDef {
        key: "protective_reactions",
        label: "protective reactions (the barrier could not be met)",
        short: "protective reactions",
        unit: "count",
        get: |r| Some(r.protective_reactions as f64),
    },
    MetricDef {
        key: "protective_s",
        label: "time held by the protective reaction",
        short: "protective",
        unit: "s",
        get: |r| Some(r.protective_s),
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
    MetricDef {
        key: "task_success",
        label: "share of runs meeting the task's success criteria",
        short: "task success",
        unit: "share",
        get: |r| Some(if r.task_success { 1.0 } else { 0.0 }),
    },
    MetricDef {
        key: "mahalanobis_max",
        label: "max Mahalanobis deviation d_M from the undisturbed run (the demonstrations' units)",
        short: "max d_M",
        unit: "σ",
        get: |r| r.mahalanobis_max,
    },
    MetricDef {
        key: "mahalanobis_integral_s",
        label: "Mahalanobis deviation integral ∫d_M dt",
        short: "∫d_M dt",
        unit: "s",
        get: |r| r.mahalanobis_integral_s,
    },
    MetricDef {
        key: "outside_envelope_fraction",
        label: "share of cycles outside the demonstrations' 95 % envelope",
        short: "outside 95 %",
        unit: "share",
        get: |r| r.outside_envelope_fraction,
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
    pub fn write_csv(&self, path: &Path) -> Result<()> {
        let csv_err = || StudyError::csv(path, None);
        let mut w = csv::Writer::from_path(path).map_err(csv_err())?;
        let mut header: Vec<String> = ["task", "controller", "scenario", "runs", "completed"]
            .map(String::from)
            .to_vec();
        for m in METRICS {
            for s in ["mean", "min", "max"] {
                header.push(format!("{}_{s}", m.key));
            }
        }
        w.write_record(&header).map_err(csv_err())?;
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
            w.write_record(&rec).map_err(csv_err())?;
        }
        w.flush().map_err(StudyError::io(path))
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
            "task_success",
            "mahalanobis_integral_s",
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
