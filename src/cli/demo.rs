//! `tact demo`: the README's main job. It first holds the WAM under gravity compensation (τ = g(q) from
//! tact's own RNEA) in MuJoCo and reports what it measured; then it learns both tasks of the paper, runs
//! the paper's scenarios in closed loop under mode (a) and mode (b) strict (and mode (b) with the
//! distance barrier on the intrusions), writes the runs, the comparison table and the plots into one
//! folder, and prints a short summary with the headline comparisons.
use std::path::PathBuf;
use std::time::Instant;

use anyhow::Context;
use clap::Args;
use tact::sim::controllers::{ControllerKind, ControllerOptions};
use tact::sim::scenario::Scenario;
use tact::skill::Task;
use tact::study::folder::write_study;
use tact::study::parallel::default_threads;
use tact::study::summary::fmt_num;
use tact::study::{
    NamedScenario, RunRecord, Study, StudyController, StudySpec, Summary, TerminalBar,
};

#[derive(Args)]
pub struct DemoArgs {
    /// Output folder for the runs, the summary and the plots.
    #[arg(long, value_name = "DIR", default_value = "out/demo")]
    pub out: PathBuf,
    /// One seed instead of three: a quicker look.
    #[arg(long)]
    pub quick: bool,
    /// Seconds of simulated time to hold the arm under gravity compensation first.
    #[arg(long, default_value_t = 3.0, value_parser = positive_seconds)]
    pub seconds: f64,
    /// Parallel runs (default: the number of cores).
    #[arg(long, value_name = "J", value_parser = clap::value_parser!(u64).range(1..=256))]
    pub jobs: Option<u64>,
    /// The robot: `wam` (default), `panda`, or a URDF of a serial chain with primitive collision shapes.
    #[arg(long, value_name = "NAME|PATH.urdf")]
    pub robot: Option<PathBuf>,
}

fn positive_seconds(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() && v > 0.0 && v <= 3600.0 => Ok(v),
        _ => Err(format!("'{s}' is not a number of seconds in (0, 3600]")),
    }
}

/// The paper's scenarios per task.
const TRAY_SCENARIOS: &[&str] = &[
    "none",
    "early-attentive",
    "early-inattentive",
    "late-attentive",
    "late-inattentive",
    "walk-through",
    "tracking-dropout",
];
const IRONING_SCENARIOS: &[&str] = &[
    "none",
    "early-inattentive",
    "push-parallel",
    "push-vertical",
];

/// The demo's study: every scenario of a task under every controller, except the barrier variant on
/// the pushes (no one is near).
fn demo_study(robot: tact::sim::RobotSpec, seeds: Vec<u64>) -> anyhow::Result<Study> {
    let builtin = |kind, barrier| {
        StudyController::builtin(
            kind,
            ControllerOptions {
                barrier,
                ..ControllerOptions::default()
            },
        )
    };
    let mut controllers = vec![
        builtin(ControllerKind::Superposition, false),
        builtin(ControllerKind::QpStrict, false),
        builtin(ControllerKind::QpStrict, true),
    ];
    controllers.extend(BASELINES.iter().map(|&k| builtin(k, false)));
    let mut names: Vec<&str> = TRAY_SCENARIOS.to_vec();
    names.extend(
        IRONING_SCENARIOS
            .iter()
            .filter(|n| !TRAY_SCENARIOS.contains(n)),
    );
    let scenarios = names
        .iter()
        .map(|n| NamedScenario::preset(n))
        .collect::<Result<_, _>>()?;
    let spec = StudySpec {
        seeds,
        ..StudySpec::new(robot, controllers, scenarios)
    };
    Ok(Study::new(spec)?.retain(|job| {
        let listed = match job.task {
            Task::Tray => TRAY_SCENARIOS,
            Task::Ironing => IRONING_SCENARIOS,
        };
        let barrier = job
            .controller
            .builtin_kind()
            .is_some_and(|(_, o)| o.barrier);
        let baseline = job
            .controller
            .builtin_kind()
            .is_some_and(|(k, _)| BASELINES.contains(&k));
        let scenario = job.scenario.label.as_str();
        listed.contains(&scenario)
            && !(barrier && matches!(job.scenario.scenario, Scenario::Push { .. }))
            && !(baseline
                && (job.task != Task::Tray
                    || !(scenario == "none" || STRATEGY_SCENARIOS.contains(&scenario))))
    }))
}

/// The baseline strategies the demo compares the paper's with (docs/method.md §3.4).
const BASELINES: &[ControllerKind] = &[
    ControllerKind::Impedance,
    ControllerKind::DistanceOnly,
    ControllerKind::Ssm,
    ControllerKind::TaskOnly,
];

/// The tray's scenarios with a user near, over which the strategy table averages.
const STRATEGY_SCENARIOS: &[&str] = &[
    "early-attentive",
    "early-inattentive",
    "late-attentive",
    "late-inattentive",
    "walk-through",
];

/// The strategy table: per controller, the means over the tray's scenarios with a user near.
pub fn strategy_table(summary: &Summary) -> String {
    let columns: [(&str, usize); 6] = [
        ("max deviation [m]", DEV),
        ("final error [m]", FINAL),
        ("completion [s]", DONE),
        ("closest approach [m]", HEAD),
        ("∫r dt [s]", RISK),
        ("stopped [s]", STOPPED),
    ];
    let mut out = format!(
        "| strategy | {} |\n| --- |{}\n",
        columns.map(|c| c.0).join(" | "),
        " ---: |".repeat(columns.len())
    );
    for c in &summary.controllers {
        let rows: Vec<_> = STRATEGY_SCENARIOS
            .iter()
            .filter_map(|s| summary.row("tray", c, s))
            .collect();
        if rows.len() < STRATEGY_SCENARIOS.len() {
            continue;
        }
        let cell = |metric: usize| {
            let means: Vec<f64> = rows
                .iter()
                .filter_map(|r| r.stats[metric].map(|s| s.mean))
                .collect();
            match metric {
                HEAD => means
                    .iter()
                    .copied()
                    .reduce(f64::min)
                    .map_or("–".into(), fmt_num),
                _ if means.len() == rows.len() => {
                    fmt_num(means.iter().sum::<f64>() / means.len() as f64)
                }
                _ => format!("{}/{} completed", means.len(), rows.len()),
            }
        };
        out.push_str(&format!(
            "| {c} | {} |\n",
            columns.map(|(_, m)| cell(m)).join(" | ")
        ));
    }
    out
}

pub fn run(args: &DemoArgs) -> anyhow::Result<()> {
    let spec = crate::cli::simulate::robot_spec(args.robot.as_deref())?;
    let model = spec.load()?;
    let urdf = spec.urdf.clone();
    println!(
        "tact demo: the robot of {} in MuJoCo",
        urdf.file().display()
    );
    println!(
        "  {} links, {} joints, moving mass {:.4} kg, {} collision shapes",
        model.link_count(),
        model.dof_count(),
        model.moving_mass(),
        model.collision_shapes().len()
    );
    // The WAM's pose of docs/robots.md's first numbers; another robot's home (the Panda's ready pose,
    // a URDF's first IK seed).
    let q0 = if spec.name == "wam" {
        vec![0.3, 0.8, -0.5, 1.57, 0.4, -0.7, 0.2]
    } else {
        spec.home.clone()
    };
    println!(
        "  holding q0 = {q0:?} rad under gravity compensation for {} s at 1 kHz",
        args.seconds
    );
    let tool = model
        .link_index(&spec.tool_link)
        .context("the robot's tool link")?;
    let r = tact::sim::hold_pose(&model, &urdf, tool, &q0, args.seconds)?;
    println!("  steps                              {}", r.steps);
    println!(
        "  |g_tact - g_MuJoCo| max            {:.2e} N·m",
        r.max_gravity_mismatch
    );
    println!(
        "  peak commanded torque              {:.3} N·m",
        r.peak_torque
    );
    println!(
        "  joint drift max                    {:.2e} rad",
        r.max_joint_drift
    );
    println!(
        "  tool drift max                     {:.2e} m",
        r.max_tool_drift
    );
    println!(
        "  tool drift with no compensation    {:.3} m",
        r.uncompensated_tool_drop
    );
    println!(
        "  simulation speed                   {:.0}x real time",
        r.real_time_factor
    );

    let started = Instant::now();
    let seeds: Vec<u64> = if args.quick { vec![1] } else { vec![1, 2, 3] };
    let threads = args.jobs.map_or_else(default_threads, |j| j as usize);
    let study = demo_study(spec, seeds.clone())?;
    println!(
        "\nclosed loop: learning the tray (6 states) and ironing (8 states) tasks from 7 synthetic \
         demonstrations per seed ({} seed{}), then {} runs",
        seeds.len(),
        if seeds.len() == 1 { "" } else { "s" },
        study.jobs().len()
    );
    let run_started = Instant::now();
    let records = study.run(None, threads, &TerminalBar::new("runs"))?;
    let run_wall = run_started.elapsed().as_secs_f64();
    let info = study.info(None);
    let made_by = if args.quick {
        "tact demo --quick"
    } else {
        "tact demo"
    };
    write_study(&args.out, &records, &info, true, made_by)?;
    let simulated: f64 = records.iter().map(|r| r.simulated_s).sum();
    println!(
        "  {} runs, {:.0} s simulated, in {:.1} s wall on {threads} worker(s)",
        records.len(),
        simulated,
        run_wall
    );
    let summary = Summary::new(&records);
    print_overview(&summary);
    print_headlines(&summary, &records);
    let table = strategy_table(&summary);
    println!(
        "\n  strategies on the tray with a user near (means over {}; closest approach: the smallest):\n",
        STRATEGY_SCENARIOS.join(", ")
    );
    for line in table.lines() {
        println!("    {line}");
    }
    let table_file = args.out.join("strategies.md");
    std::fs::write(&table_file, &table)
        .with_context(|| format!("writing {}", table_file.display()))?;
    // The thesis: the learned stiffness against the constant-stiffness frontier (docs/method.md §6.6).
    let trade_started = Instant::now();
    let settings = tact_figures::Settings {
        quick: args.quick,
        threads,
    };
    let robot = crate::cli::simulate::robot_spec(args.robot.as_deref())?;
    let points = tact_figures::tradeoff::study_points(robot, &settings)?;
    tact::study::tradeoff::write_points(&args.out, &points)?;
    println!(
        "\n  the learned stiffness against constant ones ({} s; tradeoff.md, plots/tradeoff.svg):\n",
        fmt_num(trade_started.elapsed().as_secs_f64())
    );
    for (learned, by) in tact::study::tradeoff::dominated(&points) {
        let verdict = if by.is_empty() {
            "not dominated by any constant stiffness".to_string()
        } else {
            let names: Vec<&str> = by.iter().map(|p| p.controller.as_str()).collect();
            format!("dominated by {}", names.join(", "))
        };
        println!("    {} / {}: {verdict}", learned.task, learned.controller);
    }
    println!(
        "\n  -> {} (runs.csv, runs.json, summary.csv, summary.md, plots/*.svg|png); total {:.1} s",
        args.out.display(),
        started.elapsed().as_secs_f64() + r.seconds / r.real_time_factor.max(1e-9)
    );
    Ok(())
}

/// Indices into tact-study's METRICS.
const DEV: usize = 0;
const HEAD: usize = 1;
const DONE: usize = 2;
const FINAL: usize = 3;
const ALPHA: usize = 4;
const STOPPED: usize = 5;
const RISK: usize = 6;

fn mean(
    summary: &Summary,
    task: &str,
    controller: &str,
    scenario: &str,
    metric: usize,
) -> Option<f64> {
    summary
        .row(task, controller, scenario)
        .and_then(|r| r.stats[metric])
        .map(|s| s.mean)
}

fn print_overview(summary: &Summary) {
    for task in &summary.tasks {
        println!("\n  {task}: means over seeds");
        println!(
            "    {:<18} {:<19} {:>10} {:>12} {:>11} {:>8}",
            "scenario", "controller", "dev [m]", "d_head [m]", "done [s]", "min α"
        );
        for row in summary.rows.iter().filter(|r| &r.task == task) {
            let cell = |k: usize| row.stats[k].map_or("–".to_string(), |s| fmt_num(s.mean));
            let done = if row.completed == row.runs {
                cell(DONE)
            } else {
                format!("{}/{} ran", row.completed, row.runs)
            };
            println!(
                "    {:<18} {:<19} {:>10} {:>12} {:>11} {:>8}",
                row.scenario,
                row.controller,
                cell(DEV),
                cell(HEAD),
                done,
                cell(ALPHA)
            );
        }
    }
}

fn print_headlines(summary: &Summary, records: &[RunRecord]) {
    println!("\n  headline comparisons (mean max deviation from the undisturbed path):");
    let ratio = |a: Option<f64>, b: Option<f64>| match (a, b) {
        (Some(a), Some(b)) if b > 0.0 => format!("{:.1}x", a / b),
        _ => "–".into(),
    };
    let m = |v: Option<f64>| v.map_or("–".into(), fmt_num);
    for c in &summary.controllers {
        let early = mean(summary, "tray", c, "early-inattentive", DEV);
        let late = mean(summary, "tray", c, "late-inattentive", DEV);
        let attentive = mean(summary, "tray", c, "early-attentive", DEV);
        let a_none = mean(summary, "tray", c, "none", ALPHA);
        let a_user = mean(summary, "tray", c, "early-inattentive", ALPHA);
        let parallel = mean(summary, "ironing", c, "push-parallel", DEV);
        let vertical = mean(summary, "ironing", c, "push-vertical", DEV);
        println!("    {c}:");
        println!(
            "      tray, user early vs late (inattentive)       {} vs {} m ({})",
            m(early),
            m(late),
            ratio(early, late)
        );
        println!(
            "      tray, early user looking away vs watching   {} vs {} m ({})",
            m(early),
            m(attentive),
            ratio(early, attentive)
        );
        println!(
            "      tray, min phase rate α near the user        {} vs {} 1/s undisturbed",
            m(a_user),
            m(a_none)
        );
        if parallel.is_some() {
            println!(
                "      ironing, push parallel vs vertical          {} vs {} m ({})",
                m(parallel),
                m(vertical),
                ratio(parallel, vertical)
            );
        }
        if let Some(row) = summary.row("tray", c, "tracking-dropout") {
            println!(
                "      tray, tracking dropout                      completed {}/{} (at {} s; undisturbed {} s)",
                row.completed,
                row.runs,
                m(row.stats[DONE].map(|s| s.mean)),
                m(mean(summary, "tray", c, "none", DONE))
            );
        }
        let closest = summary
            .rows
            .iter()
            .filter(|r| {
                &r.controller == c && r.scenario != "none" && !r.scenario.starts_with("push")
            })
            .filter_map(|r| r.stats[HEAD].map(|s| (s.min, r.task.clone(), r.scenario.clone())))
            .min_by(|a, b| a.0.total_cmp(&b.0));
        if let Some((d, task, scenario)) = closest {
            println!(
                "      closest the head came (intrusions)           {} m ({task}, {scenario})",
                fmt_num(d)
            );
        }
        let (sim, wall) = records
            .iter()
            .filter(|r| &r.controller == c)
            .fold((0.0, 0.0), |(s, w), r| (s + r.simulated_s, w + r.wall_s));
        if wall > 0.0 {
            println!(
                "      simulation speed                            {:.0}x real time per run",
                sim / wall
            );
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use tact::study::summary::METRICS;

    #[test]
    fn the_metric_indices_name_their_metrics() {
        for (k, key) in [
            (DEV, "max_deviation_m"),
            (HEAD, "min_head_distance_m"),
            (DONE, "completion_time_s"),
            (FINAL, "final_error_m"),
            (ALPHA, "min_phase_rate"),
            (STOPPED, "stopped_s"),
            (RISK, "risk_integral_s"),
        ] {
            assert_eq!(METRICS[k].key, key);
        }
    }
}
