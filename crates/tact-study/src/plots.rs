//! One figure per metric: per task a panel of grouped bars, one group per scenario, one colour per
//! controller, whiskers over seeds.
use std::path::{Path, PathBuf};

use tact_plot::{Bar, GroupedBars, Panel};

use crate::error::{Result, StudyError};
use crate::summary::{METRICS, Summary, seeds_text};

/// The figure of metric `k` (an index into [`METRICS`]).
pub fn figure(summary: &Summary, k: usize) -> GroupedBars {
    let m = &METRICS[k];
    let panels = summary
        .tasks
        .iter()
        .map(|task| {
            let groups: Vec<String> = summary
                .scenarios
                .iter()
                .filter(|s| {
                    summary
                        .rows
                        .iter()
                        .any(|r| &r.task == task && &r.scenario == *s)
                })
                .cloned()
                .collect();
            let values = groups
                .iter()
                .map(|scenario| {
                    summary
                        .controllers
                        .iter()
                        .map(|c| {
                            summary
                                .row(task, c, scenario)
                                .and_then(|r| r.stats[k])
                                .map(|s| Bar {
                                    mean: s.mean,
                                    min: s.min,
                                    max: s.max,
                                })
                        })
                        .collect()
                })
                .collect();
            Panel {
                title: task.clone(),
                groups,
                values,
            }
        })
        .collect();
    let seeds = match summary.seeds.len() {
        1 => format!("seed {}", seeds_text(&summary.seeds)),
        n => format!("mean and range over {n} seeds"),
    };
    GroupedBars {
        title: format!("{} ({seeds})", m.label),
        y_label: format!("{} [{}]", m.short, m.unit),
        x_label: "scenario".into(),
        series: summary.controllers.clone(),
        panels,
    }
}

/// Writes `dir/<metric>.svg` and `.png` for every metric; returns the files.
pub fn write_all(summary: &Summary, dir: &Path) -> Result<Vec<PathBuf>> {
    std::fs::create_dir_all(dir).map_err(StudyError::io(dir))?;
    let mut files = Vec::new();
    for (k, m) in METRICS.iter().enumerate() {
        let fig = figure(summary, k);
        let svg = dir.join(format!("{}.svg", m.key));
        let png = dir.join(format!("{}.png", m.key));
        fig.write_svg(&svg)?;
        fig.write_png(&png)?;
        files.extend([svg, png]);
    }
    Ok(files)
}
