//! `tact figures`: regenerates every figure of Calinon, Sardellitti and Caldwell (IROS 2010), and one the
//! paper could not make, as SVG and PNG (crate `tact-figures`), with the numbers they show in
//! `numbers.json`. The committed copies live in `papers/calinon2010/figures/`.
use std::path::PathBuf;
use std::time::Instant;

use anyhow::Context;
use clap::Args;
use tact_figures::{FIGURES, Settings, generate, write_numbers};

#[derive(Args)]
#[command(after_help = figure_list())]
pub struct FiguresArgs {
    /// Output folder (created if missing).
    #[arg(long, value_name = "DIR", default_value = "papers/calinon2010/figures")]
    pub out: PathBuf,
    /// Less data per figure (2 stochastic reproductions, every closed-loop run cut at 30 % of the
    /// movement): to check that the figures are made, not to read them.
    #[arg(long)]
    pub quick: bool,
    /// Parallel closed-loop runs (default: the number of cores). The figures do not depend on it.
    #[arg(long, value_name = "J", value_parser = clap::value_parser!(u64).range(1..=256))]
    pub jobs: Option<u64>,
}

fn figure_list() -> String {
    let mut s = String::from("Figures (each as NAME.svg and NAME.png):\n");
    for (name, what) in FIGURES {
        s.push_str(&format!("  {name:<18} {what}\n"));
    }
    s.push_str("  numbers.json       the numbers the figures show");
    s
}

pub fn run(args: &FiguresArgs) -> anyhow::Result<()> {
    let mut settings = Settings {
        quick: args.quick,
        ..Settings::default()
    };
    if let Some(j) = args.jobs {
        settings.threads = j as usize;
    }
    let started = Instant::now();
    println!(
        "tact figures: {} figures into {}{}",
        FIGURES.len(),
        args.out.display(),
        if args.quick { " (quick)" } else { "" }
    );
    let generated = generate(&args.out, &settings, |name| println!("  {name} ..."))
        .context("making the figures")?;
    let numbers = write_numbers(&args.out, &generated.numbers)?;
    for (name, secs) in &generated.seconds {
        println!("  {name:<18} {secs:>6.1} s");
    }
    for f in generated.files.iter().chain(std::iter::once(&numbers)) {
        println!("  wrote {}", f.display());
    }
    println!("done in {:.1} s", started.elapsed().as_secs_f64());
    Ok(())
}
