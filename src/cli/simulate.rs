//! `tact simulate`: one closed-loop run of a task under a controller and a scenario, in MuJoCo at the
//! control rate (`--rate`, 1 kHz by default; docs/method.md §6). It runs the undisturbed `none` run of the same task, controller and seed first
//! (the scenario places the head relative to its path, and `max_deviation_m` is measured from it), then
//! the scenario, and writes `metrics.json` and the per-step `log.csv`.
use std::fs;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Instant;

use anyhow::{Context, bail};
use clap::builder::PossibleValuesParser;
use clap::{Args, ValueEnum};
use serde::Serialize;
use tact::robot::RobotModel;
use tact::sim::controllers::{ControllerKind, ControllerOptions, build_controller};
use tact::sim::metrics::Metrics;
use tact::sim::mocap::MocapSettings;
use tact::sim::run::{DEFAULT_RATE, RATES, RunResult, RunSettings, TaskSetup, run_in_scene};
use tact::sim::scenario::{Gaze, PushDirection, SCENARIO_NAMES, Scenario, ScenarioPlan};
use tact::sim::scene::{Scene, build_scene};
use tact::skill::{SkillModel, Task};

/// A task of the paper.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, ValueEnum)]
pub enum TaskName {
    /// Carry a tray from the robot's left to a table at its right, level (6 states).
    Tray,
    /// Iron a napkin on a table (8 states).
    Ironing,
}

impl TaskName {
    pub fn task(self) -> Task {
        match self {
            TaskName::Tray => Task::Tray,
            TaskName::Ironing => Task::Ironing,
        }
    }
    pub fn name(self) -> &'static str {
        match self {
            TaskName::Tray => "tray",
            TaskName::Ironing => "ironing",
        }
    }
}

/// A control mode.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, ValueEnum)]
pub enum ControllerName {
    /// Mode (a): the paper's force superposition through inverse dynamics.
    Superposition,
    /// Mode (b): prioritised torque QPs, strict priorities.
    QpStrict,
    /// Mode (b): prioritised torque QPs, weighted priorities.
    QpWeighted,
}

impl ControllerName {
    pub fn kind(self) -> ControllerKind {
        match self {
            ControllerName::Superposition => ControllerKind::Superposition,
            ControllerName::QpStrict => ControllerKind::QpStrict,
            ControllerName::QpWeighted => ControllerKind::QpWeighted,
        }
    }
}

/// Where the user looks.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum GazeArg {
    /// At the robot's path (attentive).
    Toward,
    /// Away from it (inattentive).
    Away,
}

/// Direction of the push at the tool.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum PushDirArg {
    /// In the table plane (world y).
    Parallel,
    /// Vertical, upward.
    Vertical,
}

/// The scenario names the commands accept: the library's presets, and `push-parallel` and
/// `push-vertical` (the `push` preset in each direction, for studies that compare them).
pub fn scenario_names() -> Vec<&'static str> {
    let mut names = SCENARIO_NAMES.to_vec();
    names.extend(["push-parallel", "push-vertical"]);
    names
}

/// A scenario preset by one of [`scenario_names`].
pub fn scenario_preset(name: &str) -> Option<Scenario> {
    let push = |direction| match Scenario::preset("push") {
        Some(Scenario::Push { force, .. }) => Some(Scenario::Push { force, direction }),
        _ => None,
    };
    match name {
        "push-parallel" => push(PushDirection::Parallel),
        "push-vertical" => push(PushDirection::Vertical),
        other => Scenario::preset(other),
    }
}

/// The scenario flags of `tact simulate`, each overriding the preset's value.
#[derive(Args, Clone, Debug, Default)]
pub struct ScenarioFlags {
    /// intrude: phase fraction of the movement at which the head stands beside the path, in [0, 1].
    #[arg(long, value_name = "F", allow_negative_numbers = true)]
    pub head_at: Option<f64>,
    /// intrude, walk-through: horizontal distance of the head from the path \[m\], in [0, 3].
    #[arg(long, value_name = "M", allow_negative_numbers = true)]
    pub head_offset: Option<f64>,
    /// intrude, walk-through: where the user looks.
    #[arg(long, value_enum)]
    pub gaze: Option<GazeArg>,
    /// push: the force at the tool \[N\], in [0, 200].
    #[arg(long, value_name = "N", allow_negative_numbers = true)]
    pub push_force: Option<f64>,
    /// push: its direction.
    #[arg(long, value_enum, value_name = "DIR")]
    pub push_dir: Option<PushDirArg>,
    /// tracking-dropout: when the motion capture loses the head, as a fraction of the movement, in [0, 1].
    #[arg(long, value_name = "F", allow_negative_numbers = true)]
    pub dropout_start: Option<f64>,
    /// tracking-dropout: for how long, as a fraction of the movement, in [0, 1].
    #[arg(long, value_name = "F", allow_negative_numbers = true)]
    pub dropout_duration: Option<f64>,
}

impl ScenarioFlags {
    fn given(&self) -> Vec<&'static str> {
        let mut g = Vec::new();
        let mut note = |set: bool, name| {
            if set {
                g.push(name);
            }
        };
        note(self.head_at.is_some(), "--head-at");
        note(self.head_offset.is_some(), "--head-offset");
        note(self.gaze.is_some(), "--gaze");
        note(self.push_force.is_some(), "--push-force");
        note(self.push_dir.is_some(), "--push-dir");
        note(self.dropout_start.is_some(), "--dropout-start");
        note(self.dropout_duration.is_some(), "--dropout-duration");
        g
    }
}

/// The flags that apply to a scenario.
fn flags_of(s: &Scenario) -> &'static [&'static str] {
    match s {
        Scenario::None => &[],
        Scenario::Intrude { .. } => &["--head-at", "--head-offset", "--gaze"],
        Scenario::WalkThrough { .. } => &["--head-offset", "--gaze"],
        Scenario::Push { .. } => &["--push-force", "--push-dir"],
        Scenario::TrackingDropout { .. } => &["--dropout-start", "--dropout-duration"],
    }
}

/// The preset `name` with `flags` applied; refuses flags that do not apply and values out of range.
pub fn resolve_scenario(name: &str, flags: &ScenarioFlags) -> anyhow::Result<Scenario> {
    let Some(mut s) = scenario_preset(name) else {
        bail!(
            "unknown scenario `{name}`; valid scenarios: {}",
            scenario_names().join(", ")
        );
    };
    let allowed = flags_of(&s);
    for flag in flags.given() {
        if !allowed.contains(&flag) {
            if allowed.is_empty() {
                bail!("{flag} does not apply to scenario `{name}`, which takes no scenario flags");
            }
            bail!(
                "{flag} does not apply to scenario `{name}`; its flags are {}",
                allowed.join(", ")
            );
        }
    }
    let gaze = flags.gaze.map(|g| match g {
        GazeArg::Toward => Gaze::Toward,
        GazeArg::Away => Gaze::Away,
    });
    match &mut s {
        Scenario::None => {}
        Scenario::Intrude {
            head_at,
            head_offset,
            gaze: g,
        } => {
            *head_at = flags.head_at.unwrap_or(*head_at);
            *head_offset = flags.head_offset.unwrap_or(*head_offset);
            *g = gaze.unwrap_or(*g);
        }
        Scenario::WalkThrough {
            head_offset,
            gaze: g,
        } => {
            *head_offset = flags.head_offset.unwrap_or(*head_offset);
            *g = gaze.unwrap_or(*g);
        }
        Scenario::Push { force, direction } => {
            *force = flags.push_force.unwrap_or(*force);
            if let Some(d) = flags.push_dir {
                *direction = match d {
                    PushDirArg::Parallel => PushDirection::Parallel,
                    PushDirArg::Vertical => PushDirection::Vertical,
                };
            }
        }
        Scenario::TrackingDropout { start, duration } => {
            *start = flags.dropout_start.unwrap_or(*start);
            *duration = flags.dropout_duration.unwrap_or(*duration);
        }
    }
    s.validate()
        .map_err(|e| anyhow::anyhow!("scenario `{name}`: {e}"))?;
    Ok(s)
}

/// `--latency`: seconds in [0, 1].
pub fn parse_latency(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if (0.0..=1.0).contains(&v) => Ok(v),
        _ => Err(format!(
            "`{s}` is not a latency in seconds in [0, 1] (the default is 0.02)"
        )),
    }
}

/// `--rate`: a control rate in Hz within tact-sim's range, [100, 10000].
pub fn parse_rate(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if RATES.contains(&v) => Ok(v),
        _ => Err(format!(
            "`{s}` is not a control rate in Hz in [{}, {}] (the default is {DEFAULT_RATE})",
            RATES.start(),
            RATES.end()
        )),
    }
}

#[derive(Args)]
pub struct SimulateArgs {
    /// The task.
    #[arg(long, value_enum)]
    pub task: TaskName,
    /// The control mode.
    #[arg(long, value_enum)]
    pub controller: ControllerName,
    /// The scenario: a preset, whose values the scenario flags override.
    #[arg(long, value_parser = PossibleValuesParser::new(scenario_names()))]
    pub scenario: String,
    #[command(flatten)]
    pub flags: ScenarioFlags,
    /// Mode (b) only: enforce the distance barrier d ≥ d_min.
    #[arg(long)]
    pub barrier: bool,
    /// Seed of the synthetic demonstrations and of the motion capture's jitter.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// A learned skill (JSON from `tact learn`) instead of learning from 7 synthetic demonstrations.
    #[arg(long, value_name = "MODEL.json")]
    pub model: Option<PathBuf>,
    /// Motion-capture latency \[s\], in [0, 1].
    #[arg(long, default_value_t = MocapSettings::default().latency, allow_negative_numbers = true,
          value_parser = parse_latency)]
    pub latency: f64,
    /// Control rate \[Hz\], in [100, 10000]: the controller's period and MuJoCo's step are both 1/HZ.
    #[arg(long, value_name = "HZ", default_value_t = DEFAULT_RATE, allow_negative_numbers = true,
          value_parser = parse_rate)]
    pub rate: f64,
    /// Output folder: metrics.json and log.csv.
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
}

/// The WAM of `models/wam7.urdf`.
pub fn wam() -> anyhow::Result<Arc<RobotModel>> {
    Ok(Arc::new(tact::robot::wam::model()?))
}

/// The task learned from 7 synthetic demonstrations of `seed`, or from `model`, controlled and simulated
/// at `rate` Hz.
pub fn task_setup(
    robot: &Arc<RobotModel>,
    task: TaskName,
    seed: u64,
    model: Option<&Path>,
    rate: f64,
) -> anyhow::Result<TaskSetup> {
    let setup = match model {
        None => TaskSetup::synthetic(Arc::clone(robot), task.task(), 7, seed)
            .with_context(|| format!("learning the {} task (seed {seed})", task.name()))?,
        Some(path) => {
            let skill = SkillModel::load(path)
                .with_context(|| format!("loading the skill {}", path.display()))?;
            TaskSetup::from_skill(Arc::clone(robot), task.task(), Arc::new(skill))
                .with_context(|| format!("placing the skill {} on the WAM", path.display()))?
        }
    };
    Ok(setup.with_rate(rate)?)
}

/// The scene of a task.
pub fn task_scene(setup: &TaskSetup) -> anyhow::Result<Scene> {
    Ok(build_scene(&setup.robot, &setup.scene)?)
}

/// A controller's label: its name, `+barrier` when the barrier is on.
pub fn controller_label(kind: ControllerKind, barrier: bool) -> String {
    if barrier {
        format!("{}+barrier", kind.name())
    } else {
        kind.name().to_string()
    }
}

/// The scenario run of one task, controller and seed, and its wall time.
pub struct Pair {
    pub run: RunResult,
    pub wall_s: f64,
}

/// Runs `scenario` after the undisturbed reference.
pub fn run_pair(
    scene: &Scene,
    setup: &TaskSetup,
    kind: ControllerKind,
    options: &ControllerOptions,
    scenario: Scenario,
    settings: &RunSettings,
) -> anyhow::Result<Pair> {
    let mut controller = build_controller(kind, setup, options)?;
    let duration = setup.duration();
    let started = Instant::now();
    let reference = run_in_scene(
        scene,
        setup,
        controller.as_mut(),
        &ScenarioPlan::new(Scenario::None, duration, &[]),
        None,
        settings,
    )
    .context("the undisturbed run")?;
    if scenario == Scenario::None {
        return Ok(Pair {
            run: reference,
            wall_s: started.elapsed().as_secs_f64(),
        });
    }
    let started = Instant::now();
    let plan = ScenarioPlan::new(scenario, duration, &reference.tool_path);
    let run = run_in_scene(
        scene,
        setup,
        controller.as_mut(),
        &plan,
        Some(&reference.tool_path),
        settings,
    )
    .with_context(|| format!("the {} run", scenario.name()))?;
    Ok(Pair {
        run,
        wall_s: started.elapsed().as_secs_f64(),
    })
}

/// The scenario's parameters as JSON, without its name.
pub fn scenario_parameters(s: &Scenario) -> serde_json::Value {
    let mut v = serde_json::to_value(s).unwrap_or(serde_json::Value::Null);
    if let Some(map) = v.as_object_mut() {
        map.remove("name");
    }
    v
}

/// `metrics.json`.
#[derive(Serialize)]
struct MetricsFile<'a> {
    task: &'static str,
    controller: &'static str,
    barrier: bool,
    scenario: &'a str,
    scenario_kind: &'static str,
    parameters: serde_json::Value,
    seed: u64,
    /// The skill file, or `null` for 7 synthetic demonstrations of `seed`.
    model: Option<String>,
    latency_s: f64,
    /// The control rate \[Hz\]: the controller's period and MuJoCo's step are 1/rate.
    rate_hz: f64,
    nominal_duration_s: f64,
    simulated_s: f64,
    wall_s: f64,
    real_time_factor: f64,
    mode_fields: &'a [&'static str],
    #[serde(flatten)]
    metrics: &'a Metrics,
}

/// Writes the per-step log.
pub fn write_log(path: &Path, result: &RunResult) -> anyhow::Result<()> {
    let file = fs::File::create(path).with_context(|| format!("creating {}", path.display()))?;
    let mut w = BufWriter::new(file);
    let mut header = vec![
        "t",
        "phase_time",
        "r",
        "alpha",
        "d",
        "tool_x",
        "tool_y",
        "tool_z",
        "xo_x",
        "xo_y",
        "xo_z",
        "head_x",
        "head_y",
        "head_z",
        "tau1",
        "tau2",
        "tau3",
        "tau4",
        "tau5",
        "tau6",
        "tau7",
    ];
    header.extend(result.mode_fields.iter().copied());
    writeln!(w, "{}", header.join(","))?;
    for row in &result.log {
        let mut first = true;
        let fields = [
            row.t,
            row.phase_time,
            row.risk,
            row.phase_rate,
            row.distance,
        ]
        .into_iter()
        .chain(row.tool)
        .chain(row.closest_point)
        .chain(row.head)
        .chain(row.tau.iter().copied())
        .chain(row.mode.iter().copied());
        for v in fields {
            if !first {
                w.write_all(b",")?;
            }
            first = false;
            write!(w, "{v}")?;
        }
        w.write_all(b"\n")?;
    }
    w.flush()
        .with_context(|| format!("writing {}", path.display()))?;
    Ok(())
}

/// `tact simulate`.
pub fn run(args: &SimulateArgs) -> anyhow::Result<()> {
    let scenario = resolve_scenario(&args.scenario, &args.flags)?;
    let kind = args.controller.kind();
    if args.barrier && kind == ControllerKind::Superposition {
        bail!("--barrier applies to the mode (b) controllers only: qp-strict, qp-weighted");
    }
    let robot = wam()?;
    let setup = task_setup(
        &robot,
        args.task,
        args.seed,
        args.model.as_deref(),
        args.rate,
    )?;
    let scene = task_scene(&setup)?;
    let settings = RunSettings {
        mocap: MocapSettings {
            latency: args.latency,
            ..MocapSettings::default()
        },
        seed: args.seed,
        ..RunSettings::default()
    };
    let options = ControllerOptions {
        barrier: args.barrier,
        ..ControllerOptions::default()
    };
    let pair = run_pair(&scene, &setup, kind, &options, scenario, &settings)?;
    let m = &pair.run.metrics;
    let simulated = m.steps as f64 * setup.scene.timestep;
    fs::create_dir_all(&args.out).with_context(|| format!("creating {}", args.out.display()))?;
    let label = controller_label(kind, args.barrier);
    let file = MetricsFile {
        task: args.task.name(),
        controller: kind.name(),
        barrier: args.barrier,
        scenario: &args.scenario,
        scenario_kind: scenario.name(),
        parameters: scenario_parameters(&scenario),
        seed: args.seed,
        model: args.model.as_ref().map(|p| p.display().to_string()),
        latency_s: args.latency,
        rate_hz: args.rate,
        nominal_duration_s: setup.duration(),
        simulated_s: simulated,
        wall_s: pair.wall_s,
        real_time_factor: simulated / pair.wall_s.max(1e-9),
        mode_fields: &pair.run.mode_fields,
        metrics: m,
    };
    let metrics_path = args.out.join("metrics.json");
    fs::write(&metrics_path, serde_json::to_string_pretty(&file)? + "\n")
        .with_context(|| format!("writing {}", metrics_path.display()))?;
    write_log(&args.out.join("log.csv"), &pair.run)?;

    println!(
        "{} / {label} / {} (seed {}, {} Hz): {:.2} s simulated in {:.2} s wall ({:.0}x real time)",
        args.task.name(),
        args.scenario,
        args.seed,
        args.rate,
        simulated,
        pair.wall_s,
        file.real_time_factor
    );
    print_metrics(m);
    println!(
        "  -> {} and {} ({} steps)",
        metrics_path.display(),
        args.out.join("log.csv").display(),
        pair.run.log.len()
    );
    Ok(())
}

fn print_metrics(m: &Metrics) {
    let completion = match m.completion_time_s {
        Some(t) => format!("{t:.3} s"),
        None => "did not complete".into(),
    };
    println!("  completion time       {completion}");
    println!("  min head distance     {:.3} m", m.min_head_distance_m);
    println!("  max deviation         {:.4} m", m.max_deviation_m);
    println!("  final error           {:.4} m", m.final_error_m);
    println!("  min phase rate α      {:.3} 1/s", m.min_phase_rate);
    println!("  risk integral ∫r dt   {:.3} s", m.risk_integral_s);
    println!("  peak torque           {:.2} N·m", m.peak_torque_nm);
    println!(
        "  fallbacks             {}   saturated steps {}",
        m.fallbacks, m.saturated_steps
    );
    println!(
        "  cycle time            p50 {:.1} µs, p99 {:.1} µs, max {:.1} µs",
        m.cycle_us.p50, m.cycle_us.p99, m.cycle_us.max
    );
}
