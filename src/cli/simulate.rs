//! `tact simulate`: one closed-loop run of a task under a controller and a scenario, in MuJoCo at the
//! control rate (`--rate`, 1 kHz by default; docs/method.md §6), through [`tact::study::run_paired`]:
//! the undisturbed run of the same task, controller and seed first, then the scenario on its path. It
//! writes `metrics.json` and the per-step `log.csv`.
use std::fs;
use std::path::{Path, PathBuf};

use anyhow::{Context, bail};
use clap::{Args, ValueEnum};
use tact::sim::RobotSpec;
use tact::sim::controllers::{ControllerKind, ControllerOptions};
use tact::sim::metrics::Metrics;
use tact::sim::mocap::MocapSettings;
use tact::sim::run::{DEFAULT_RATE, RATES, RunSettings};
use tact::skill::Task;
use tact::study::report::{RunDescription, RunReport, write_log};
use tact::study::{NamedScenario, ScenarioOverrides, StudyController, run_paired, scenarios};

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
}

/// A controller by name; the `+barrier` variants are mode (b) with the distance barrier on.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum ControllerArg {
    /// Mode (a): force superposition.
    Superposition,
    /// Mode (b), strict priorities.
    QpStrict,
    /// Mode (b), weighted priorities.
    QpWeighted,
    /// Mode (b), strict priorities, with the barrier d ≥ d_min.
    #[value(name = "qp-strict+barrier")]
    QpStrictBarrier,
    /// Mode (b), weighted priorities, with the barrier d ≥ d_min.
    #[value(name = "qp-weighted+barrier")]
    QpWeightedBarrier,
    /// Baseline: mode (a) with one constant stiffness (`--stiffness`), no learning.
    Impedance,
    /// Baseline: the paper's repulsion and slow-down with a risk from distance alone (no gaze).
    DistanceOnly,
    /// Baseline: speed and separation monitoring after ISO/TS 15066.
    Ssm,
    /// Baseline: the task alone, no safety.
    TaskOnly,
}

impl ControllerArg {
    /// The controller; `barrier` turns the barrier on for mode (b).
    pub fn controller(self, barrier: bool, strategy: &StrategyFlags) -> StudyController {
        let (kind, own) = match self {
            ControllerArg::Superposition => (ControllerKind::Superposition, false),
            ControllerArg::QpStrict => (ControllerKind::QpStrict, false),
            ControllerArg::QpWeighted => (ControllerKind::QpWeighted, false),
            ControllerArg::QpStrictBarrier => (ControllerKind::QpStrict, true),
            ControllerArg::QpWeightedBarrier => (ControllerKind::QpWeighted, true),
            ControllerArg::Impedance => (ControllerKind::Impedance, false),
            ControllerArg::DistanceOnly => (ControllerKind::DistanceOnly, false),
            ControllerArg::Ssm => (ControllerKind::Ssm, false),
            ControllerArg::TaskOnly => (ControllerKind::TaskOnly, false),
        };
        let options = ControllerOptions {
            barrier: own || barrier,
            stiffness: strategy.stiffness,
            solver: match strategy.solver {
                SolverArg::ActiveSet => tact::qp::LevelSolverKind::ActiveSet,
                SolverArg::Clarabel => tact::qp::LevelSolverKind::Clarabel,
            },
            ..ControllerOptions::default()
        };
        StudyController::builtin_with(kind, options, strategy.param_table(&ParamTable::new()))
    }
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

/// `--payload MASS[,X,Y,Z]`: a point mass of MASS kg at (X, Y, Z) m in the tool link's frame (its
/// origin when left out).
pub fn parse_payload(s: &str) -> Result<tact::robot::Payload, String> {
    let bad = |why: String| {
        format!(
            "`{s}` is not a payload MASS[,X,Y,Z] (kg, then m in the tool link's frame; e.g. 0.3 or \
             0.3,0,0,0.01): {why}"
        )
    };
    let numbers = s
        .split(',')
        .map(|v| {
            v.trim()
                .parse::<f64>()
                .map_err(|e| bad(format!("`{v}`: {e}")))
        })
        .collect::<Result<Vec<_>, _>>()?;
    let payload = match numbers.as_slice() {
        [m] => tact::robot::Payload::point(*m, [0.0; 3]),
        [m, x, y, z] => tact::robot::Payload::point(*m, [*x, *y, *z]),
        _ => return Err(bad(format!("{} numbers, expected 1 or 4", numbers.len()))),
    };
    payload.validate().map_err(bad)?;
    Ok(payload)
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

/// `--stiffness`: a stiffness in s⁻², finite and > 0.
pub fn parse_stiffness(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() && v > 0.0 => Ok(v),
        _ => Err(format!(
            "`{s}` is not a stiffness in 1/s² (finite, > 0; the default is the learned range's mean)"
        )),
    }
}

/// The baselines' parameters.
#[derive(Args, Clone, Debug, Default)]
pub struct StrategyFlags {
    /// `impedance` only: its constant stiffness κ in 1/s². Default: the mean of the learned range
    /// (κ_min + κ_max)/2.
    #[arg(long, value_name = "KAPPA", allow_negative_numbers = true, value_parser = parse_stiffness)]
    pub stiffness: Option<f64>,
    /// Mode (b) only: the solver of every level's QP: `active-set`, the exact active-set method after
    /// its checkpoints, or `clarabel` on every level (solver-bench compares them).
    #[arg(long, value_enum, default_value = "active-set")]
    pub solver: SolverArg,
    /// The controller's parameters beyond its defaults, from a file (TOML, or JSON for `.json`): a
    /// partial tree of the parameters' schema, as a scenario file's `[controller]` table and Python's
    /// keywords give it (e.g. `virtual_mass = 2.0`, `[monitor.risk]` `sigma_gaze = 0.8`; docs/simulation.md
    /// "Controller parameters"). Over a scenario file's `[controller]`.
    #[arg(long = "params", value_name = "FILE.toml|FILE.json", value_parser = parse_params_file)]
    pub params: Option<ParamTable>,
    /// One controller parameter, by its path or flat name, its value in TOML: `monitor.risk.sigma_gaze=0.8`,
    /// `max_repulsion=20`, `never_seen=no-user`, `barrier_gains=[90, 18]`. Repeatable; over `--params`.
    #[arg(long = "param", value_name = "PATH=VALUE", value_parser = parse_param)]
    pub param: Vec<ParamTable>,
}

pub use tact::sim::controllers::ParamTable;

impl StrategyFlags {
    /// The parameter tree of `--params` with every `--param` over it, over `under` (a scenario's
    /// `[controller]`).
    pub fn param_table(&self, under: &ParamTable) -> ParamTable {
        let mut table = tact::control::schema::nested(under);
        for over in self.params.iter().chain(&self.param) {
            tact::control::schema::merge_tables(&mut table, over);
        }
        table
    }
}

/// `--params FILE`: the file's parameter tree, checked against the schema.
pub fn parse_params_file(s: &str) -> Result<ParamTable, String> {
    tact::sim::scenario::read_params(Path::new(s))
        .map(|t| tact::control::schema::nested(&t))
        .map_err(|e| e.to_string())
}

/// `--param PATH=VALUE`: the one field as a tree, checked against the schema.
pub fn parse_param(s: &str) -> Result<ParamTable, String> {
    tact::control::schema::assignment(s).map_err(|e| e.to_string())
}

/// Mode (b)'s level solver.
#[derive(Clone, Copy, Debug, Default, ValueEnum, PartialEq, Eq)]
pub enum SolverArg {
    /// The exact active-set method, after the checkpoints solver-bench keeps.
    #[default]
    ActiveSet,
    /// Clarabel on every level.
    Clarabel,
}

/// What every closed-loop command takes: the robot, the control rate and the motion capture's latency.
#[derive(Args, Clone, Debug)]
pub struct RunFlags {
    /// Motion-capture latency in s, in [0, 1].
    #[arg(long, default_value_t = MocapSettings::default().latency, allow_negative_numbers = true,
          value_parser = parse_latency)]
    pub latency: f64,
    /// Control rate in Hz, in [100, 10000] (of every run): the controller's period and MuJoCo's step are
    /// both 1/HZ.
    #[arg(long, value_name = "HZ", default_value_t = DEFAULT_RATE, allow_negative_numbers = true,
          value_parser = parse_rate)]
    pub rate: f64,
    /// The robot: `wam` (models/wam7.urdf, the default), `panda` (the Franka Emika Panda of
    /// models/panda.urdf), or the URDF of any serial chain with primitive collision shapes (its last link
    /// is the tool).
    #[arg(long, value_name = "wam|panda|PATH.urdf")]
    pub robot: Option<PathBuf>,
}

#[derive(Args)]
pub struct SimulateArgs {
    /// The task. With --model it may be left out: the task whose demonstrations start and end nearest
    /// the skill's (said on stderr).
    #[arg(long, value_enum, required_unless_present = "model")]
    pub task: Option<TaskName>,
    /// The control mode.
    #[arg(long, value_enum)]
    pub controller: ControllerArg,
    #[arg(long, value_name = "PRESET|PATH.toml", value_parser = scenarios::parse_scenario_arg,
          help = scenarios::help())]
    pub scenario: String,
    #[command(flatten)]
    pub flags: ScenarioOverrides,
    /// Mode (b) only: enforce the distance barrier d ≥ d_min.
    #[arg(long)]
    pub barrier: bool,
    #[command(flatten)]
    pub strategy: StrategyFlags,
    /// Seed of the synthetic demonstrations and of the motion capture's jitter.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// The load the controllers are told the tool carries, MASS kg at (X, Y, Z) m in the tool link's
    /// frame, replacing the task's own (the tray's 0.3 kg, the iron's 0.6 kg, which the scene carries
    /// whatever is declared): `--payload 0` runs the controllers without the load in their model. A
    /// scenario file's `[payload]` declares it too; this flag wins.
    #[arg(long, value_name = "MASS[,X,Y,Z]", allow_negative_numbers = true,
          value_parser = parse_payload)]
    pub payload: Option<tact::robot::Payload>,
    /// A learned skill (JSON from `tact learn`) instead of learning from 7 synthetic demonstrations.
    #[arg(long, value_name = "MODEL.json")]
    pub model: Option<PathBuf>,
    #[command(flatten)]
    pub run: RunFlags,
    /// Output folder: metrics.json, log.csv and reference.csv (the undisturbed tool path).
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Also render the run (as `tact render DIR --out FILE` would, with its defaults): a video
    /// FILE.mp4 or FILE.gif, a still FILE.png or a folder of stills.
    #[arg(long, value_name = "FILE.mp4|FILE.gif|FILE.png|DIR/")]
    pub render: Option<PathBuf>,
    #[command(flatten)]
    pub head: super::head_udp::HeadUdpFlags,
    /// Play the run in MuJoCo's interactive viewer once it is simulated, with the markers of `tact render`
    /// (where there is a display; without one it says so before simulating). The window stays on the
    /// last cycle until closed.
    #[arg(long)]
    pub view: bool,
    /// With --view: close the window when the playback ends.
    #[arg(long, requires = "view")]
    pub view_close: bool,
}

/// `--robot`: the WAM of `models/wam7.urdf` by default, a robot the project ships by name
/// ([`RobotSpec::by_name`]: `wam`, `panda`) or by its URDF (a file with a shipped robot's text is that
/// robot, with its armature, tool link and sizing, wherever it lies), or any serial robot's URDF with
/// primitive collision shapes (no armature, joint damping or friction; its last link is the tool; its
/// gains sized at its own postures). A name wins over a file of that name in the working directory:
/// write `./panda` for the file.
pub fn robot_spec(robot: Option<&Path>) -> anyhow::Result<RobotSpec> {
    let Some(path) = robot else {
        return Ok(RobotSpec::wam());
    };
    if let Some(spec) = path.to_str().and_then(RobotSpec::by_name) {
        return Ok(spec);
    }
    if let Some(spec) = std::fs::read_to_string(path)
        .ok()
        .and_then(|text| RobotSpec::by_urdf_text(&text))
    {
        return Ok(spec);
    }
    Ok(RobotSpec::from_urdf(path)?)
}

/// A warning for a skill learned with another stiffness range than the robot's sizing (a skill learned
/// for one robot run on another): `None` when the ranges agree to 1 %.
pub fn range_warning(skill: &tact::skill::SkillModel, robot: &RobotSpec) -> Option<String> {
    let (lo, hi) = (skill.params().kp_min, skill.params().kp_max);
    let s = robot.sizing;
    let off = |a: f64, b: f64| (a - b).abs() > 0.01 * b.abs();
    (off(lo, s.stiffness_min) || off(hi, s.stiffness_max)).then(|| {
        format!(
            "the skill was learned with the stiffness range [{lo:.1}, {hi:.1}] 1/s², the {} robot's \
             sizing is [{:.1}, {:.1}] (learn it with `tact learn --robot {}`)",
            robot.name, s.stiffness_min, s.stiffness_max, robot.name
        )
    })
}

/// The task whose synthetic demonstrations' mean start and end lie nearest the skill's first and last
/// attractors, and that distance (the start's plus the end's) \[m\].
fn nearest_task(skill: &tact::skill::SkillModel) -> anyhow::Result<(Task, f64)> {
    let point = |p: &[f64]| tact::robot::nalgebra::Vector3::new(p[0], p[1], p[2]);
    if skill.dim() != 3 {
        bail!(
            "the skill has {}-D positions; a task on a robot needs 3-D ones",
            skill.dim()
        );
    }
    let (start, end) = (
        point(skill.attractor(0)),
        point(skill.attractor(skill.states() - 1)),
    );
    let mut best: Option<(Task, f64)> = None;
    for task in [Task::Tray, Task::Ironing] {
        let demos =
            tact::skill::synthetic::generate(task, tact::skill::synthetic::DEFAULT_COUNT, 1)?;
        let mean = |at_end: bool| {
            demos
                .iter()
                .fold(tact::robot::nalgebra::Vector3::zeros(), |acc, d| {
                    let k = if at_end { d.samples() - 1 } else { 0 };
                    acc + point(&d.position()[3 * k..3 * k + 3])
                })
                / demos.len() as f64
        };
        let gap = (mean(false) - start).norm() + (mean(true) - end).norm();
        if best.is_none_or(|(_, g)| gap < g) {
            best = Some((task, gap));
        }
    }
    best.context("no task")
}

/// `tact simulate`.
pub fn run(args: &SimulateArgs) -> anyhow::Result<()> {
    if args.view {
        tact::render::display()?;
    }
    let named = NamedScenario::resolve(&args.scenario, &args.flags)?;
    let controller = args.controller.controller(args.barrier, &args.strategy);
    let (kind, _) = controller
        .builtin_kind()
        .context("the command line's controllers are tact's own")?;
    if args.barrier && !kind.is_qp() {
        bail!("--barrier applies to the mode (b) controllers only: qp-strict, qp-weighted");
    }
    if args.strategy.stiffness.is_some() && kind != ControllerKind::Impedance {
        bail!("--stiffness applies to the `impedance` controller only");
    }
    let (kind, options) = controller
        .builtin_kind()
        .context("the command line's controllers are tact's own")?;
    // The scenario file's `[controller]` under the flags' parameters.
    let tree = args.strategy.param_table(&named.spec().controller);
    let controller =
        StudyController::builtin_with(kind, options, tree).with_label(controller.label());
    let robot = robot_spec(args.run.robot.as_deref())?;
    let task = match (args.task, &args.model) {
        (Some(t), _) => t.task(),
        (None, Some(model)) => {
            let skill = tact::skill::SkillModel::load(model)
                .with_context(|| format!("loading the skill {}", model.display()))?;
            let (task, gap) = nearest_task(&skill)?;
            eprintln!(
                "tact simulate: {} is run as the {} task (its start and end lie {:.0} mm from the task's \
                 demonstrations' in all; --task chooses)",
                model.display(),
                task.name(),
                gap * 1e3
            );
            task
        }
        (None, None) => bail!("--task is needed without --model"),
    };
    let mut setup = tact::study::study::task_setup(
        &robot,
        task,
        args.seed,
        tact::skill::synthetic::DEFAULT_COUNT,
        args.model.as_deref(),
        args.run.rate,
    )?;
    let declared = args
        .payload
        .or_else(|| named.spec().payload.map(|p| p.payload()));
    if let Some(payload) = declared {
        setup.set_payload(payload)?;
    }
    // The controllers' head tracking covers the latency the run simulates (the scenario's own wins).
    setup.latency = named.spec().tracking.latency.unwrap_or(args.run.latency);
    if args.model.is_some()
        && let Some(warning) = range_warning(&setup.skill, &robot)
    {
        eprintln!("tact simulate: warning: {warning}");
    }
    let scene = setup.build_scene()?;
    let settings = RunSettings {
        mocap: MocapSettings {
            latency: args.run.latency,
            ..MocapSettings::default()
        },
        seed: args.seed,
        ..RunSettings::default()
    };
    let mut c = controller.build(&setup)?;
    let (pair, label) = match args.head.settings() {
        None => (
            run_paired(&scene, &setup, c.as_mut(), &named.disturbance(), &settings)?,
            named.label.clone(),
        ),
        Some(udp) => {
            let port = udp.bind.port();
            let (pair, counters) = super::head_udp::run_paired_live(
                &scene,
                &setup,
                c.as_mut(),
                &named.disturbance(),
                &settings,
                udp,
            )?;
            eprintln!("tact simulate: {}", super::head_udp::describe(&counters));
            (pair, format!("{} (head over UDP port {port})", named.label))
        }
    };
    let run = pair.run();
    fs::create_dir_all(&args.out).with_context(|| format!("creating {}", args.out.display()))?;
    let report = RunReport::new(
        &RunDescription {
            robot: robot.urdf.file(),
            dofs: setup.robot.dof_count(),
            task: task.name(),
            controller: kind.name(),
            barrier: options.barrier,
            scenario_label: &label,
            scenario: named.scenario,
            file: named.file.as_ref(),
            seed: args.seed,
            model: args.model.as_deref(),
            latency_s: args.run.latency,
            rate_hz: args.run.rate,
            nominal_duration_s: setup.duration(),
        },
        run,
    );
    let metrics_path = args.out.join("metrics.json");
    report.write(&metrics_path)?;
    let log_path = args.out.join("log.csv");
    write_log(&log_path, &run.run)?;
    tact::render::write_reference(
        &args.out.join("reference.csv"),
        pair.reference.result(),
        1.0 / args.run.rate,
    )?;
    println!(
        "{} / {} / {} (seed {}, {} Hz): {:.2} s simulated in {:.2} s wall ({:.0}x real time)",
        report.task,
        controller.label(),
        args.scenario,
        args.seed,
        args.run.rate,
        report.simulated_s,
        report.wall_s,
        report.real_time_factor
    );
    print_metrics(report.metrics);
    println!(
        "  -> {} and {} ({} steps)",
        metrics_path.display(),
        log_path.display(),
        run.run.log.len()
    );
    if args.view {
        let log = tact::render::RunLog::read(&args.out)?;
        let settings = tact::render::RenderSettings::for_run(&log);
        let options = tact::render::ViewOptions {
            close_at_end: args.view_close,
        };
        let shown = tact::render::view_run(&log, settings, &Default::default(), options)?;
        eprintln!("tact simulate: {shown} frames shown in MuJoCo's viewer");
    }
    if let Some(out) = &args.render {
        super::render::render_dir(
            &args.out,
            out,
            &super::render::default_view(),
            &Default::default(),
        )?;
    }
    Ok(())
}

pub fn print_metrics(m: &Metrics) {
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
