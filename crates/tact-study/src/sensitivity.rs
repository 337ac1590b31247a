//! The sensitivity of the paper's claims to the design choices (docs/method.md §7): one choice varied at a
//! time around the defaults, every other at its default, and at each value the margin of claims 4, 5, 6 and 7
//! under both modes on the presets' set-up (the tray's intrusions early at 25 % and late at 80 %, 0.3 m from
//! the path; the ironing pushed with 10 and 20 N).
//!
//! A claim's margin is the ratio of its measure to the claim's threshold (≥ 1: it holds): claim 4 the
//! early/late deviation over 2, claim 5 the smaller away/watching ratio over 5, claim 6 the smallest of its
//! three margins (α_max·0.6 over the lowest α, the delay over 0.5 s, 2 cm over the final error), claim 7
//! the smaller parallel/vertical ratio over 1.5, and 0 where a parallel push leaves the ironing (a run that
//! leaves the task is no evidence).
use std::sync::Arc;

use serde::Serialize;
use tact_sim::RobotSpec;
use tact_sim::controllers::{ControllerKind, ControllerOptions, build_controller};
use tact_sim::run::{RunResult, RunSettings, TaskSetup};
use tact_sim::scenario::{Gaze, PushDirection, Scenario};
use tact_skill::{LearnParams, Task, learn, synthetic};

use crate::error::{Result, StudyError};
use crate::paired::{Disturbance, Reference};
use crate::parallel::{Progress, parallel_map};

/// A design choice the study varies.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Choice {
    /// ρ_rel, the regularisation relative to the data's scale (§1.7).
    RegRel,
    /// κ_max/κ_min, with κ_max at the robot's sized value (§5.3).
    RangeRatio,
    /// σ_ω, the gaze's standard deviation in the risk \[rad\] (§2.2).
    SigmaGaze,
    /// Mode (b)'s safety activation: the risk above which the safety level acts (§4.3).
    Activation,
    /// κ^V, the damping of the reproduction (§1.4, §1.12, §5.4) \[s⁻¹\].
    Damping,
    /// The number of demonstrations.
    Demonstrations,
    /// The seed of the demonstrations and of the motion capture's jitter.
    Seed,
}

/// Every choice, in table order, with its name for `--vary`.
pub const CHOICES: &[(Choice, &str)] = &[
    (Choice::RegRel, "reg-rel"),
    (Choice::RangeRatio, "range-ratio"),
    (Choice::SigmaGaze, "sigma-gaze"),
    (Choice::Activation, "activation"),
    (Choice::Damping, "kv"),
    (Choice::Demonstrations, "demos"),
    (Choice::Seed, "seed"),
];

impl Choice {
    /// Its name (`reg-rel`, …).
    pub fn name(self) -> &'static str {
        CHOICES
            .iter()
            .find(|(c, _)| *c == self)
            .map_or("?", |(_, n)| n)
    }

    /// A choice by name.
    pub fn parse(name: &str) -> Option<Self> {
        CHOICES.iter().find(|(_, n)| *n == name).map(|(c, _)| *c)
    }

    /// The default value on `robot`.
    pub fn default_value(self, robot: &RobotSpec) -> f64 {
        let learn = LearnParams::default();
        match self {
            Choice::RegRel => learn.reg,
            Choice::RangeRatio => robot.sizing.stiffness_max / robot.sizing.stiffness_min,
            Choice::SigmaGaze => tact_risk::RiskParams::default().sigma_gaze,
            Choice::Activation => {
                tact_control::prioritized::PrioritizedParams::default()
                    .qp
                    .safety_activation
            }
            Choice::Damping => learn.kv,
            Choice::Demonstrations => synthetic::DEFAULT_COUNT as f64,
            Choice::Seed => 1.0,
        }
    }

    /// The values the default sweep tries: two below and two above the default, fixed before any was
    /// measured (a factor of about 3 and 10 for ρ_rel, 1/3 to 2 for the others).
    pub fn sweep(self, robot: &RobotSpec) -> Vec<f64> {
        let d = self.default_value(robot);
        match self {
            Choice::RegRel => vec![d / 10.0, d / 3.0, d * 3.0, d * 10.0],
            Choice::Demonstrations => vec![3.0, 5.0, 10.0, 15.0],
            Choice::Seed => vec![2.0, 3.0, 4.0, 5.0],
            _ => vec![d / 3.0, d * 2.0 / 3.0, d * 1.5, d * 2.0],
        }
    }
}

/// One configuration: every choice at its default but `choice`, which is at `value`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Variation {
    pub choice: Choice,
    pub value: f64,
    /// Whether `value` is the default.
    pub is_default: bool,
}

/// The margins of the claims at one configuration, per mode (mode (a), then mode (b) strict).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Margins {
    pub choice: &'static str,
    pub value: f64,
    pub is_default: bool,
    pub claim4_a: f64,
    pub claim4_b: f64,
    pub claim5_a: f64,
    pub claim5_b: f64,
    pub claim6_a: f64,
    pub claim6_b: f64,
    pub claim7_a: f64,
    pub claim7_b: f64,
    /// Mode (b) cycles that fell back to mode (a)'s torque over the configuration's runs.
    pub fallbacks: u64,
}

impl Margins {
    /// The margins in table order, with their column names.
    pub fn columns(&self) -> [(&'static str, f64); 8] {
        [
            ("claim 4 (a)", self.claim4_a),
            ("claim 4 (b)", self.claim4_b),
            ("claim 5 (a)", self.claim5_a),
            ("claim 5 (b)", self.claim5_b),
            ("claim 6 (a)", self.claim6_a),
            ("claim 6 (b)", self.claim6_b),
            ("claim 7 (a)", self.claim7_a),
            ("claim 7 (b)", self.claim7_b),
        ]
    }

    /// Whether every claim holds under both modes.
    pub fn all_hold(&self) -> bool {
        self.columns().iter().all(|(_, m)| *m >= 1.0)
    }
}

/// The configurations of a sensitivity study of `choices` on `robot`: the defaults once, then each choice
/// at each value of its sweep (or of `values`, when given for it).
pub fn variations(robot: &RobotSpec, choices: &[(Choice, Option<Vec<f64>>)]) -> Vec<Variation> {
    let mut out = vec![Variation {
        choice: Choice::Seed,
        value: 1.0,
        is_default: true,
    }];
    for (choice, values) in choices {
        let values = values.clone().unwrap_or_else(|| choice.sweep(robot));
        let d = choice.default_value(robot);
        out.extend(
            values
                .into_iter()
                .filter(|v| *v != d)
                .map(|value| Variation {
                    choice: *choice,
                    value,
                    is_default: false,
                }),
        );
    }
    out
}

/// The task `task` learned and placed on `robot` under `v`.
fn setup(robot: &RobotSpec, task: Task, v: &Variation) -> Result<TaskSetup> {
    let mut params = tact_sim::run::learn_params_for(&robot.sizing, task.paper_states());
    let mut count = synthetic::DEFAULT_COUNT;
    let mut seed = 1;
    match v.choice {
        _ if v.is_default => {}
        Choice::RegRel => params.reg = v.value,
        Choice::RangeRatio => params.kp_min = params.kp_max / v.value,
        Choice::Damping => params.kv = v.value,
        Choice::Demonstrations => count = v.value.round() as usize,
        Choice::Seed => seed = v.value.round() as u64,
        Choice::SigmaGaze | Choice::Activation => {}
    }
    let demos = synthetic::generate(task, count, seed).map_err(|e| StudyError::Sensitivity {
        message: format!("{} = {}: the demonstrations: {e}", v.choice.name(), v.value),
    })?;
    let skill = learn(&demos, &params).map_err(|e| StudyError::Sensitivity {
        message: format!("{} = {}: learning: {e}", v.choice.name(), v.value),
    })?;
    Ok(TaskSetup::from_skill_for(robot, task, Arc::new(skill))?)
}

/// The controller options of `v`.
fn options(v: &Variation) -> ControllerOptions {
    let mut o = ControllerOptions::default();
    if !v.is_default {
        match v.choice {
            Choice::SigmaGaze => o.sigma_gaze = Some(v.value),
            Choice::Activation => o.safety_activation = Some(v.value),
            _ => {}
        }
    }
    o
}

/// The margins of one mode at one configuration (its `tray` and `ironing` learned and placed by
/// [`setup`]), and its fallbacks.
fn margins_of_mode(
    tray: &TaskSetup,
    ironing: &TaskSetup,
    v: &Variation,
    kind: ControllerKind,
) -> Result<([f64; 4], u64)> {
    let seed = if v.choice == Choice::Seed && !v.is_default {
        v.value.round() as u64
    } else {
        1
    };
    let settings = RunSettings {
        seed,
        keep_log: false,
        ..RunSettings::default()
    };
    let opts = options(v);
    let mut fallbacks = 0;
    let mut run_all = |setup: &TaskSetup, disturbances: &[Disturbance]| -> Result<Vec<RunResult>> {
        let scene = setup.build_scene()?;
        let mut c = build_controller(kind, setup, &opts)?;
        let reference = Reference::run(&scene, setup, c.as_mut(), &settings)?;
        disturbances
            .iter()
            .map(|d| {
                let r = reference
                    .disturbed(&scene, setup, c.as_mut(), d, &settings)?
                    .run;
                fallbacks += r.metrics.fallbacks;
                Ok(r)
            })
            .chain(std::iter::once(Ok(reference.result().clone())))
            .collect()
    };
    let intrude = |head_at, gaze| {
        Disturbance::from(Scenario::Intrude {
            head_at,
            head_offset: tact_sim::scenario::DEFAULT_OFFSET,
            gaze,
        })
    };
    let (early, late) = (tact_sim::scenario::EARLY, tact_sim::scenario::LATE);
    let runs = run_all(
        tray,
        &[
            intrude(early, Gaze::Away),
            intrude(late, Gaze::Away),
            intrude(early, Gaze::Toward),
            intrude(late, Gaze::Toward),
        ],
    )?;
    let dev = |i: usize| runs[i].metrics.max_deviation_m;
    let claim4 = dev(0) / dev(1) / 2.0;
    let claim5 = (dev(0) / dev(2)).min(dev(1) / dev(3)) / 5.0;
    let early_away = &runs[0].metrics;
    let undisturbed = runs[4].metrics.completion_time_s.unwrap_or(f64::INFINITY);
    let alpha_max = tact_risk::RiskParams::default().max_phase_rate;
    let claim6 = (0.6 * alpha_max / early_away.min_phase_rate.max(1e-12))
        .min(
            early_away
                .completion_time_s
                .map_or(0.0, |d| (d - undisturbed) / 0.5),
        )
        .min(0.02 / early_away.final_error_m.max(1e-12));
    let push = |force, direction| Disturbance::from(Scenario::Push { force, direction });
    let runs = run_all(
        ironing,
        &[
            push(10.0, PushDirection::Parallel),
            push(10.0, PushDirection::Vertical),
            push(20.0, PushDirection::Parallel),
            push(20.0, PushDirection::Vertical),
        ],
    )?;
    let claim7 = [(0, 1), (2, 3)]
        .iter()
        .map(|&(p, q)| {
            let (parallel, vertical) = (&runs[p].metrics, &runs[q].metrics);
            if parallel.quality.task_success {
                parallel.max_deviation_m / vertical.max_deviation_m / 1.5
            } else {
                0.0
            }
        })
        .fold(f64::INFINITY, f64::min);
    Ok(([claim4, claim5, claim6, claim7], fallbacks))
}

/// The margins at `v`, both modes.
pub fn margins(robot: &RobotSpec, v: &Variation) -> Result<Margins> {
    let (tray, ironing) = (
        setup(robot, Task::Tray, v)?,
        setup(robot, Task::Ironing, v)?,
    );
    let (a, _) = margins_of_mode(&tray, &ironing, v, ControllerKind::Superposition)?;
    let (b, fallbacks) = margins_of_mode(&tray, &ironing, v, ControllerKind::QpStrict)?;
    Ok(Margins {
        choice: if v.is_default {
            "defaults"
        } else {
            v.choice.name()
        },
        value: v.value,
        is_default: v.is_default,
        claim4_a: a[0],
        claim4_b: b[0],
        claim5_a: a[1],
        claim5_b: b[1],
        claim6_a: a[2],
        claim6_b: b[2],
        claim7_a: a[3],
        claim7_b: b[3],
        fallbacks,
    })
}

/// Every configuration of `variations`, on `threads` workers, in order.
pub fn run(
    robot: &RobotSpec,
    variations: &[Variation],
    threads: usize,
    progress: &dyn Progress,
) -> Result<Vec<Margins>> {
    progress.add(variations.len() as u64);
    let out = parallel_map(variations, threads, progress, |v| margins(robot, v));
    progress.finish();
    out
}

/// The table as Markdown: a row per configuration, each margin with a mark where it fails, and per choice
/// where the default sits within the values at which every claim holds.
pub fn markdown(rows: &[Margins]) -> String {
    use std::fmt::Write as _;
    let mut md = String::from("| choice | value |");
    let columns = rows.first().map(Margins::columns);
    if let Some(cols) = &columns {
        for (name, _) in cols {
            let _ = write!(md, " {name} |");
        }
    }
    md.push_str(" fallbacks |\n| --- | ---: |");
    for _ in columns.iter().flatten() {
        md.push_str(" ---: |");
    }
    md.push_str(" ---: |\n");
    for r in rows {
        let _ = write!(
            md,
            "| {} | {} |",
            r.choice,
            crate::summary::fmt_num(r.value)
        );
        for (_, m) in r.columns() {
            if m >= 1.0 {
                let _ = write!(md, " {m:.2} |");
            } else {
                let _ = write!(md, " **{m:.2}** ✗ |");
            }
        }
        let _ = writeln!(md, " {} |", r.fallbacks);
    }
    md
}

/// Writes `sensitivity.csv` and `sensitivity.md` into `out`; returns the files.
pub fn write(
    out: &std::path::Path,
    rows: &[Margins],
    made_by: &str,
) -> Result<Vec<std::path::PathBuf>> {
    std::fs::create_dir_all(out).map_err(StudyError::io(out))?;
    let csv_path = out.join("sensitivity.csv");
    let mut w = csv::Writer::from_path(&csv_path).map_err(StudyError::csv(&csv_path, None))?;
    for r in rows {
        w.serialize(r).map_err(StudyError::csv(&csv_path, None))?;
    }
    w.flush().map_err(StudyError::io(&csv_path))?;
    let md_path = out.join("sensitivity.md");
    let text = format!(
        "# Sensitivity of the claims to the design choices\n\nMade by `{made_by}`. Each row varies one \
         choice, every other at its default; each cell is a claim's measure over its threshold (≥ 1 holds; \
         claim 7 is 0 where a parallel push leaves the ironing).\n\n{}",
        markdown(rows)
    );
    std::fs::write(&md_path, text).map_err(StudyError::io(&md_path))?;
    Ok(vec![csv_path, md_path])
}
