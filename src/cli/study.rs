//! `tact study` and `tact study merge`: the arguments of [`tact::study`]'s cross product of tasks,
//! controllers, scenarios and seeds, and what it printed (docs/method.md §6).
//!
//! A study folder holds `study.json` (what was asked), `runs.csv` and `runs.json` (one row per run),
//! and, for a whole study or a merge, `summary.csv`, `summary.md` and `plots/<metric>.svg|png`.
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::bail;
use clap::{Args, Subcommand, ValueEnum};
use tact::sim::controllers::ControllerKind;
use tact::sim::run::DEFAULT_RATE;
use tact::study::folder::{merge, write_study};
use tact::study::parallel::default_threads;
use tact::study::{NamedScenario, Shard, Study, StudySpec, TerminalBar, scenarios};

use crate::cli::simulate::{ControllerArg, RunFlags, StrategyFlags, TaskName, robot_spec};

/// One item of `--stiffness`: a value or the sweep.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum StiffnessItem {
    Value(f64),
    Sweep,
}

fn parse_stiffness_item(s: &str) -> Result<StiffnessItem, String> {
    if s == "sweep" {
        return Ok(StiffnessItem::Sweep);
    }
    crate::cli::simulate::parse_stiffness(s)
        .map(StiffnessItem::Value)
        .map_err(|e| format!("{e}, or `sweep`"))
}

/// The stiffnesses `items` name on `robot` (the sweep: [`tact::study::tradeoff::stiffness_sweep`] of
/// its sized range).
pub fn stiffnesses(items: &[StiffnessItem], robot: &tact::sim::RobotSpec) -> Vec<f64> {
    let mut out = Vec::new();
    for item in items {
        match item {
            StiffnessItem::Value(k) => out.push(*k),
            StiffnessItem::Sweep => {
                out.extend(tact::study::tradeoff::stiffness_sweep(&robot.sizing))
            }
        }
    }
    out
}

fn parse_force(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if (0.0..=200.0).contains(&v) => Ok(v),
        _ => Err(format!("`{s}` is not a force in newtons in [0, 200]")),
    }
}

#[derive(Args)]
#[command(args_conflicts_with_subcommands = true, subcommand_negates_reqs = true)]
pub struct StudyArgs {
    #[command(subcommand)]
    pub command: Option<StudyCommand>,
    #[command(flatten)]
    pub run: StudyRunArgs,
}

#[derive(Subcommand)]
pub enum StudyCommand {
    /// Merge the folders of shards (`tact study --shard i/n`) into one study with its summary and plots.
    Merge(MergeArgs),
}

#[derive(Args)]
pub struct StudyRunArgs {
    /// Tasks, comma-separated.
    #[arg(long, value_enum, value_delimiter = ',', default_values_t = [TaskName::Tray, TaskName::Ironing])]
    pub tasks: Vec<TaskName>,
    /// Controllers, comma-separated.
    #[arg(long, value_enum, value_delimiter = ',', required = true)]
    pub controllers: Vec<ControllerArg>,
    /// Scenarios, comma-separated: presets (each run with its preset values) or scenario files
    /// PATH.toml (labelled by their stems).
    #[arg(long, value_delimiter = ',', required = true, value_name = "PRESET|PATH.toml",
          value_parser = scenarios::parse_scenario_arg, long_help = scenarios::help())]
    pub scenarios: Vec<String>,
    /// Number of seeds (1, 2, …, N): each seed learns the task from its own 7 synthetic demonstrations
    /// and draws its own motion-capture jitter.
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u64).range(1..=1000))]
    pub seeds: u64,
    /// Turn the distance barrier on for every mode (b) controller (or name it per controller:
    /// `qp-strict+barrier`, `qp-weighted+barrier`).
    #[arg(long)]
    pub barrier: bool,
    /// N variations of every scenario per task and seed, drawn from the seed and the same for every
    /// controller: `walk-through` (head speed U[0.3, 1.6] m/s, offset U[0.05, 0.5] m, gaze, halfway
    /// across at phase U[0.2, 0.8]) and `intrude` (at phase U[0.1, 0.9], offset U[0.1, 0.5] m, gaze),
    /// each with motion-capture latency U[0, 0.1] s, jitter U[0, 0.01] s and frame loss U[0, 0.2]
    /// (docs/method.md §6.8). Only those two scenarios; each variation's scenario file is written to
    /// DIR/variations/.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u64).range(1..=100_000))]
    pub randomize: Option<u64>,
    /// `impedance` only: its constant stiffnesses κ in 1/s², comma-separated, each a controller of its own
    /// (`impedance@κ`; one value keeps the label `impedance`), or `sweep`: the constant-stiffness frontier,
    /// 9 values spaced geometrically from κ_min/2 to 2·κ_max of the robot's sized range. Default: one,
    /// the learned range's mean.
    #[arg(long, value_name = "KAPPA,...|sweep", value_delimiter = ',', allow_negative_numbers = true,
          value_parser = parse_stiffness_item)]
    pub stiffness: Vec<StiffnessItem>,
    /// Mode (b) only: the solver of every level's QP: `active-set` (the default) or `clarabel` on
    /// every level.
    #[arg(long, value_enum, default_value = "active-set")]
    pub solver: crate::cli::simulate::SolverArg,
    /// The force of the push scenarios in N, in [0, 200] (default: the preset's).
    #[arg(long, value_name = "N", allow_negative_numbers = true, value_parser = parse_force)]
    pub push_force: Option<f64>,
    #[command(flatten)]
    pub run: RunFlags,
    /// Run only the jobs i, i+n, i+2n, … of the job order (0 ≤ i < n), for a cluster; merge the
    /// folders with `tact study merge`.
    #[arg(long, value_name = "i/n", value_parser = Shard::parse)]
    pub shard: Option<Shard>,
    /// Parallel runs (default: the number of cores).
    #[arg(long, value_name = "J", value_parser = clap::value_parser!(u64).range(1..=256))]
    pub jobs: Option<u64>,
    /// Output folder.
    #[arg(long, value_name = "DIR", required = true)]
    pub out: Option<PathBuf>,
    #[command(flatten)]
    pub render: crate::cli::render::ExtremesFlags,
}

#[derive(Args)]
pub struct MergeArgs {
    /// The shards' folders, each with its runs.csv.
    #[arg(required = true, value_name = "DIR")]
    pub dirs: Vec<PathBuf>,
    /// Output folder for the merged study.
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
}

/// `tact study` and `tact study merge`.
pub fn run(args: &StudyArgs) -> anyhow::Result<()> {
    match &args.command {
        Some(StudyCommand::Merge(m)) => merge_shards(m),
        None => run_study(&args.run),
    }
}

fn run_study(args: &StudyRunArgs) -> anyhow::Result<()> {
    let Some(out) = &args.out else {
        bail!("--out is required");
    };
    let robot = robot_spec(args.run.robot.as_deref())?;
    let kappas = stiffnesses(&args.stiffness, &robot);
    let mut controllers = Vec::new();
    for c in &args.controllers {
        if *c == ControllerArg::Impedance && kappas.len() > 1 {
            controllers.extend(
                kappas
                    .iter()
                    .map(|&k| tact::study::tradeoff::impedance_at(k)),
            );
        } else {
            let strategy = StrategyFlags {
                stiffness: kappas.first().copied(),
                solver: args.solver,
                ..StrategyFlags::default()
            };
            controllers.push(c.controller(args.barrier, &strategy));
        }
    }
    let kinds: Vec<_> = controllers
        .iter()
        .filter_map(|c| c.builtin_kind().map(|(k, _)| k))
        .collect();
    if args.barrier && !kinds.iter().any(|k| k.is_qp()) {
        bail!("--barrier applies to the mode (b) controllers only: qp-strict, qp-weighted");
    }
    if !args.stiffness.is_empty() && !kinds.contains(&ControllerKind::Impedance) {
        bail!("--stiffness applies to the `impedance` controller only");
    }
    let spec = StudySpec {
        tasks: args.tasks.iter().map(|t| t.task()).collect(),
        seeds: (1..=args.seeds).collect(),
        rate: args.run.rate,
        latency: args.run.latency,
        push_force: args.push_force,
        randomize: args.randomize.map(|n| n as usize),
        ..StudySpec::new(
            robot,
            controllers,
            args.scenarios
                .iter()
                .map(|n| NamedScenario::resolve(n, &Default::default()))
                .collect::<Result<_, _>>()?,
        )
    };
    let study = Study::new(spec)?;
    let threads = args.jobs.map_or_else(default_threads, |j| j as usize);
    let started = Instant::now();
    let records = study.run(args.shard, threads, &TerminalBar::new("runs"))?;
    let wall = started.elapsed().as_secs_f64();
    let whole = args.shard.is_none_or(|s| s.count == 1);
    let info = study.info(args.shard);
    let files = write_study(out, &records, &info, whole, &made_by_study(args))?;
    let simulated: f64 = records.iter().map(|r| r.simulated_s).sum();
    println!(
        "{} runs{} ({:.0} s simulated) in {:.1} s wall on {threads} worker(s)",
        records.len(),
        match args.shard {
            Some(s) if !whole => format!(
                " of shard {}/{} ({} jobs in the study)",
                s.index,
                s.count,
                study.jobs().len()
            ),
            _ => String::new(),
        },
        simulated,
        wall
    );
    print_files(out, &files);
    if whole {
        crate::cli::render::render_extremes(
            &study,
            &records,
            &args.render,
            out,
            &out.join("summary.md"),
            "tact study",
        )?;
    }
    if !whole {
        println!("merge the shards' folders with `tact study merge DIR... --out DIR`");
    }
    Ok(())
}

fn made_by_study(args: &StudyRunArgs) -> String {
    let list = |v: Vec<String>| v.join(",");
    let mut s = format!(
        "tact study --tasks {} --controllers {} --scenarios {} --seeds {}",
        list(
            args.tasks
                .iter()
                .map(|t| t.task().name().to_string())
                .collect()
        ),
        list(
            args.controllers
                .iter()
                .filter_map(|c| c.to_possible_value().map(|v| v.get_name().to_string()))
                .collect()
        ),
        list(args.scenarios.clone()),
        args.seeds
    );
    if args.barrier {
        s.push_str(" --barrier");
    }
    if !args.stiffness.is_empty() {
        let items: Vec<String> = args
            .stiffness
            .iter()
            .map(|i| match i {
                StiffnessItem::Value(k) => k.to_string(),
                StiffnessItem::Sweep => "sweep".into(),
            })
            .collect();
        s.push_str(&format!(" --stiffness {}", items.join(",")));
    }
    if let Some(f) = args.push_force {
        s.push_str(&format!(" --push-force {f}"));
    }
    if let Some(n) = args.randomize {
        s.push_str(&format!(" --randomize {n}"));
    }
    if args.run.rate != DEFAULT_RATE {
        s.push_str(&format!(" --rate {}", args.run.rate));
    }
    s
}

fn print_files(out: &Path, files: &[PathBuf]) {
    let plots = files
        .iter()
        .filter(|f| f.starts_with(out.join("plots")))
        .count();
    for f in files.iter().filter(|f| !f.starts_with(out.join("plots"))) {
        println!("  -> {}", f.display());
    }
    if plots > 0 {
        println!("  -> {} ({plots} files)", out.join("plots").display());
    }
}

/// `tact study merge`.
fn merge_shards(args: &MergeArgs) -> anyhow::Result<()> {
    let merged = merge(&args.dirs)?;
    if merged.is_partial() {
        eprintln!(
            "warning: the merged shards hold {} of the study's {} jobs; the summary covers those only",
            merged.records.len(),
            merged.info.jobs_total
        );
    }
    let made_by = format!(
        "tact study merge {}",
        args.dirs
            .iter()
            .map(|d| d.display().to_string())
            .collect::<Vec<_>>()
            .join(" ")
    );
    let files = write_study(&args.out, &merged.records, &merged.info, true, &made_by)?;
    println!(
        "merged {} runs from {} folders",
        merged.records.len(),
        args.dirs.len()
    );
    print_files(&args.out, &files);
    Ok(())
}
