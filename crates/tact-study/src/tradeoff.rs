//! The safety–task trade-off of a study (docs/method.md §6.6): per task, one point per strategy, a safety
//! measure (the closest approach of the head, and ∫r dt) against a task measure (∫d_M dt, the Mahalanobis
//! deviation from the undisturbed run, and the share of runs that succeed at the task), with the
//! `impedance` baseline swept over constant stiffnesses to draw the constant-stiffness frontier.
//!
//! The paper's thesis, as a claim over these points: the learned stiffness is not dominated by any constant
//! one, that is, no constant κ is both safer (a larger mean closest approach) and better at the task (a
//! smaller mean ∫d_M dt, at least as many successes).
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use serde::Serialize;
use tact_control::sizing::TaskSizing;
use tact_plot::xy::{Corner, SeriesKind, XyChart, XyPanel, XySeries};
use tact_sim::controllers::{ControllerKind, ControllerOptions};

use crate::controllers::StudyController;
use crate::error::{Result, StudyError};
use crate::record::RunRecord;

/// How many constant stiffnesses [`stiffness_sweep`] draws.
pub const SWEEP_POINTS: usize = 9;

/// The constant-stiffness frontier's κ: [`SWEEP_POINTS`] values spaced geometrically from κ_min/2 to
/// 2·κ_max of `sizing`'s range (below the softest learned stiffness to above the stiffest).
pub fn stiffness_sweep(sizing: &TaskSizing) -> Vec<f64> {
    let (lo, hi) = (sizing.stiffness_min / 2.0, sizing.stiffness_max * 2.0);
    let n = SWEEP_POINTS - 1;
    (0..=n)
        .map(|i| {
            let k = lo * (hi / lo).powf(i as f64 / n as f64);
            // 3 significant digits, through their decimal text, so that labels read well and repeat
            // exactly (18.9, not 18.900000000000002).
            format!("{k:.2e}").parse().unwrap_or(k)
        })
        .collect()
}

/// The label of the impedance baseline at stiffness `kappa`: `impedance@<κ>`.
pub fn impedance_label(kappa: f64) -> String {
    format!("impedance@{kappa}")
}

/// The impedance baseline at one constant stiffness `kappa` \[s⁻²\], labelled [`impedance_label`].
pub fn impedance_at(kappa: f64) -> StudyController {
    StudyController::builtin(
        ControllerKind::Impedance,
        ControllerOptions {
            stiffness: Some(kappa),
            ..ControllerOptions::default()
        },
    )
    .with_label(impedance_label(kappa))
}

/// The constant stiffness of an `impedance@κ` label.
pub fn label_stiffness(label: &str) -> Option<f64> {
    label.strip_prefix("impedance@")?.parse().ok()
}

/// One strategy of one task, over the study's runs of it with a user near (the undisturbed `none`
/// scenario measures neither safety nor task quality and is left out).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TradeoffPoint {
    pub task: String,
    pub controller: String,
    /// The constant stiffness of an impedance point \[s⁻²\].
    pub stiffness: Option<f64>,
    pub runs: usize,
    /// Mean closest approach of the head \[m\] (larger is safer).
    pub min_head_distance_m: f64,
    /// Mean ∫r dt \[s\] (smaller is safer).
    pub risk_integral_s: f64,
    /// Mean ∫d_M dt \[s\] (smaller is better at the task).
    pub mahalanobis_integral_s: f64,
    /// Share of the runs that met the task's success criteria.
    pub success: f64,
}

impl TradeoffPoint {
    /// Whether `self` dominates `other`: strictly safer (closest approach) and strictly better at the task
    /// (∫d_M dt), with at least its share of successes.
    pub fn dominates(&self, other: &TradeoffPoint) -> bool {
        self.min_head_distance_m > other.min_head_distance_m
            && self.mahalanobis_integral_s < other.mahalanobis_integral_s
            && self.success >= other.success
    }
}

/// The trade-off points of `records`, per task then controller in the records' order.
pub fn points(records: &[RunRecord]) -> Vec<TradeoffPoint> {
    let mut order: Vec<(String, String)> = Vec::new();
    let mut groups: BTreeMap<(String, String), Vec<&RunRecord>> = BTreeMap::new();
    for r in records.iter().filter(|r| r.scenario != "none") {
        let key = (r.task.clone(), r.controller.clone());
        if !groups.contains_key(&key) {
            order.push(key.clone());
        }
        groups.entry(key).or_default().push(r);
    }
    order.sort_by(|a, b| a.0.cmp(&b.0));
    order
        .into_iter()
        .map(|key| {
            let runs = &groups[&key];
            let n = runs.len() as f64;
            let mean = |f: &dyn Fn(&RunRecord) -> f64| runs.iter().map(|r| f(r)).sum::<f64>() / n;
            TradeoffPoint {
                stiffness: label_stiffness(&key.1),
                runs: runs.len(),
                min_head_distance_m: mean(&|r| r.min_head_distance_m),
                risk_integral_s: mean(&|r| r.risk_integral_s),
                mahalanobis_integral_s: mean(&|r| r.mahalanobis_integral_s.unwrap_or(0.0)),
                success: mean(&|r| if r.task_success { 1.0 } else { 0.0 }),
                task: key.0,
                controller: key.1,
            }
        })
        .collect()
}

/// For each learned strategy (every point that is not a constant stiffness) of each task, the constant
/// stiffnesses that dominate it ([`TradeoffPoint::dominates`]); empty lists where the thesis holds.
pub fn dominated(points: &[TradeoffPoint]) -> Vec<(&TradeoffPoint, Vec<&TradeoffPoint>)> {
    points
        .iter()
        .filter(|p| p.stiffness.is_none())
        .map(|learned| {
            let by: Vec<&TradeoffPoint> = points
                .iter()
                .filter(|c| c.task == learned.task && c.stiffness.is_some() && c.dominates(learned))
                .collect();
            (learned, by)
        })
        .collect()
}

/// The figure of one task: closest approach against ∫d_M dt, a point per strategy, the constant
/// stiffnesses as one series.
pub fn figure(points: &[TradeoffPoint], tasks: &[String]) -> XyChart {
    let panels = tasks
        .iter()
        .map(|task| {
            let of_task: Vec<&TradeoffPoint> = points.iter().filter(|p| &p.task == task).collect();
            let mut series: Vec<XySeries> = of_task
                .iter()
                .filter(|p| p.stiffness.is_none())
                .enumerate()
                .map(|(i, p)| XySeries {
                    name: format!("{} ({:.0} % succeed)", p.controller, p.success * 100.0),
                    colour: i + 1,
                    kind: SeriesKind::Points,
                    points: vec![(p.min_head_distance_m, p.mahalanobis_integral_s)],
                })
                .collect();
            let constant: Vec<&&TradeoffPoint> =
                of_task.iter().filter(|p| p.stiffness.is_some()).collect();
            if !constant.is_empty() {
                let (lo, hi) = constant
                    .iter()
                    .fold((f64::INFINITY, 0.0f64), |(lo, hi), p| {
                        let k = p.stiffness.unwrap_or(0.0);
                        (lo.min(k), hi.max(k))
                    });
                series.push(XySeries {
                    name: format!("constant κ, {lo} to {hi} 1/s²"),
                    colour: 0,
                    kind: SeriesKind::Points,
                    points: constant
                        .iter()
                        .map(|p| (p.min_head_distance_m, p.mahalanobis_integral_s))
                        .collect(),
                });
            }
            XyPanel {
                title: task.clone(),
                series,
            }
        })
        .collect();
    // Head room above the highest point for the legend, so that it hides none.
    let top = points
        .iter()
        .map(|p| p.mahalanobis_integral_s)
        .filter(|v| v.is_finite())
        .fold(0.0f64, f64::max);
    XyChart {
        title: "Safety against task quality (means over the runs with a user)".into(),
        x_label: "closest approach of the head [m] (safer →)".into(),
        y_label: "∫ d_M dt [s] (better at the task ↓)".into(),
        x_range: None,
        y_range: (top > 0.0).then_some((0.0, 1.5 * top)),
        columns: tasks.len().max(1),
        panels,
        h_lines: Vec::new(),
        v_lines: Vec::new(),
        legend: Corner::UpperRight,
    }
}

/// The trade-off table as Markdown, with the thesis' verdict per learned strategy.
pub fn markdown(points: &[TradeoffPoint]) -> String {
    let mut md = String::from(
        "| task | controller | runs | closest approach [m] | ∫r dt [s] | ∫d_M dt [s] | task success |\n\
         | --- | --- | ---: | ---: | ---: | ---: | ---: |\n",
    );
    for p in points {
        let _ = writeln!(
            md,
            "| {} | {} | {} | {:.4} | {:.3} | {:.3} | {:.0} % |",
            p.task,
            p.controller,
            p.runs,
            p.min_head_distance_m,
            p.risk_integral_s,
            p.mahalanobis_integral_s,
            p.success * 100.0
        );
    }
    let verdicts = dominated(points);
    if points.iter().any(|p| p.stiffness.is_some()) && !verdicts.is_empty() {
        md.push_str("\nThe thesis (no constant κ both safer and better at the task):\n\n");
        for (learned, by) in verdicts {
            if by.is_empty() {
                let _ = writeln!(
                    md,
                    "- {} / {}: not dominated by any constant stiffness.",
                    learned.task, learned.controller
                );
            } else {
                let names: Vec<&str> = by.iter().map(|p| p.controller.as_str()).collect();
                let _ = writeln!(
                    md,
                    "- {} / {}: **dominated** by {}.",
                    learned.task,
                    learned.controller,
                    names.join(", ")
                );
            }
        }
    }
    md
}

/// Writes `tradeoff.csv`, `tradeoff.md` and `plots/tradeoff.svg|png` into `out` when the study compared a
/// constant stiffness with another strategy; returns the files.
pub fn write(out: &Path, records: &[RunRecord]) -> Result<Vec<PathBuf>> {
    write_points(out, &points(records))
}

/// [`write`] from the points themselves.
pub fn write_points(out: &Path, points: &[TradeoffPoint]) -> Result<Vec<PathBuf>> {
    let has_constant = points.iter().any(|p| p.stiffness.is_some());
    let has_learned = points.iter().any(|p| p.stiffness.is_none());
    if !(has_constant && has_learned) {
        return Ok(Vec::new());
    }
    std::fs::create_dir_all(out).map_err(StudyError::io(out))?;
    let csv_path = out.join("tradeoff.csv");
    let mut w = csv::Writer::from_path(&csv_path).map_err(StudyError::csv(&csv_path, None))?;
    for p in points {
        w.serialize(p).map_err(StudyError::csv(&csv_path, None))?;
    }
    w.flush().map_err(StudyError::io(&csv_path))?;
    let md_path = out.join("tradeoff.md");
    std::fs::write(
        &md_path,
        format!("# Safety against task quality\n\n{}", markdown(points)),
    )
    .map_err(StudyError::io(&md_path))?;
    let mut tasks: Vec<String> = points.iter().map(|p| p.task.clone()).collect();
    tasks.dedup();
    let dir = out.join("plots");
    std::fs::create_dir_all(&dir).map_err(StudyError::io(&dir))?;
    let fig = figure(points, &tasks);
    let (svg, png) = (dir.join("tradeoff.svg"), dir.join("tradeoff.png"));
    fig.write_svg(&svg)?;
    fig.write_png(&png)?;
    Ok(vec![csv_path, md_path, svg, png])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_sweep_spans_below_the_range_to_above_it() {
        let sizing = tact_control::sizing::WAM;
        let k = stiffness_sweep(&sizing);
        assert_eq!(k.len(), SWEEP_POINTS);
        assert!(k[0] < sizing.stiffness_min && *k.last().unwrap() > sizing.stiffness_max);
        assert!(k.windows(2).all(|w| w[0] < w[1]), "{k:?}");
        assert_eq!(label_stiffness(&impedance_label(k[3])), Some(k[3]));
    }

    fn point(controller: &str, d: f64, m: f64, success: f64) -> TradeoffPoint {
        TradeoffPoint {
            task: "tray".into(),
            controller: controller.into(),
            stiffness: label_stiffness(controller),
            runs: 1,
            min_head_distance_m: d,
            risk_integral_s: 0.0,
            mahalanobis_integral_s: m,
            success,
        }
    }

    /// Dominance is strict on both axes and never trades successes away.
    #[test]
    fn dominance_is_strict_on_both_axes() {
        let learned = point("superposition", 0.3, 5.0, 1.0);
        let safer_worse = point("impedance@100", 0.4, 6.0, 1.0);
        let both = point("impedance@200", 0.31, 4.9, 1.0);
        let both_but_fails = point("impedance@300", 0.31, 4.9, 0.5);
        let tie = point("impedance@400", 0.3, 4.0, 1.0);
        assert!(!safer_worse.dominates(&learned));
        assert!(both.dominates(&learned));
        assert!(!both_but_fails.dominates(&learned));
        assert!(!tie.dominates(&learned));
        let all = [learned, safer_worse, both, both_but_fails, tie];
        let d = dominated(&all);
        assert_eq!(d.len(), 1);
        assert_eq!(d[0].1.len(), 1);
        assert_eq!(d[0].1[0].controller, "impedance@200");
    }
}
