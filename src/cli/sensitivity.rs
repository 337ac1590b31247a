//! `tact sensitivity`: the claims' margins with one design choice varied at a time around the defaults
//! ([`tact::study::sensitivity`], docs/method.md §7).
use std::path::PathBuf;
use std::time::Instant;

use anyhow::bail;
use clap::Args;
use tact::study::TerminalBar;
use tact::study::parallel::default_threads;
use tact::study::sensitivity::{CHOICES, Choice, markdown, run as run_all, variations, write};

use crate::cli::simulate::robot_spec;

fn choice_names() -> String {
    CHOICES
        .iter()
        .map(|(_, n)| *n)
        .collect::<Vec<_>>()
        .join(", ")
}

/// `--vary NAME` or `NAME=v1,v2,…`.
fn parse_vary(s: &str) -> Result<(Choice, Option<Vec<f64>>), String> {
    let (name, values) = match s.split_once('=') {
        Some((n, v)) => (n, Some(v)),
        None => (s, None),
    };
    let choice = Choice::parse(name).ok_or_else(|| {
        format!(
            "`{name}` is not a design choice (one of {})",
            choice_names()
        )
    })?;
    let values = values
        .map(|v| {
            v.split(',')
                .map(|x| match x.trim().parse::<f64>() {
                    Ok(f) if f.is_finite() && f > 0.0 => Ok(f),
                    _ => Err(format!("`{x}` is not a positive finite value of {name}")),
                })
                .collect::<Result<Vec<_>, _>>()
        })
        .transpose()?;
    Ok((choice, values))
}

#[derive(Args)]
#[command(
    after_help = "Writes DIR/sensitivity.csv and DIR/sensitivity.md: a row per configuration, each \
    claim's measure over its threshold (≥ 1: it holds) under mode (a) and mode (b) strict."
)]
pub struct SensitivityArgs {
    /// The robot: `wam`, `panda` or a URDF file (default: the WAM).
    #[arg(long, value_name = "NAME|PATH")]
    pub robot: Option<PathBuf>,
    /// A design choice to vary, with its values (`NAME=v1,v2,…`) or its default sweep (`NAME`), repeatable:
    /// reg-rel, range-ratio, sigma-gaze, activation, kv, demos, seed. Default: every choice, each over
    /// its default sweep (two values below and two above the default).
    #[arg(long, value_name = "NAME[=V,...]", value_parser = parse_vary)]
    pub vary: Vec<(Choice, Option<Vec<f64>>)>,
    /// Parallel configurations (default: the number of cores).
    #[arg(long, value_name = "J", value_parser = clap::value_parser!(u64).range(1..=256))]
    pub jobs: Option<u64>,
    /// Output folder.
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
}

pub fn run(args: &SensitivityArgs) -> anyhow::Result<()> {
    let robot = robot_spec(args.robot.as_deref())?;
    let choices: Vec<_> = if args.vary.is_empty() {
        CHOICES.iter().map(|(c, _)| (*c, None)).collect()
    } else {
        args.vary.clone()
    };
    let vs = variations(&robot, &choices);
    if vs.len() < 2 {
        bail!("nothing to vary: every value given is the default");
    }
    let threads = args.jobs.map_or_else(default_threads, |j| j as usize);
    let started = Instant::now();
    let rows = run_all(&robot, &vs, threads, &TerminalBar::new("configurations"))?;
    let mut made_by = format!("tact sensitivity --out {}", args.out.display());
    if let Some(r) = &args.robot {
        made_by.push_str(&format!(" --robot {}", r.display()));
    }
    for (c, values) in &choices {
        if args.vary.is_empty() {
            break;
        }
        match values {
            Some(v) => made_by.push_str(&format!(
                " --vary {}={}",
                c.name(),
                v.iter().map(f64::to_string).collect::<Vec<_>>().join(",")
            )),
            None => made_by.push_str(&format!(" --vary {}", c.name())),
        }
    }
    let files = write(&args.out, &rows, &made_by)?;
    println!("{}", markdown(&rows));
    println!(
        "{} configurations in {:.1} s wall on {threads} worker(s)",
        rows.len(),
        started.elapsed().as_secs_f64()
    );
    for f in files {
        println!("  wrote {}", f.display());
    }
    Ok(())
}
