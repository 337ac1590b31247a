//! `tact campaign`: the randomised safety campaign in one command (docs/method.md §6.8). The tray task on
//! the WAM under N variations each of `walk-through` and `intrude`, drawn from the seed and the same for
//! every strategy, with the study's folder (runs.csv, study.json, summary, plots, variations/) and the
//! campaign's own counts (`campaign.json`, `campaign.md`) and figures (`figures/`).
use std::path::PathBuf;
use std::time::Instant;

use clap::{Args, ValueEnum};
use tact::study::campaign::{self, CampaignSummary};
use tact::study::folder::write_study;
use tact::study::parallel::default_threads;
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

#[derive(Args)]
#[command(
    after_help = "Writes into DIR: campaign.md and campaign.json (the counts per strategy and \
each claim, held or not), figures/closest-vs-speed, figures/closest-cdf-fast and \
figures/intrude-closest-vs-offset (.svg and .png), and the study's folder: runs.csv with every run's drawn \
parameters, runs.json, study.json, summary.csv, summary.md, plots/, variations/*.toml (each variation as a \
scenario file: `tact simulate --task tray --controller C --seed S --scenario DIR/variations/F.toml` \
replays a run)."
)]
pub struct CampaignArgs {
    /// Variations of each scenario (walk-through and intrude): 2N runs per strategy.
    #[arg(long, value_name = "N", default_value_t = 500,
          value_parser = clap::value_parser!(u64).range(1..=100_000))]
    pub variations: u64,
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
    let n = args.variations as usize;
    let study = campaign::study(tact::sim::RobotSpec::wam(), controllers, n, args.seed)?;
    let threads = args.threads.map_or_else(default_threads, |j| j as usize);
    println!(
        "tact campaign: {n} variations each of walk-through and intrude (seed {}), {} strategies, {} runs \
         on {threads} worker(s)",
        args.seed,
        args.controllers.len(),
        study.jobs().len()
    );
    let started = Instant::now();
    let records = study.run(None, threads, &TerminalBar::new("runs"))?;
    let wall = started.elapsed().as_secs_f64();
    let made_by = made_by(args);
    let mut files = write_study(&args.out, &records, &study.info(None), true, &made_by)?;
    let summary = CampaignSummary::new(&records, n, args.seed);
    let json = args.out.join("campaign.json");
    std::fs::write(&json, serde_json::to_string_pretty(&summary)? + "\n")?;
    let md = args.out.join("campaign.md");
    let text = summary.markdown(&made_by);
    std::fs::write(&md, &text)?;
    files.extend([json, md]);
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

fn made_by(args: &CampaignArgs) -> String {
    format!(
        "tact campaign --variations {} --seed {} --controllers {}",
        args.variations,
        args.seed,
        args.controllers
            .iter()
            .filter_map(|c| c.to_possible_value().map(|v| v.get_name().to_string()))
            .collect::<Vec<_>>()
            .join(",")
    )
}
