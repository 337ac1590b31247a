//! `tact study` and `tact study merge`: the cross product of tasks, controllers, scenarios and seeds,
//! run in parallel, and its tables and plots (docs/method.md §6).
//!
//! A study folder holds `study.json` (what was asked), `runs.csv` and `runs.json` (one row per run),
//! and, for a whole study or a merge, `summary.csv`, `summary.md` and `plots/<metric>.svg|png`.
pub mod engine;
pub mod plots;
pub mod table;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, bail};
use clap::builder::PossibleValuesParser;
use clap::{Args, Subcommand, ValueEnum};
use serde::{Deserialize, Serialize};
use tact::sim::controllers::ControllerKind;
use tact::sim::mocap::MocapSettings;
use tact::sim::run::DEFAULT_RATE;
use tact::sim::scenario::Scenario;

use crate::cli::simulate::{TaskName, parse_latency, parse_rate, scenario_names, scenario_preset};
use engine::{ControllerVariant, EngineSettings, ScenarioVariant};
use table::{RunRecord, Summary};

/// A controller of a study; the `+barrier` variants are mode (b) with the distance barrier on.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum StudyController {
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
}

impl StudyController {
    fn variant(self, barrier: bool) -> ControllerVariant {
        let (kind, own) = match self {
            StudyController::Superposition => (ControllerKind::Superposition, false),
            StudyController::QpStrict => (ControllerKind::QpStrict, false),
            StudyController::QpWeighted => (ControllerKind::QpWeighted, false),
            StudyController::QpStrictBarrier => (ControllerKind::QpStrict, true),
            StudyController::QpWeightedBarrier => (ControllerKind::QpWeighted, true),
        };
        ControllerVariant {
            kind,
            barrier: own || (barrier && kind != ControllerKind::Superposition),
        }
    }
}

/// `--shard i/n`: the jobs i, i + n, i + 2n, … of the study's job order (0 ≤ i < n).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    pub index: usize,
    pub count: usize,
}

fn parse_shard(s: &str) -> Result<Shard, String> {
    let bad = || {
        format!("`{s}` is not a shard i/n with 0 ≤ i < n (e.g. 0/4, 1/4, 2/4, 3/4 for four slices)")
    };
    let (i, n) = s.split_once('/').ok_or_else(bad)?;
    let index: usize = i.trim().parse().map_err(|_| bad())?;
    let count: usize = n.trim().parse().map_err(|_| bad())?;
    if count == 0 || index >= count {
        return Err(bad());
    }
    Ok(Shard { index, count })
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
    pub controllers: Vec<StudyController>,
    /// Scenarios (presets), comma-separated; each is run with its preset values.
    #[arg(long, value_delimiter = ',', required = true,
          value_parser = PossibleValuesParser::new(scenario_names()))]
    pub scenarios: Vec<String>,
    /// Number of seeds (1, 2, …, N): each seed learns the task from its own 7 synthetic demonstrations
    /// and draws its own motion-capture jitter.
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u64).range(1..=1000))]
    pub seeds: u64,
    /// Turn the distance barrier on for every mode (b) controller.
    #[arg(long)]
    pub barrier: bool,
    /// The force of the push scenarios \[N\], in [0, 200] (default: the preset's).
    #[arg(long, value_name = "N", allow_negative_numbers = true, value_parser = parse_force)]
    pub push_force: Option<f64>,
    /// Motion-capture latency \[s\], in [0, 1].
    #[arg(long, default_value_t = MocapSettings::default().latency, allow_negative_numbers = true,
          value_parser = parse_latency)]
    pub latency: f64,
    /// Control rate \[Hz\], in [100, 10000], of every run: the controller's period and MuJoCo's step are
    /// both 1/HZ.
    #[arg(long, value_name = "HZ", default_value_t = DEFAULT_RATE, allow_negative_numbers = true,
          value_parser = parse_rate)]
    pub rate: f64,
    /// Run only the jobs i, i+n, i+2n, … of the job order (0 ≤ i < n), for a cluster; merge the
    /// folders with `tact study merge`.
    #[arg(long, value_name = "i/n", value_parser = parse_shard)]
    pub shard: Option<Shard>,
    /// Parallel runs (default: the number of cores).
    #[arg(long, value_name = "J", value_parser = clap::value_parser!(u64).range(1..=256))]
    pub jobs: Option<u64>,
    /// Output folder.
    #[arg(long, value_name = "DIR", required = true)]
    pub out: Option<PathBuf>,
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

/// `study.json`: what a study (or a shard of it) was asked to run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StudyInfo {
    pub tasks: Vec<String>,
    pub controllers: Vec<String>,
    pub scenarios: Vec<String>,
    pub seeds: Vec<u64>,
    pub latency_s: f64,
    pub push_force_n: Option<f64>,
    /// The control rate of every run \[Hz\] (a study.json written before the rate was a flag ran at
    /// 1000).
    #[serde(default = "default_rate")]
    pub rate_hz: f64,
    /// Jobs of the whole study.
    pub jobs_total: usize,
    /// The shard this folder holds, if it is one.
    pub shard: Option<Shard>,
}

fn default_rate() -> f64 {
    DEFAULT_RATE
}

impl StudyInfo {
    fn same_study(&self, other: &StudyInfo) -> bool {
        StudyInfo {
            shard: None,
            ..self.clone()
        } == StudyInfo {
            shard: None,
            ..other.clone()
        }
    }
}

/// The jobs' default worker count: the machine's cores.
pub fn default_jobs() -> usize {
    std::thread::available_parallelism().map_or(1, usize::from)
}

fn unique<T: PartialEq + std::fmt::Debug>(
    items: &[T],
    what: &str,
    name: impl Fn(&T) -> String,
) -> anyhow::Result<()> {
    for (k, a) in items.iter().enumerate() {
        if items[..k].contains(a) {
            bail!("{what} `{}` is listed twice", name(a));
        }
    }
    Ok(())
}

/// `tact study` and `tact study merge`.
pub fn run(args: &StudyArgs) -> anyhow::Result<()> {
    match &args.command {
        Some(StudyCommand::Merge(m)) => merge(m),
        None => run_study(&args.run),
    }
}

fn run_study(args: &StudyRunArgs) -> anyhow::Result<()> {
    let Some(out) = &args.out else {
        bail!("--out is required");
    };
    if args.barrier
        && args
            .controllers
            .iter()
            .all(|c| *c == StudyController::Superposition)
    {
        bail!("--barrier applies to the mode (b) controllers only: qp-strict, qp-weighted");
    }
    unique(&args.tasks, "task", |t| t.name().into())?;
    let controllers: Vec<ControllerVariant> = args
        .controllers
        .iter()
        .map(|c| c.variant(args.barrier))
        .collect();
    unique(&controllers, "controller", |c| c.label())?;
    unique(&args.scenarios, "scenario", Clone::clone)?;
    let scenarios = args
        .scenarios
        .iter()
        .map(|name| {
            let mut scenario = scenario_preset(name).with_context(|| {
                format!(
                    "unknown scenario `{name}`; valid scenarios: {}",
                    scenario_names().join(", ")
                )
            })?;
            if let (Scenario::Push { force, .. }, Some(f)) = (&mut scenario, args.push_force) {
                *force = f;
            }
            scenario
                .validate()
                .map_err(|e| anyhow::anyhow!("scenario `{name}`: {e}"))?;
            Ok(ScenarioVariant {
                label: name.clone(),
                scenario,
            })
        })
        .collect::<anyhow::Result<Vec<_>>>()?;
    let seeds: Vec<u64> = (1..=args.seeds).collect();
    let all = engine::cross_product(&args.tasks, &controllers, &scenarios, &seeds);
    let jobs: Vec<engine::Job> = match args.shard {
        None => all.clone(),
        Some(s) => all
            .iter()
            .filter(|j| j.index % s.count == s.index)
            .cloned()
            .collect(),
    };
    let info = StudyInfo {
        tasks: args.tasks.iter().map(|t| t.name().into()).collect(),
        controllers: controllers.iter().map(ControllerVariant::label).collect(),
        scenarios: args.scenarios.clone(),
        seeds: seeds.clone(),
        latency_s: args.latency,
        push_force_n: args.push_force,
        rate_hz: args.rate,
        jobs_total: all.len(),
        shard: args.shard,
    };
    let threads = args.jobs.map_or_else(default_jobs, |j| j as usize);
    let started = Instant::now();
    let setups = engine::learn_tasks(&jobs, threads, args.rate)?;
    if let Some(setup) = setups.values().next() {
        for c in &controllers {
            engine::probe_controller(*c, setup)?;
        }
    }
    let records = engine::execute(
        &jobs,
        &setups,
        &EngineSettings {
            jobs: threads,
            latency: args.latency,
            progress: true,
        },
    )?;
    let wall = started.elapsed().as_secs_f64();
    let whole = args.shard.is_none_or(|s| s.count == 1);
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
                all.len()
            ),
            _ => String::new(),
        },
        simulated,
        wall
    );
    print_files(out, &files);
    if !whole {
        println!("merge the shards' folders with `tact study merge DIR... --out DIR`");
    }
    Ok(())
}

fn made_by_study(args: &StudyRunArgs) -> String {
    let list = |v: Vec<String>| v.join(",");
    let mut s = format!(
        "tact study --tasks {} --controllers {} --scenarios {} --seeds {}",
        list(args.tasks.iter().map(|t| t.name().to_string()).collect()),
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
    if let Some(f) = args.push_force {
        s.push_str(&format!(" --push-force {f}"));
    }
    if args.rate != DEFAULT_RATE {
        s.push_str(&format!(" --rate {}", args.rate));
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

/// Writes a study's folder: `study.json`, `runs.csv`, `runs.json`, and with `summary` also
/// `summary.csv`, `summary.md` and the plots. Returns the files written.
pub fn write_study(
    out: &Path,
    records: &[RunRecord],
    info: &StudyInfo,
    summary: bool,
    made_by: &str,
) -> anyhow::Result<Vec<PathBuf>> {
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    let mut files = Vec::new();
    let info_path = out.join("study.json");
    std::fs::write(&info_path, serde_json::to_string_pretty(info)? + "\n")
        .with_context(|| format!("writing {}", info_path.display()))?;
    files.push(info_path);
    let csv_path = out.join("runs.csv");
    table::write_runs_csv(&csv_path, records)?;
    files.push(csv_path);
    let json_path = out.join("runs.json");
    std::fs::write(&json_path, serde_json::to_string_pretty(records)? + "\n")
        .with_context(|| format!("writing {}", json_path.display()))?;
    files.push(json_path);
    if summary {
        let s = Summary::new(records);
        let csv_path = out.join("summary.csv");
        s.write_csv(&csv_path)?;
        files.push(csv_path);
        let md_path = out.join("summary.md");
        std::fs::write(&md_path, s.markdown(made_by))
            .with_context(|| format!("writing {}", md_path.display()))?;
        files.push(md_path);
        files.extend(plots::write_all(&s, &out.join("plots"))?);
    }
    Ok(files)
}

fn read_info(dir: &Path) -> anyhow::Result<Option<StudyInfo>> {
    let path = dir.join("study.json");
    if !path.exists() {
        return Ok(None);
    }
    let text =
        std::fs::read_to_string(&path).with_context(|| format!("reading {}", path.display()))?;
    Ok(Some(
        serde_json::from_str(&text).with_context(|| format!("reading {}", path.display()))?,
    ))
}

/// `tact study merge`.
fn merge(args: &MergeArgs) -> anyhow::Result<()> {
    let mut records: Vec<RunRecord> = Vec::new();
    let mut origin: BTreeMap<(String, String, String, u64), PathBuf> = BTreeMap::new();
    let mut jobs: BTreeMap<usize, (String, String, String, u64)> = BTreeMap::new();
    let mut info: Option<(StudyInfo, PathBuf)> = None;
    for dir in &args.dirs {
        let path = dir.join("runs.csv");
        if !path.exists() {
            bail!("{} has no runs.csv: is it a study's folder?", dir.display());
        }
        if let Some(i) = read_info(dir)? {
            match &info {
                Some((first, first_dir)) if !first.same_study(&i) => bail!(
                    "{} and {} come from different studies (their study.json differ in tasks, controllers, \
                     scenarios, seeds, latency, push force or rate)",
                    first_dir.display(),
                    dir.display()
                ),
                Some(_) => {}
                None => info = Some((i, dir.clone())),
            }
        }
        for r in table::read_runs_csv(&path)? {
            let key = r.key();
            if let Some(other) = origin.get(&key) {
                bail!(
                    "the run {} / {} / {} / seed {} is in both {} and {}: a shard was given twice, or the \
                     shards overlap",
                    key.0,
                    key.1,
                    key.2,
                    key.3,
                    other.display(),
                    dir.display()
                );
            }
            if let Some(k) = jobs.get(&r.job)
                && *k != key
            {
                bail!(
                    "job {} is {} / {} / {} / seed {} in one shard and {} / {} / {} / seed {} in {}: the \
                     shards come from different studies",
                    r.job,
                    k.0,
                    k.1,
                    k.2,
                    k.3,
                    key.0,
                    key.1,
                    key.2,
                    key.3,
                    dir.display()
                );
            }
            jobs.insert(r.job, key.clone());
            origin.insert(key, dir.clone());
            records.push(r);
        }
    }
    records.sort_by_key(|r| r.job);
    let info = match info {
        Some((i, _)) => StudyInfo { shard: None, ..i },
        None => StudyInfo {
            tasks: Vec::new(),
            controllers: Vec::new(),
            scenarios: Vec::new(),
            seeds: Vec::new(),
            latency_s: MocapSettings::default().latency,
            push_force_n: None,
            rate_hz: DEFAULT_RATE,
            jobs_total: records.len(),
            shard: None,
        },
    };
    if records.len() < info.jobs_total {
        eprintln!(
            "warning: the merged shards hold {} of the study's {} jobs; the summary covers those only",
            records.len(),
            info.jobs_total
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
    let files = write_study(&args.out, &records, &info, true, &made_by)?;
    println!(
        "merged {} runs from {} folders",
        records.len(),
        args.dirs.len()
    );
    print_files(&args.out, &files);
    Ok(())
}
