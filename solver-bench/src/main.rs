//! `solver-bench`: times every control mode and QP solver of tact on the same recorded cycles.
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::Context;
use clap::{Parser, Subcommand};
use solver_bench::bench::{self, BenchOptions};
use solver_bench::record::{self, RecordOptions};

#[global_allocator]
static ALLOC: tact_alloc_count::CountingAllocator = tact_alloc_count::CountingAllocator;

/// Per-cycle timing of every control mode and QP solver of tact on the same recorded cycles.
///
/// Without a subcommand: records the two closed-loop runs afresh (a tray run with an early
/// inattentive intrusion and an ironing run with a push, mode (b) strict with the barrier; a few
/// seconds) unless --reuse finds them, then measures everything on them and prints a Markdown table.
#[derive(Debug, Parser)]
#[command(name = "solver-bench", version)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
    /// Folder of the recordings.
    #[arg(long, value_name = "DIR", default_value_os_t = default_dir())]
    recordings: PathBuf,
    /// Use the recordings already in DIR (in the current format) instead of recording afresh.
    #[arg(long)]
    reuse: bool,
    /// A small subset for CI: the first 400 cycles and 24 QP cycles of each recording, one pass.
    #[arg(long)]
    quick: bool,
    /// Passes over the recorded cycles (default 5; 1 with --quick).
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..=100))]
    passes: Option<u32>,
    /// Mode (b)'s primary solver for every level, in every mode (b) row but the
    /// `cycle/mode-b-*-clarabel` references: `active-set` (the exact active-set method after the
    /// checkpoints, Clarabel where it does not settle) or `clarabel` (Clarabel on every level).
    #[arg(long, value_enum, default_value_t = Solver::ActiveSet)]
    solver: Solver,
    /// Also write the results as JSON: rows {name, p50_us, p99_us, max_us, count}, ratios,
    /// allocations, fast paths, active constraints, solver agreement, machine.
    #[arg(long, value_name = "FILE")]
    json: Option<PathBuf>,
}

/// `--solver`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum Solver {
    ActiveSet,
    Clarabel,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Regenerate the recordings (runs the simulated closed loop).
    Record {
        /// Output folder.
        #[arg(long, value_name = "DIR")]
        out: PathBuf,
        /// Every N-th cycle carries its QPs.
        #[arg(long, value_name = "N", default_value_t = RecordOptions::default().qp_stride,
              value_parser = clap::value_parser!(usize))]
        qp_stride: usize,
    },
}

fn default_dir() -> PathBuf {
    let manifest = Path::new(env!("CARGO_MANIFEST_DIR"));
    manifest
        .parent()
        .unwrap_or(manifest)
        .join("target/solver-bench/recordings")
}

fn record(dir: &Path, stride: usize) -> anyhow::Result<()> {
    anyhow::ensure!(stride >= 1, "--qp-stride must be at least 1");
    let opts = RecordOptions {
        qp_stride: stride,
        ..RecordOptions::default()
    };
    eprintln!("solver-bench: recording into {}", dir.display());
    for r in record::record_all(dir, &opts)? {
        eprintln!(
            "solver-bench: {}: {} cycles, {} with QPs, {:.1} MB, {:.1} s (recorded QP inputs re-solved: max |Δτ| = {:.1e} N·m)",
            r.path.display(),
            r.cycles,
            r.qp_cycles,
            r.bytes as f64 / 1e6,
            r.wall_s,
            r.replay_max_dtau
        );
    }
    Ok(())
}

fn main() -> anyhow::Result<()> {
    let cli = Cli::parse();
    if let Some(Command::Record { out, qp_stride }) = &cli.command {
        return record(out, *qp_stride);
    }
    let started = Instant::now();
    let reused = if cli.reuse && record::present(&cli.recordings) {
        match record::load_all(&cli.recordings) {
            Ok(recs) => Some(recs),
            Err(e) => {
                eprintln!("solver-bench: not reusing the recordings: {e:#}");
                None
            }
        }
    } else {
        None
    };
    let recs = match reused {
        Some(recs) => recs,
        None => {
            record(&cli.recordings, RecordOptions::default().qp_stride)?;
            record::load_all(&cli.recordings)?
        }
    };
    let mut opts = if cli.quick {
        BenchOptions::quick()
    } else {
        BenchOptions::full()
    };
    if let Some(p) = cli.passes {
        opts.passes = p as usize;
    }
    opts.solver = match cli.solver {
        Solver::ActiveSet => tact_qp::LevelSolverKind::ActiveSet,
        Solver::Clarabel => tact_qp::LevelSolverKind::Clarabel,
    };
    let report = bench::run(&recs, &opts, &mut |msg| {
        eprintln!(
            "solver-bench: [{:5.1} s] {msg}",
            started.elapsed().as_secs_f64()
        )
    })?;
    print!("{}", solver_bench::report::markdown(&report));
    if let Some(path) = &cli.json {
        let text = serde_json::to_string_pretty(&report)?;
        std::fs::write(path, text).with_context(|| format!("writing {}", path.display()))?;
        eprintln!("solver-bench: wrote {}", path.display());
    }
    eprintln!(
        "solver-bench: done in {:.1} s",
        started.elapsed().as_secs_f64()
    );
    Ok(())
}
