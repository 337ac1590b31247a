//! `tact-fuzz`: runs the fuzz targets and prints their table.
use std::path::PathBuf;
use std::time::Duration;

use clap::Parser;
use tact_fuzz::{RunOptions, TARGETS, runner};

#[global_allocator]
static GLOBAL: tact_alloc_count::CountingAllocator = tact_alloc_count::CountingAllocator;

/// Fuzzes every file tact reads and both controllers' cycle; prints, per target, the inputs tried,
/// the distinct outcomes, and the panics, hangs and non-finite results (all of which must be 0).
#[derive(Parser, Debug)]
#[command(version)]
struct Args {
    /// A target, or `all`: urdf, demos-csv, model-json, recording, study-merge, scenario,
    /// scenario-file, head-datagram, states-mode-a, states-mode-b-strict, states-mode-b-weighted.
    #[arg(long, default_value = "all")]
    target: String,
    /// Inputs per target.
    #[arg(long, default_value_t = 10_000)]
    count: u64,
    /// Seed of every input (input i of a target is drawn from the seed, the target and i alone).
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Worker threads per target.
    #[arg(long, default_value_t = 1)]
    threads: usize,
    /// An input that takes longer than this many seconds is a hang.
    #[arg(long, default_value_t = 2.0)]
    time_limit: f64,
    /// Run input I alone (with --target and --seed) and print it and its outcome.
    #[arg(long, value_name = "I")]
    replay: Option<u64>,
    /// Where inputs that crash, hang or give a non-finite result are written.
    #[arg(long, default_value = "target/fuzz-crashes")]
    crash_dir: PathBuf,
    /// Also write the reports as JSON.
    #[arg(long, value_name = "PATH")]
    json: Option<PathBuf>,
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
}

fn main() -> anyhow::Result<()> {
    let args = Args::parse();
    anyhow::ensure!(
        args.time_limit.is_finite() && args.time_limit > 0.0,
        "--time-limit must be a positive number of seconds"
    );
    let names: Vec<&str> = if args.target == "all" {
        TARGETS.to_vec()
    } else {
        args.target.split(',').collect()
    };
    if let Some(index) = args.replay {
        for name in &names {
            let t = tact_fuzz::target(name)?;
            let mut w = t.worker(0)?;
            let mut rng = tact_fuzz::mutate::Rng::for_case(args.seed, t.name(), index);
            let outcome = w.run(&mut rng, index);
            println!("{}", String::from_utf8_lossy(&w.last_input()));
            println!("{name} input {index}: {outcome:?}");
        }
        return Ok(());
    }
    let opts = RunOptions {
        count: args.count,
        seed: args.seed,
        threads: args.threads.max(1),
        time_limit: Duration::from_secs_f64(args.time_limit),
        abort_after: Duration::from_secs_f64((30.0 * args.time_limit).max(60.0)),
        crash_dir: Some(args.crash_dir.clone()),
        progress: !args.quiet,
    };
    let mut reports = Vec::new();
    for name in &names {
        let t = tact_fuzz::target(name)?;
        let r = runner::run(&*t, &opts)?;
        if args.quiet {
            eprintln!(
                "{name}: {} inputs, {} outcomes, {} panics, {} hangs, {} non-finite, {:.0} s",
                r.inputs,
                r.distinct(),
                r.panics,
                r.hangs,
                r.non_finite,
                r.seconds
            );
        }
        for f in &r.findings {
            eprintln!(
                "{name}: {} at input {}: {} ({})",
                f.kind,
                f.index,
                f.message,
                f.file
                    .as_ref()
                    .map_or("not saved".into(), |p| p.display().to_string())
            );
        }
        reports.push(r);
        if let Some(p) = &args.json {
            std::fs::write(p, serde_json::to_string_pretty(&reports)? + "\n")?;
        }
    }
    print!("{}", runner::table(&reports));
    let c = runner::counters(&reports);
    if !c.is_empty() {
        println!("\n{c}");
    }
    let bad: Vec<&str> = reports
        .iter()
        .filter(|r| !r.clean())
        .map(|r| r.target.as_str())
        .collect();
    anyhow::ensure!(bad.is_empty(), "findings in {}", bad.join(", "));
    Ok(())
}
