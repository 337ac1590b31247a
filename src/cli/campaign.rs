//! `tact campaign`: the randomised safety campaign in one command (docs/method.md §6.8). The tray task on
//! the WAM under N variations each of the scenario families (`cross-left`, `cross-right`, `walk-along`,
//! `reach-in`: every head starts outside d_min + margin) or of the presets `walk-through` and
//! `intrude`, drawn from the seed and the same for every strategy, with the study's folder (runs.csv,
//! study.json, summary, plots, variations/), the campaign's own counts and claims run by run
//! (`campaign.json`, `campaign.md`), figures (`figures/`) and where its time went (`profile.json`).
use std::path::PathBuf;
use std::time::Instant;

use clap::{Args, ValueEnum};
use tact::study::campaign::{self, CampaignSummary};
use tact::study::folder::write_study;
use tact::study::parallel::default_threads;
use tact::study::profile::CampaignProfile;
use tact::study::{FAMILIES, Varied};
use tact::study::{StudyController, TerminalBar};

use crate::cli::simulate::{ControllerArg, StrategyFlags};

/// The strategies the campaign compares by default: mode (b) with the barrier, both resolutions, then
/// mode (a) and mode (b) strict without it.
const DEFAULT_CONTROLLERS: [ControllerArg; 4] = [
    ControllerArg::QpStrictBarrier,
    ControllerArg::QpWeightedBarrier,
    ControllerArg::Superposition,
    ControllerArg::QpStrict,
];

/// A scenario the campaign varies.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum FamilyArg {
    /// Walking across the path from the robot's left (+y).
    CrossLeft,
    /// Walking across the path from the robot's right (−y).
    CrossRight,
    /// Walking along the path, head-on toward the arm.
    WalkAlong,
    /// Moving in toward the path, square to it, and stopping 0 to 0.3 m short of it.
    ReachIn,
    /// The preset walk-through, varied (heads may start inside d_min).
    WalkThrough,
    /// The preset intrude, varied (a head standing beside the path).
    Intrude,
}

impl FamilyArg {
    fn kind(self) -> Varied {
        match self {
            FamilyArg::CrossLeft => Varied::CrossLeft,
            FamilyArg::CrossRight => Varied::CrossRight,
            FamilyArg::WalkAlong => Varied::WalkAlong,
            FamilyArg::ReachIn => Varied::ReachIn,
            FamilyArg::WalkThrough => Varied::WalkThrough,
            FamilyArg::Intrude => Varied::Intrude,
        }
    }
}

const DEFAULT_FAMILIES: [FamilyArg; 4] = [
    FamilyArg::CrossLeft,
    FamilyArg::CrossRight,
    FamilyArg::WalkAlong,
    FamilyArg::ReachIn,
];

/// Variations per scenario at the default size.
const DEFAULT_VARIATIONS: usize = 250;

#[derive(Args)]
#[command(
    after_help = "Writes into DIR: campaign.md and campaign.json (the counts per strategy, each \
claim held or not, every run that breaks one with its scenario file, completion against latency), \
profile.json and profile.md (where the campaign's time went: MuJoCo, the controllers, the closest-point \
queries, the metrics, the references; the cost per simulated second against MuJoCo's step plus the \
controller's cycle; the projected wall time of 10^4 runs), figures/closest-vs-speed, \
figures/closest-cdf-fast (and figures/intrude-closest-vs-offset with intrusions) (.svg and .png), and the \
study's folder: runs.csv with every run's drawn \
parameters, runs.json, study.json, summary.csv, summary.md, plots/, variations/*.toml (each variation as a \
scenario file: `tact simulate --task tray --controller C --seed S --scenario DIR/variations/F.toml` \
replays a run)."
)]
pub struct CampaignArgs {
    /// Variations of each scenario: (scenarios × N) runs per strategy. Default 250 (4000 runs with the
    /// four families and four strategies).
    #[arg(long, value_name = "N", conflicts_with = "runs",
          value_parser = clap::value_parser!(u64).range(1..=100_000))]
    pub variations: Option<u64>,
    /// The campaign's size in runs instead: N / (scenarios × strategies) variations of each scenario,
    /// rounded up (`--runs 10000`: 625 variations of each family under each of the four strategies).
    #[arg(long, value_name = "RUNS", value_parser = clap::value_parser!(u64).range(1..=10_000_000))]
    pub runs: Option<u64>,
    /// The scenarios varied, comma-separated: the families (the default; every head starts outside
    /// d_min + margin) and/or the presets walk-through and intrude.
    #[arg(long, value_enum, value_delimiter = ',', default_values_t = DEFAULT_FAMILIES)]
    pub scenarios: Vec<FamilyArg>,
    /// The seed the variations are drawn from (and the tray task learned from).
    #[arg(long, value_name = "S", default_value_t = 1)]
    pub seed: u64,
    /// The strategies, comma-separated.
    #[arg(long, value_enum, value_delimiter = ',',
          default_values_t = DEFAULT_CONTROLLERS)]
    pub controllers: Vec<ControllerArg>,
    /// Parallel runs (default: the number of cores). The results do not depend on it.
    #[arg(long, value_name = "J", value_parser = clap::value_parser!(u64).range(1..=256))]
    pub threads: Option<u64>,
    /// Output folder.
    #[arg(long, value_name = "DIR", default_value = "out/campaign")]
    pub out: PathBuf,
    #[command(flatten)]
    pub render: crate::cli::render::ExtremesFlags,
}

pub fn run(args: &CampaignArgs) -> anyhow::Result<()> {
    let controllers: Vec<StudyController> = args
        .controllers
        .iter()
        .map(|c| c.controller(false, &StrategyFlags::default()))
        .collect();
    let kinds: Vec<Varied> = args.scenarios.iter().map(|f| f.kind()).collect();
    let n = variations(args, kinds.len());
    let study = campaign::study_of(
        tact::sim::RobotSpec::wam(),
        controllers,
        &kinds,
        n,
        args.seed,
    )?;
    let threads = args.threads.map_or_else(default_threads, |j| j as usize);
    let names: Vec<&str> = kinds.iter().map(|k| k.name()).collect();
    println!(
        "tact campaign: {n} variations each of {} (seed {}), {} strategies, {} runs on {threads} worker(s)",
        names.join(", "),
        args.seed,
        args.controllers.len(),
        study.jobs().len()
    );
    if kinds.iter().any(|k| !FAMILIES.contains(k)) {
        println!(
            "tact campaign: the presets' heads may start inside d_min (the families' never do)"
        );
    }
    let started = Instant::now();
    let (records, study_profile) = study.run_profiled(None, threads, &TerminalBar::new("runs"))?;
    let wall = started.elapsed().as_secs_f64();
    let made_by = made_by(args, n);
    let mut files = write_study(&args.out, &records, &study.info(None), true, &made_by)?;
    let summary = CampaignSummary::new(&records, n, args.seed);
    let json = args.out.join("campaign.json");
    std::fs::write(&json, serde_json::to_string_pretty(&summary)? + "\n")?;
    let profile = CampaignProfile::new(&records, &study_profile, threads, wall);
    let profile_json = args.out.join("profile.json");
    std::fs::write(
        &profile_json,
        serde_json::to_string_pretty(&profile)? + "\n",
    )?;
    let profile_md = args.out.join("profile.md");
    std::fs::write(&profile_md, profile.markdown(&made_by))?;
    let md = args.out.join("campaign.md");
    let text = summary.markdown(&made_by) + "\n" + &profile.markdown_section();
    std::fs::write(&md, &text)?;
    files.extend([json, md, profile_json, profile_md]);
    files.extend(campaign::write_figures(
        &records,
        &summary,
        &args.out.join("figures"),
    )?);
    println!("{text}");
    println!(
        "{} runs in {wall:.1} s wall on {threads} worker(s)",
        records.len()
    );
    crate::cli::render::render_extremes(
        &study,
        &records,
        &args.render,
        &args.out,
        &args.out.join("campaign.md"),
        "tact campaign",
    )?;
    for f in files
        .iter()
        .filter(|f| !f.starts_with(args.out.join("plots")))
    {
        println!("  -> {}", f.display());
    }
    Ok(())
}

/// Variations per scenario: `--variations`, or `--runs` spread over the scenarios and strategies.
fn variations(args: &CampaignArgs, scenarios: usize) -> usize {
    match (args.variations, args.runs) {
        (Some(v), _) => v as usize,
        (None, Some(runs)) => (runs as usize).div_ceil((scenarios * args.controllers.len()).max(1)),
        (None, None) => DEFAULT_VARIATIONS,
    }
}

fn made_by(args: &CampaignArgs, variations: usize) -> String {
    let scenarios: Vec<String> = args
        .scenarios
        .iter()
        .filter_map(|c| c.to_possible_value().map(|v| v.get_name().to_string()))
        .collect();
    format!(
        "tact campaign --variations {variations} --scenarios {} --seed {} --controllers {}",
        scenarios.join(","),
        args.seed,
        args.controllers
            .iter()
            .filter_map(|c| c.to_possible_value().map(|v| v.get_name().to_string()))
            .collect::<Vec<_>>()
            .join(",")
    )
}
