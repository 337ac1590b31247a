//! One row per run of a study (`runs.csv`, `runs.json`): what was run and what it measured.
use std::path::Path;

use serde::{Deserialize, Serialize};
use tact_sim::metrics::Metrics;
use tact_sim::scenario::Scenario;

use crate::error::{Result, StudyError};
use crate::randomize::Varied;
use crate::scenarios::{gaze_name, push_direction_name};
use crate::study::Job;

/// What identifies a run within a study: task, controller, scenario, seed and variation.
pub type RunKey = (String, String, String, u64, Option<usize>);

/// `task / controller / scenario / seed N[ / variation I]`.
pub fn describe_key(k: &RunKey) -> String {
    let mut s = format!("{} / {} / {} / seed {}", k.0, k.1, k.2, k.3);
    if let Some(v) = k.4 {
        s.push_str(&format!(" / variation {v}"));
    }
    s
}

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
    pub head_speed_m_per_s: Option<f64>,
    pub push_force_n: Option<f64>,
    pub push_dir: Option<String>,
    pub dropout_start: Option<f64>,
    pub dropout_duration: Option<f64>,
    // A randomised study's drawn variation (docs/method.md §6.8; empty otherwise): its index, the phase
    // fraction at which a walker is halfway across (an intrusion's is `head_at`), and the motion
    // capture's latency, latency jitter and frame loss.
    #[serde(default)]
    pub variation: Option<usize>,
    #[serde(default)]
    pub walk_at: Option<f64>,
    #[serde(default)]
    pub latency_s: Option<f64>,
    #[serde(default)]
    pub latency_jitter_s: Option<f64>,
    #[serde(default)]
    pub loss: Option<f64>,
    /// The true head's distance to the bare geometry at t = 0, the robot at its start configuration
    /// \[m\] (a randomised run's; a head placed inside d_min there is inside before anything moves).
    #[serde(default)]
    pub initial_head_distance_m: Option<f64>,
    // The metrics.
    pub completed: bool,
    pub completion_time_s: Option<f64>,
    pub min_head_distance_m: f64,
    pub final_error_m: f64,
    pub max_deviation_m: f64,
    pub peak_torque_nm: f64,
    pub risk_integral_s: f64,
    pub min_phase_rate: f64,
    #[serde(default)]
    pub stopped_s: f64,
    pub fallbacks: u64,
    pub saturated_steps: u64,
    pub joint_limit_violation_rad: f64,
    pub approach_speed_at_closest_m_per_s: f64,
    pub cycles_inside_protective_distance: u64,
    pub contact_while_approaching: u64,
    /// Times mode (b)'s protective reaction fired, and the time it held the movement \[s\].
    #[serde(default)]
    pub protective_reactions: u64,
    #[serde(default)]
    pub protective_s: f64,
    /// The reaction's transitions (docs/method.md §4.10): entries into retreat, into hold, re-entries
    /// from hold into retreat, failed retreats, failed resumes, escalations to a protective stop.
    #[serde(default)]
    pub protective_retreats: u64,
    #[serde(default)]
    pub protective_holds: u64,
    #[serde(default)]
    pub protective_re_entries: u64,
    #[serde(default)]
    pub protective_failed_retreats: u64,
    #[serde(default)]
    pub protective_failed_resumes: u64,
    #[serde(default)]
    pub protective_escalations: u64,
    /// Largest joint torque change per second between two cycles [N·m/s].
    #[serde(default)]
    pub max_torque_rate_nm_per_s: f64,
    // Task quality (tact_sim::quality, docs/method.md §6.6): the Mahalanobis deviation from the
    // undisturbed run at the same phase time, and the task's own success criteria.
    #[serde(default)]
    pub task_success: bool,
    /// The failed criteria, `;`-separated (empty when the run succeeded).
    #[serde(default)]
    pub task_failures: String,
    #[serde(default)]
    pub mahalanobis_max: Option<f64>,
    #[serde(default)]
    pub mahalanobis_integral_s: Option<f64>,
    #[serde(default)]
    pub outside_envelope_fraction: Option<f64>,
    #[serde(default)]
    pub tray_max_tilt_deg: Option<f64>,
    #[serde(default)]
    pub iron_contact_fraction: Option<f64>,
    #[serde(default)]
    pub iron_max_lift_m: Option<f64>,
    #[serde(default)]
    pub iron_off_napkin_m: Option<f64>,
    pub cycle_us_p50: f64,
    pub cycle_us_p99: f64,
    pub cycle_us_max: f64,
    pub steps: usize,
    pub simulated_s: f64,
    /// Wall-clock time of the run \[s\].
    pub wall_s: f64,
}

impl RunRecord {
    /// The record of `job`, which produced `metrics` in `wall_s` seconds with steps of `dt`.
    pub fn new(job: &Job, metrics: &Metrics, wall_s: f64, dt: f64) -> Self {
        let mut r = RunRecord {
            job: job.index,
            task: job.task.name().into(),
            controller: job.controller.label().to_string(),
            scenario: job.scenario.label.clone(),
            seed: job.seed,
            head_at: None,
            head_offset_m: None,
            gaze: None,
            head_speed_m_per_s: None,
            push_force_n: None,
            push_dir: None,
            dropout_start: None,
            dropout_duration: None,
            variation: None,
            walk_at: None,
            latency_s: None,
            latency_jitter_s: None,
            loss: None,
            initial_head_distance_m: None,
            completed: metrics.completion_time_s.is_some(),
            completion_time_s: metrics.completion_time_s,
            min_head_distance_m: metrics.min_head_distance_m,
            final_error_m: metrics.final_error_m,
            max_deviation_m: metrics.max_deviation_m,
            peak_torque_nm: metrics.peak_torque_nm,
            risk_integral_s: metrics.risk_integral_s,
            min_phase_rate: metrics.min_phase_rate,
            stopped_s: metrics.stopped_s,
            fallbacks: metrics.fallbacks,
            saturated_steps: metrics.saturated_steps,
            joint_limit_violation_rad: metrics.joint_limit_violation_rad,
            approach_speed_at_closest_m_per_s: metrics.approach_speed_at_closest_m_per_s,
            cycles_inside_protective_distance: metrics.cycles_inside_protective_distance,
            contact_while_approaching: metrics.contact_while_approaching,
            protective_reactions: metrics.protective_reactions,
            protective_s: metrics.protective_s,
            protective_retreats: metrics.protective_retreats,
            protective_holds: metrics.protective_holds,
            protective_re_entries: metrics.protective_re_entries,
            protective_failed_retreats: metrics.protective_failed_retreats,
            protective_failed_resumes: metrics.protective_failed_resumes,
            protective_escalations: metrics.protective_escalations,
            max_torque_rate_nm_per_s: metrics.max_torque_rate_nm_per_s,
            task_success: metrics.quality.task_success,
            task_failures: metrics.quality.task_failures.join(";"),
            mahalanobis_max: metrics.quality.mahalanobis_max,
            mahalanobis_integral_s: metrics.quality.mahalanobis_integral_s,
            outside_envelope_fraction: metrics.quality.outside_envelope_fraction,
            tray_max_tilt_deg: metrics.quality.tray_max_tilt_deg,
            iron_contact_fraction: metrics.quality.iron_contact_fraction,
            iron_max_lift_m: metrics.quality.iron_max_lift_m,
            iron_off_napkin_m: metrics.quality.iron_off_napkin_m,
            cycle_us_p50: metrics.cycle_us.p50,
            cycle_us_p99: metrics.cycle_us.p99,
            cycle_us_max: metrics.cycle_us.max,
            steps: metrics.steps,
            simulated_s: metrics.steps as f64 * dt,
            wall_s,
        };
        let scenario = match &job.variation {
            Some(v) => {
                r.variation = Some(v.index);
                r.latency_s = Some(v.latency_s);
                r.latency_jitter_s = Some(v.latency_jitter_s);
                r.loss = Some(v.loss);
                if v.scenario != Varied::Intrude {
                    r.walk_at = Some(v.at);
                }
                match v.preset() {
                    Some(preset) => preset,
                    None => {
                        // A family: no preset says it; its drawn head values.
                        r.head_offset_m = Some(v.offset_m);
                        r.gaze = Some(gaze_name(v.gaze).into());
                        r.head_speed_m_per_s = v.head_speed_m_per_s;
                        Scenario::None
                    }
                }
            }
            None => job.scenario.scenario,
        };
        match scenario {
            Scenario::None => {}
            Scenario::Intrude {
                head_at,
                head_offset,
                gaze,
            } => {
                r.head_at = Some(head_at);
                r.head_offset_m = Some(head_offset);
                r.gaze = Some(gaze_name(gaze).into());
            }
            Scenario::WalkThrough {
                head_offset,
                gaze,
                head_speed,
            } => {
                r.head_offset_m = Some(head_offset);
                r.gaze = Some(gaze_name(gaze).into());
                r.head_speed_m_per_s = Some(head_speed);
            }
            Scenario::Push { force, direction } => {
                r.push_force_n = Some(force);
                r.push_dir = Some(push_direction_name(direction).into());
            }
            Scenario::TrackingDropout { start, duration } => {
                r.dropout_start = Some(start);
                r.dropout_duration = Some(duration);
            }
        }
        r
    }

    /// The first column holding a value that no run writes, with that value: every number of a record
    /// is finite, but the distance to the head, which is +∞ in a run without one.
    pub fn unwritten_value(&self) -> Option<(&'static str, f64)> {
        let finite = [
            ("final_error_m", self.final_error_m),
            ("max_deviation_m", self.max_deviation_m),
            ("peak_torque_nm", self.peak_torque_nm),
            ("risk_integral_s", self.risk_integral_s),
            ("min_phase_rate", self.min_phase_rate),
            ("joint_limit_violation_rad", self.joint_limit_violation_rad),
            (
                "approach_speed_at_closest_m_per_s",
                self.approach_speed_at_closest_m_per_s,
            ),
            ("protective_s", self.protective_s),
            ("max_torque_rate_nm_per_s", self.max_torque_rate_nm_per_s),
            ("cycle_us_p50", self.cycle_us_p50),
            ("cycle_us_p99", self.cycle_us_p99),
            ("cycle_us_max", self.cycle_us_max),
            ("simulated_s", self.simulated_s),
            ("wall_s", self.wall_s),
        ];
        let optional = [
            ("head_at", self.head_at),
            ("head_offset_m", self.head_offset_m),
            ("head_speed_m_per_s", self.head_speed_m_per_s),
            ("push_force_n", self.push_force_n),
            ("dropout_start", self.dropout_start),
            ("dropout_duration", self.dropout_duration),
            ("walk_at", self.walk_at),
            ("latency_s", self.latency_s),
            ("latency_jitter_s", self.latency_jitter_s),
            ("loss", self.loss),
            ("initial_head_distance_m", self.initial_head_distance_m),
            ("completion_time_s", self.completion_time_s),
            ("mahalanobis_max", self.mahalanobis_max),
            ("mahalanobis_integral_s", self.mahalanobis_integral_s),
            ("outside_envelope_fraction", self.outside_envelope_fraction),
            ("tray_max_tilt_deg", self.tray_max_tilt_deg),
            ("iron_contact_fraction", self.iron_contact_fraction),
            ("iron_max_lift_m", self.iron_max_lift_m),
            ("iron_off_napkin_m", self.iron_off_napkin_m),
        ];
        let d = self.min_head_distance_m;
        if d.is_nan() || d == f64::NEG_INFINITY {
            return Some(("min_head_distance_m", d));
        }
        finite
            .into_iter()
            .chain(optional.into_iter().filter_map(|(c, v)| Some((c, v?))))
            .find(|(_, v)| !v.is_finite())
    }

    /// What identifies a run within a study.
    pub fn key(&self) -> RunKey {
        (
            self.task.clone(),
            self.controller.clone(),
            self.scenario.clone(),
            self.seed,
            self.variation,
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
pub fn write_runs_csv(path: &Path, records: &[RunRecord]) -> Result<()> {
    let mut w = csv::Writer::from_path(path).map_err(StudyError::csv(path, None))?;
    if records.is_empty() {
        w.write_record(run_columns())
            .map_err(StudyError::csv(path, None))?;
    }
    for r in records {
        w.serialize(r).map_err(StudyError::csv(path, None))?;
    }
    w.flush().map_err(StudyError::io(path))
}

/// Reads a `runs.csv`, refusing one whose columns are not this version's.
pub fn read_runs_csv(path: &Path) -> Result<Vec<RunRecord>> {
    let mut r = csv::Reader::from_path(path).map_err(StudyError::csv(path, None))?;
    let header: Vec<String> = r
        .headers()
        .map_err(StudyError::csv(path, Some(1)))?
        .iter()
        .map(String::from)
        .collect();
    let expected = run_columns();
    if header != expected {
        let not_in = |a: &[String], b: &[String]| -> Vec<String> {
            a.iter().filter(|c| !b.contains(c)).cloned().collect()
        };
        return Err(StudyError::Columns {
            path: path.to_path_buf(),
            missing: not_in(&expected, &header),
            unexpected: not_in(&header, &expected),
        });
    }
    // A NaN or an overflowing number (1e309 reads as ∞) would reach the summary's statistics.
    r.deserialize()
        .enumerate()
        .map(|(k, row)| {
            let rec: RunRecord = row.map_err(StudyError::csv(path, Some(k + 2)))?;
            match rec.unwritten_value() {
                Some((column, value)) => Err(StudyError::Value {
                    path: path.to_path_buf(),
                    row: k + 2,
                    column,
                    value,
                }),
                None => Ok(rec),
            }
        })
        .collect()
}
