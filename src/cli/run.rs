//! `tact run`: one movement on a Franka arm (the FR3 over FCI v10, the Panda over FCI v5) in torque
//! control through tact-franka, the head from a scenario's simulated motion capture or, with
//! `--head-udp`, from a motion-capture bridge's datagrams (docs/head-source.md). It writes the same
//! `metrics.json` and `log.csv` as `tact simulate`, and `robot.json` with what only a robot has (the
//! callback's cycle times, missed cycles, the torque-rate limit's work, the served model's check).
use std::fs;
use std::path::PathBuf;

use anyhow::{Context, bail};
use clap::{Args, ValueEnum};
use serde::Serialize;
use tact::sim::RobotSpec;
use tact::sim::controllers::build_controller;
use tact::sim::mocap::MocapSettings;
use tact::sim::run::RunSettings;
use tact::study::paired::{Reference, Timed};
use tact::study::report::{RunDescription, RunReport, write_log};
use tact::study::{NamedScenario, ScenarioOverrides, scenarios};
use tact_franka::head::HeadFeed;
use tact_franka::link::{Arm, Link, LinkError, ModelCheck, realtime_from_env};
use tact_franka::session::{self, SessionSettings};

use super::simulate::{ControllerArg, StrategyFlags, TaskName, parse_latency};

/// A Franka arm.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum ArmArg {
    /// Franka Research 3 (models/fr3.urdf): FCI v10, which serves its URDF (checked against tact's).
    Fr3,
    /// Franka Emika Robot / Panda (models/panda.urdf): FCI v5, which serves no URDF.
    Panda,
}

impl ArmArg {
    fn arm(self) -> Arm {
        match self {
            ArmArg::Fr3 => Arm::Fr3,
            ArmArg::Panda => Arm::Panda,
        }
    }
}

#[derive(Args)]
pub struct RunArgs {
    /// The robot's address: its FCI host, or HOST:PORT (franka-sim's `--port`).
    #[arg(long, value_name = "ADDR")]
    pub robot_ip: String,
    /// The arm (and so the protocol version spoken).
    #[arg(long, value_enum)]
    pub robot: ArmArg,
    /// The task. With --model it names the task the skill is of.
    #[arg(long, value_enum, required_unless_present = "model")]
    pub task: Option<TaskName>,
    /// A learned skill (JSON from `tact learn --robot fr3|panda`) instead of learning from 7 synthetic
    /// demonstrations (then --task says which task it is, the tray by default).
    #[arg(long, value_name = "MODEL.json")]
    pub model: Option<PathBuf>,
    /// The control mode.
    #[arg(long, value_enum)]
    pub controller: ControllerArg,
    /// Mode (b) only: enforce the distance barrier d ≥ d_min.
    #[arg(long)]
    pub barrier: bool,
    #[command(flatten)]
    pub strategy: StrategyFlags,
    /// The scenario whose simulated head the controller sees (its motion capture at 30 Hz with
    /// `--latency`); a push scenario is refused (its force is simulation-only).
    #[arg(long, value_name = "PRESET|PATH.toml", default_value = "none",
          value_parser = scenarios::parse_scenario_arg, help = scenarios::help())]
    pub scenario: String,
    #[command(flatten)]
    pub flags: ScenarioOverrides,
    /// The head from a motion-capture bridge instead of the scenario's (which then only places the
    /// run's reference): the metrics measure the head the controller believed in.
    #[command(flatten)]
    pub head: super::head_udp::HeadUdpFlags,
    /// Seed of the synthetic demonstrations and of the motion capture's jitter.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Motion-capture latency in s, in [0, 1].
    #[arg(long, default_value_t = MocapSettings::default().latency, allow_negative_numbers = true,
          value_parser = parse_latency)]
    pub latency: f64,
    /// The largest joint distance in rad to the skill's start pose that the joint motion before the run
    /// covers; farther, the run is refused with the distance.
    #[arg(long, value_name = "RAD", default_value_t = SessionSettings::default().max_approach)]
    pub max_approach: f64,
    /// The fastest joint's peak speed in rad/s on the way to the start pose.
    #[arg(long, value_name = "RAD_PER_S", default_value_t = SessionSettings::default().approach_speed)]
    pub approach_speed: f64,
    /// Connect, check the served model and the start pose, and command nothing.
    #[arg(long)]
    pub dry_run: bool,
    /// Run on an arm that serves no model (the Panda over FCI v5), so that its kinematics and inertias
    /// cannot be checked against tact's model; without it such an arm is refused before connecting
    /// (docs/franka.md).
    #[arg(long)]
    pub unchecked_model: bool,
    /// Output folder: metrics.json, log.csv, reference.csv (the simulated undisturbed tool path) and
    /// robot.json. Required unless --dry-run.
    #[arg(long, value_name = "DIR", required_unless_present = "dry_run")]
    pub out: Option<PathBuf>,
}

/// What `robot.json` holds: what only a run on a robot has.
#[derive(Debug, Serialize)]
struct RobotReport<'a> {
    address: &'a str,
    arm: &'static str,
    server_version: u16,
    /// `agrees` (the served URDF within tact-franka's tolerances) or `not-served` (FCI v5, run with
    /// --unchecked-model).
    served_model: &'static str,
    start_distance_rad: f64,
    approach_s: f64,
    controller_s: f64,
    wall_s: f64,
    /// Controller time over wall time: 1 on a real arm, less on a simulator that cannot keep up.
    real_time_factor: f64,
    cycles: u64,
    missed_cycles: u64,
    rate_limited_cycles: u64,
    /// The largest commanded torque rate [N·m/s], and the robot's limit.
    peak_command_rate_nm_per_s: f64,
    torque_rate_limit_nm_per_s: f64,
    /// The largest rate tact's torque asked for before the limit [N·m/s].
    peak_requested_rate_nm_per_s: f64,
    non_finite_torques: u64,
    head_samples: u64,
    /// The callback's work per cycle (controller, g(q), rate limit, record) \[µs\].
    callback_us: tact::sim::metrics::CycleTimes,
    /// Why the robot ended the run before it completed (a reflex, a communication-constraint
    /// violation, a lost connection), `null` when it ran to its end; the files hold the cycles until
    /// then.
    ended: Option<String>,
}

/// `tact run`.
pub fn run(args: &RunArgs) -> anyhow::Result<()> {
    let named = NamedScenario::resolve(&args.scenario, &args.flags)?;
    let controller = args.controller.controller(args.barrier, &args.strategy);
    let (kind, options) = controller
        .builtin_kind()
        .context("the command line's controllers are tact's own")?;
    if args.barrier && !kind.is_qp() {
        bail!("--barrier applies to the mode (b) controllers only: qp-strict, qp-weighted");
    }
    let arm = args.robot.arm();
    let robot = RobotSpec::by_name(arm.name()).context("a shipped Franka")?;
    let task = args.task.map_or(tact::skill::Task::Tray, TaskName::task);
    let rate = 1000.0;
    let setup = tact::study::study::task_setup(
        &robot,
        task,
        args.seed,
        tact::skill::synthetic::DEFAULT_COUNT,
        args.model.as_deref(),
        rate,
    )?;
    if args.model.is_some()
        && let Some(warning) = super::simulate::range_warning(&setup.skill, &robot)
    {
        eprintln!("tact run: warning: {warning}");
    }
    let settings = SessionSettings {
        approach_speed: args.approach_speed,
        max_approach: args.max_approach,
        mocap: MocapSettings {
            latency: args.latency,
            ..MocapSettings::default()
        },
        seed: args.seed,
        unchecked_model: args.unchecked_model,
        ..SessionSettings::default()
    };
    // An arm that serves no model is refused before anything is connected to, unless told.
    if !arm.serves_model() && !args.unchecked_model {
        return Err(LinkError::ModelNotServed {
            arm: arm.name(),
            model: robot.urdf.file().display().to_string(),
        }
        .into());
    }
    // The undisturbed run in simulation: the path the scenario's head is placed beside (as in
    // `tact simulate`) and the deviation is measured from.
    let scene = setup.build_scene()?;
    let run_settings = RunSettings {
        mocap: settings.mocap,
        seed: args.seed,
        ..RunSettings::default()
    };
    let mut simulated = controller.build(&setup)?;
    let reference = Reference::run(&scene, &setup, simulated.as_mut(), &run_settings)?;
    let disturbance = named.disturbance();
    let plan = reference.plan(&setup, &disturbance);
    if !plan.pushes.is_empty() {
        bail!(
            "the {} scenario pushes the tool, which only a simulation can do: on the robot a push is a \
             person's (run the scenario's head alone with a scenario file without [push])",
            args.scenario
        );
    }
    let link = Link::connect(&args.robot_ip, arm, realtime_from_env())?;
    let served = |m: &ModelCheck| match m {
        ModelCheck::Agrees { .. } => "agrees",
        ModelCheck::NotServed => "not-served",
    };
    if args.dry_run {
        let p = session::preflight(&link, &setup, &settings)?;
        println!(
            "tact run --dry-run: {} at {} (FCI v{}); served model: {}; the arm is {:.3} rad from the {} \
             start pose (at most {:.3} rad is moved to); nothing was commanded",
            arm.name(),
            args.robot_ip,
            p.server_version,
            match p.model {
                ModelCheck::Agrees { served_bytes } => format!(
                    "agrees with {} ({served_bytes} bytes)",
                    robot.urdf.file().display()
                ),
                ModelCheck::NotServed =>
                    "not served (FCI v5): not checked (--unchecked-model)".into(),
            },
            p.start_distance,
            task.name(),
            args.max_approach
        );
        return Ok(());
    }
    let out = args
        .out
        .as_ref()
        .context("--out is needed without --dry-run")?;
    // Measured against the simulated undisturbed run: an undisturbed run's deviation is the robot's
    // from the simulation.
    let path_reference = reference.result().as_reference();
    let c = build_controller(kind, &setup, &options)?;
    let feed = match args.head.settings() {
        Some(udp) => {
            let source =
                tact::risk::UdpHeadSource::start(udp).context("starting the --head-udp source")?;
            eprintln!(
                "tact run: the head from UDP datagrams on {} (docs/head-source.md)",
                source.local_addr()
            );
            HeadFeed::Live(source)
        }
        None => HeadFeed::Scenario,
    };
    let (done, ended) = match session::run(&link, &setup, c, &plan, feed, path_reference, &settings)
    {
        Ok(done) => (done, None),
        // The robot ended the run mid-movement: the cycles until then are written, then the error.
        Err(LinkError::Ended { error, run }) => (*run, Some(*error)),
        Err(e) => return Err(e.into()),
    };
    fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    let timed = Timed {
        run: done.result.clone(),
        wall_s: done.wall_s,
    };
    let report = RunReport::new(
        &RunDescription {
            robot: robot.urdf.file(),
            dofs: setup.robot.dof_count(),
            task: task.name(),
            controller: kind.name(),
            barrier: options.barrier,
            scenario_label: &named.label,
            scenario: named.scenario,
            file: named.file.as_ref(),
            seed: args.seed,
            model: args.model.as_deref(),
            latency_s: args.latency,
            rate_hz: rate,
            nominal_duration_s: setup.duration(),
        },
        &timed,
    );
    report.write(&out.join("metrics.json"))?;
    write_log(&out.join("log.csv"), &timed.run)?;
    tact::render::write_reference(&out.join("reference.csv"), reference.result(), 1.0 / rate)?;
    let counts = done.counts;
    let robot_report = RobotReport {
        address: &args.robot_ip,
        arm: arm.name(),
        server_version: done.preflight.server_version,
        served_model: served(&done.preflight.model),
        start_distance_rad: done.preflight.start_distance,
        approach_s: done.approach_s,
        controller_s: done.controller_s,
        wall_s: done.wall_s,
        real_time_factor: done.controller_s / done.wall_s.max(1e-9),
        cycles: counts.cycles,
        missed_cycles: counts.missed_cycles,
        rate_limited_cycles: counts.rate_limited_cycles,
        peak_command_rate_nm_per_s: counts.peak_command_rate,
        torque_rate_limit_nm_per_s: setup.torque_rate_limit.unwrap_or(f64::NAN),
        peak_requested_rate_nm_per_s: counts.peak_requested_rate,
        non_finite_torques: counts.non_finite,
        head_samples: done.head_samples,
        callback_us: done.result.metrics.cycle_us,
        ended: ended.as_ref().map(|e| e.to_string()),
    };
    let robot_path = out.join("robot.json");
    fs::write(
        &robot_path,
        serde_json::to_string_pretty(&robot_report)? + "\n",
    )
    .with_context(|| format!("writing {}", robot_path.display()))?;
    println!(
        "{} / {} / {} on the {} at {} (FCI v{}): {:.2} s of control in {:.2} s wall ({:.2}x real time), \
         {} cycles, {} missed, {} rate-limited (peak command rate {:.0} N·m/s)",
        task.name(),
        controller.label(),
        args.scenario,
        arm.name(),
        args.robot_ip,
        done.preflight.server_version,
        done.controller_s,
        done.wall_s,
        robot_report.real_time_factor,
        counts.cycles,
        counts.missed_cycles,
        counts.rate_limited_cycles,
        counts.peak_command_rate
    );
    super::simulate::print_metrics(&done.result.metrics);
    println!(
        "  -> {} ({} cycles), {}",
        out.join("metrics.json").display(),
        done.result.log.len(),
        robot_path.display()
    );
    match ended {
        None => Ok(()),
        Some(error) => Err(anyhow::Error::new(error).context(format!(
            "the run did not complete: the {} cycles until the robot ended it are in {}",
            done.counts.cycles,
            out.display()
        ))),
    }
}
