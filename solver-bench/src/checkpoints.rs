//! What each of tact-qp's checkpoints (`tact_qp::Checkpoint`) is worth on the recordings: how
//! often the cascade tries it and how often it certifies its level (one pass), and mode (b)'s
//! cycle time with it and without it, the two controllers interleaved pass by pass so that the
//! machine's drift falls on both alike.
use serde::Serialize;
use tact_qp::{Checkpoint, Checkpoints, LevelSolverKind, Resolution};
use tact_sim::run::TaskSetup;

use crate::bench::replay;
use crate::format::Recording;
use crate::record::prioritized;
use crate::stats::Samples;

/// One checkpoint in one resolution.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CheckpointStats {
    /// `mode-b-strict` or `mode-b-weighted`.
    pub mode: String,
    /// The checkpoint's name (`Checkpoint::name`).
    pub checkpoint: String,
    /// Cycles of one pass over the recordings.
    pub cycles: usize,
    /// Attempts and hits in that pass (a checkpoint that does not apply to a level is not
    /// tried there).
    pub tried: u64,
    pub hit: u64,
    /// hit / tried.
    pub hit_rate: f64,
    /// The cycle [µs], every checkpoint on, and with this one left out (the same passes).
    pub with_p50_us: f64,
    pub with_p99_us: f64,
    pub without_p50_us: f64,
    pub without_p99_us: f64,
    /// The same cycles timed with and without the checkpoint, over the cycles where it hits
    /// (every pass): their p50 [µs] each way.
    pub hit_cycles_with_p50_us: f64,
    pub hit_cycles_without_p50_us: f64,
    /// Cycles that reach Clarabel in one pass without the checkpoint (with it: see the fast-path
    /// table).
    pub without_clarabel_cycles: usize,
}

/// A recording to replay, its task and how many of its cycles.
pub struct Replayed<'a> {
    pub rec: &'a Recording,
    pub setup: &'a TaskSetup,
    pub cycles: usize,
}

/// Every checkpoint of both resolutions, `passes` passes each.
pub fn measure(
    recs: &[Replayed],
    passes: usize,
    progress: &mut dyn FnMut(&str),
) -> anyhow::Result<Vec<CheckpointStats>> {
    let mut out = Vec::new();
    for (resolution, mode) in [
        (Resolution::Strict, "mode-b-strict"),
        (Resolution::Weighted, "mode-b-weighted"),
    ] {
        for c in Checkpoint::ALL {
            progress(&format!("checkpoint {} ({mode})", c.name()));
            out.push(one(recs, passes, resolution, mode, c)?);
        }
    }
    Ok(out)
}

fn one(
    recs: &[Replayed],
    passes: usize,
    resolution: Resolution,
    mode: &str,
    c: Checkpoint,
) -> anyhow::Result<CheckpointStats> {
    let total: usize = recs.iter().map(|r| r.cycles).sum();
    let (mut with, mut without) = (
        Samples::with_capacity(total * passes),
        Samples::with_capacity(total * passes),
    );
    let (mut tried, mut hit, mut clarabel) = (0, 0, 0);
    let (mut hit_with, mut hit_without) = (Vec::new(), Vec::new());
    for r in recs {
        let mut on = prioritized(r.setup, resolution, r.rec.run.barrier)?;
        let mut off = prioritized(r.setup, resolution, r.rec.run.barrier)?;
        on.qp_mut().set_level_solver(LevelSolverKind::ActiveSet);
        off.qp_mut().set_level_solver(LevelSolverKind::ActiveSet);
        off.qp_mut().set_checkpoints(Checkpoints::ALL.without(c));
        for pass in 0..passes {
            let before = on.qp().telemetry().checkpoints;
            let (start_with, start_without) = (with.ns.len(), without.ns.len());
            let mut hits = Vec::with_capacity(r.cycles);
            let mut last = before.hit[c.index()];
            replay(&mut on, r.rec, r.cycles, &mut with, |_, on| {
                let now = on.qp().telemetry().checkpoints.hit[c.index()];
                hits.push(now > last);
                last = now;
            });
            if pass == 0 {
                let after = on.qp().telemetry().checkpoints;
                tried += after.tried[c.index()] - before.tried[c.index()];
                hit += after.hit[c.index()] - before.hit[c.index()];
            }
            replay(&mut off, r.rec, r.cycles, &mut without, |_, off| {
                if pass == 0 && off.qp().telemetry().solver_calls > 0 {
                    clarabel += 1;
                }
            });
            for (k, &h) in hits.iter().enumerate() {
                if h {
                    hit_with.push(with.ns[start_with + k]);
                    hit_without.push(without.ns[start_without + k]);
                }
            }
        }
    }
    let (w, wo) = (with.row("with"), without.row("without"));
    Ok(CheckpointStats {
        mode: mode.to_string(),
        checkpoint: c.name().to_string(),
        cycles: total,
        tried,
        hit,
        hit_rate: if tried > 0 {
            hit as f64 / tried as f64
        } else {
            f64::NAN
        },
        with_p50_us: w.p50_us,
        with_p99_us: w.p99_us,
        without_p50_us: wo.p50_us,
        without_p99_us: wo.p99_us,
        hit_cycles_with_p50_us: median_us(&mut hit_with),
        hit_cycles_without_p50_us: median_us(&mut hit_without),
        without_clarabel_cycles: clarabel,
    })
}

/// The median of `ns` [ns] in µs (NaN when empty).
fn median_us(ns: &mut [u64]) -> f64 {
    if ns.is_empty() {
        return f64::NAN;
    }
    ns.sort_unstable();
    ns[(ns.len() - 1) / 2] as f64 * 1e-3
}
