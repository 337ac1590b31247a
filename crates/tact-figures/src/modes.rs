//! The new figure, which the paper could not make: mode (a), the paper's force superposition, against mode
//! (b), the prioritised torque QPs, strict, and strict with the distance barrier d ≥ d_min, on the same
//! intrusions of the tray task on the simulated WAM: the user beside the path early (25 %) and late (80 %)
//! in the movement, looking away and watching (the presets of `tact_sim::scenario`, claims 4 to 6 of
//! `tests/claims.rs`), and a user walking across the path looking away, the one case of these where the
//! barrier binds (`tests/dropout_and_safety.rs`). Each intrusion is placed on the undisturbed path of the same controller, as the
//! claim tests place it, so it means the same thing for every controller. Rows: the head's distance to the
//! robot as the controller sees it, the task error (the distance from the tool to the controller's own
//! undisturbed path) and the norm of the joint torques, over time.
use std::path::{Path, PathBuf};

use plotters::coord::Shift;
use plotters::prelude::*;
use tact_sim::controllers::ControllerKind;
use tact_sim::run::RunResult;
use tact_sim::scenario::{DEFAULT_OFFSET, EARLY, Gaze, LATE, Scenario};
use tact_skill::Task;

use crate::Result;
use crate::draw::{self, Figure, colour};
use crate::measure::{self, ModeRunNumbers, ModesNumbers};
use crate::sim::{Job, Lab};

/// File stem.
pub const NAME: &str = "modes-a-vs-b";

/// The controllers compared: kind, barrier, label.
pub const CONTROLLERS: [(ControllerKind, bool, &str); 3] = [
    (
        ControllerKind::Superposition,
        false,
        "mode (a) superposition",
    ),
    (ControllerKind::QpStrict, false, "mode (b) strict"),
    (ControllerKind::QpStrict, true, "mode (b) strict + barrier"),
];

/// The intrusions: the four presets of the paper's Fig. 1 (a head 0.3 m beside the path, which the
/// barrier's d_min = 0.15 m never binds on) and a head walking across the path itself, looking away (as
/// `tests/dropout_and_safety.rs` checks the barrier), where it does.
pub fn intrusions() -> [(&'static str, Scenario); 5] {
    let intrude = |head_at, gaze| Scenario::Intrude {
        head_at,
        head_offset: DEFAULT_OFFSET,
        gaze,
    };
    [
        ("early-inattentive", intrude(EARLY, Gaze::Away)),
        ("early-attentive", intrude(EARLY, Gaze::Toward)),
        ("late-inattentive", intrude(LATE, Gaze::Away)),
        ("late-attentive", intrude(LATE, Gaze::Toward)),
        (
            "crossing the path",
            Scenario::WalkThrough {
                head_offset: 0.0,
                gaze: Gaze::Away,
                head_speed: tact_sim::scenario::DEFAULT_HEAD_SPEED,
            },
        ),
    ]
}

/// One run of the figure with the series it draws (every 10 ms).
pub struct ModeRun {
    pub controller: usize,
    pub scenario: usize,
    pub result: RunResult,
    pub time: Vec<f64>,
    pub distance: Vec<f64>,
    pub task_error: Vec<f64>,
    pub torque: Vec<f64>,
}

/// The figure's data.
pub struct ModesData {
    pub runs: Vec<ModeRun>,
    /// The barrier's d_min \[m\].
    pub d_min: f64,
    pub numbers: ModesNumbers,
}

const EVERY: usize = 10;

impl ModesData {
    /// The undisturbed run of each controller, then every intrusion under every controller.
    pub fn compute(lab: &Lab) -> Result<Self> {
        let setup = lab.setup(Task::Tray);
        let references: Vec<Job<'_>> = CONTROLLERS
            .iter()
            .map(|&(kind, barrier, _)| {
                Job::new(setup, kind, Scenario::None, None).with_barrier(barrier)
            })
            .collect();
        let references = lab.run_all(&references)?;
        let mut jobs = Vec::new();
        let mut keys = Vec::new();
        for (c, &(kind, barrier, _)) in CONTROLLERS.iter().enumerate() {
            for (s, (_, scenario)) in intrusions().iter().enumerate() {
                jobs.push(
                    Job::new(setup, kind, *scenario, Some(&references[c])).with_barrier(barrier),
                );
                keys.push((c, s));
            }
        }
        let results = lab.run_all(&jobs)?;
        let runs: Vec<ModeRun> = keys
            .into_iter()
            .zip(results)
            .map(|((c, s), result)| {
                let rows = draw::thin(&(0..result.log.len()).collect::<Vec<_>>(), EVERY);
                let path: Vec<_> = rows.iter().map(|&k| result.tool_path[k]).collect();
                let task_error = measure::deviation_series(&path, &references[c].tool_path);
                ModeRun {
                    controller: c,
                    scenario: s,
                    time: rows.iter().map(|&k| result.log[k].t).collect(),
                    distance: rows.iter().map(|&k| result.log[k].distance).collect(),
                    torque: rows
                        .iter()
                        .map(|&k| result.log[k].tau.iter().map(|v| v * v).sum::<f64>().sqrt())
                        .collect(),
                    task_error,
                    result,
                }
            })
            .collect();
        let summary = |controller: usize, scenario: &str, r: &RunResult| {
            let m = &r.metrics;
            ModeRunNumbers {
                repulsion_near_tool: measure::repulsion_near_tool(&r.log),
                controller: CONTROLLERS[controller].2.to_string(),
                scenario: scenario.to_string(),
                max_deviation_m: m.max_deviation_m,
                min_head_distance_m: m.min_head_distance_m,
                min_phase_rate: m.min_phase_rate,
                completion_time_s: m.completion_time_s,
                final_error_m: m.final_error_m,
                peak_torque_nm: m.peak_torque_nm,
                fallbacks: m.fallbacks,
            }
        };
        let numbers = ModesNumbers {
            references: references
                .iter()
                .enumerate()
                .map(|(c, r)| summary(c, "none", r))
                .collect(),
            runs: runs
                .iter()
                .map(|r| summary(r.controller, intrusions()[r.scenario].0, &r.result))
                .collect(),
        };
        Ok(Self {
            runs,
            d_min: tact_control::PrioritizedParams::default().barrier_distance,
            numbers,
        })
    }
}

/// Writes `modes-a-vs-b.svg` and `.png`.
pub fn write(dir: &Path, data: &ModesData) -> Result<Vec<PathBuf>> {
    draw::write_figure(data, dir, NAME)
}

const PANEL: (u32, u32) = (420, 340);
/// The y axes reach this multiple of the largest value, leaving the top for the legend.
const HEADROOM: f64 = 1.6;

impl ModesData {
    fn column<DB: DrawingBackend>(
        &self,
        areas: [&DrawingArea<DB, Shift>; 3],
        scenario: usize,
    ) -> draw::DrawResult {
        let name = intrusions()[scenario].0;
        let runs: Vec<&ModeRun> = self
            .runs
            .iter()
            .filter(|r| r.scenario == scenario)
            .collect();
        let t_end = runs
            .iter()
            .filter_map(|r| r.time.last().copied())
            .fold(0.1, f64::max);
        let finite = |v: &f64| v.is_finite();
        let d_hi = runs
            .iter()
            .flat_map(|r| r.distance.iter().copied().filter(finite))
            .fold(0.5, f64::max)
            .min(1.5);
        let e_hi = runs
            .iter()
            .flat_map(|r| r.task_error.iter().map(|v| v * 1e3))
            .fold(5.0, f64::max);
        let tau_hi = runs
            .iter()
            .flat_map(|r| r.torque.iter().copied())
            .fold(1.0, f64::max);
        let specs: [(&str, &str, std::ops::Range<f64>); 3] = [
            ("head distance d [m]", "head distance", 0.0..HEADROOM * d_hi),
            ("task error [mm]", "task error", 0.0..HEADROOM * e_hi),
            ("‖τ‖ [N·m]", "joint torques", 0.0..HEADROOM * tau_hi),
        ];
        for (row, (y_desc, what, range)) in specs.into_iter().enumerate() {
            let caption = format!("{name}: {what}");
            let top = range.end;
            let mut c = draw::chart(areas[row], &caption, 0.0..t_end, range, "time [s]", y_desc)?;
            for r in &runs {
                let col = colour::SERIES[r.controller];
                let values: &[f64] = match row {
                    0 => &r.distance,
                    1 => &r.task_error,
                    _ => &r.torque,
                };
                let scale = if row == 1 { 1e3 } else { 1.0 };
                // Clipped to the panel (d is large while the head is far).
                let pts: Vec<(f64, f64)> = r
                    .time
                    .iter()
                    .zip(values)
                    .filter(|(_, v)| v.is_finite())
                    .map(|(&t, &v)| (t, (v * scale).min(top)))
                    .collect();
                let m = &r.result.metrics;
                let label = match row {
                    0 => format!(
                        "{}: min {:.3} m",
                        CONTROLLERS[r.controller].2,
                        r.distance.iter().copied().fold(f64::INFINITY, f64::min)
                    ),
                    1 => format!(
                        "{}: max {:.1} mm",
                        CONTROLLERS[r.controller].2,
                        m.max_deviation_m * 1e3
                    ),
                    _ => format!(
                        "{}: peak |τ_i| {:.1} N·m",
                        CONTROLLERS[r.controller].2, m.peak_torque_nm
                    ),
                };
                let style = col.stroke_width(2);
                if r.controller == 2 {
                    draw::dashed(&mut c, pts, style, Some(&label))?;
                } else {
                    draw::line(&mut c, pts, style, Some(&label))?;
                }
            }
            if row == 0 {
                draw::dashed(
                    &mut c,
                    vec![(0.0, self.d_min), (t_end, self.d_min)],
                    BLACK.stroke_width(1),
                    Some("barrier d_min"),
                )?;
            }
            draw::legend(&mut c, SeriesLabelPosition::UpperRight)?;
        }
        Ok(())
    }
}

impl Figure for ModesData {
    fn size(&self) -> (u32, u32) {
        (intrusions().len() as u32 * PANEL.0, 3 * PANEL.1 + 58)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> draw::DrawResult {
        let body = draw::title(
            root,
            "New: mode (a) against mode (b), strict and with the barrier, on the same intrusions (tray, WAM in MuJoCo)",
            Some(
                "head 0.3 m beside each controller's own undisturbed path at 25 % (early) or 80 % (late) of the movement, or walking across it; d as the controller sees it (30 Hz capture, geometry inflated by 2 cm); task error: distance to the undisturbed path",
            ),
        )?;
        let n = intrusions().len();
        let panels = body.split_evenly((3, n));
        for s in 0..n {
            self.column([&panels[s], &panels[n + s], &panels[2 * n + s]], s)?;
        }
        Ok(())
    }
}
