//! Mode (b)'s cycle budget on the recorded cycles: the controller as it runs on the robot
//! (Clarabel's per-solve time limit and the cycle budget on), at the default budget and at an
//! artificially small one, with how far past its budget any cycle returned.
use serde::Serialize;
use tact_control::{Controller, CycleInput};
use tact_qp::{DeadlineCause, Resolution};
use tact_sim::run::TaskSetup;

use crate::format::Recording;
use crate::record::prioritized;
use crate::stats::{Samples, percentile};
use tact_control::{Instrumented, InstrumentedController};

/// The artificially small budget, as a fraction of the 1 ms period: below the time of most
/// Clarabel solves, above the fast paths' median.
pub const SMALL_BUDGET: f64 = 0.03;

/// Mode (b) as on the robot: tact-qp's default Clarabel time limit, and the budget `fraction` of
/// the period.
pub fn budgeted(
    setup: &TaskSetup,
    resolution: Resolution,
    barrier: bool,
    fraction: f64,
) -> anyhow::Result<tact_control::Prioritized> {
    let mut c = prioritized(setup, resolution, barrier)?;
    let mut settings = c.qp().settings().clone();
    settings.solver.time_limit = tact_qp::SolverSettings::default().time_limit;
    settings.budget = Some(fraction);
    *c.qp_mut() = tact_qp::QpController::new(c.qp().problem().clone(), settings)?;
    Ok(c)
}

/// One budget's replay of every recorded cycle.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DeadlineRun {
    /// Row name of its timings.
    pub name: String,
    pub resolution: String,
    /// The budget \[µs\].
    pub budget_us: f64,
    pub cycles: usize,
    /// Deadline events (cycles), and by cause.
    pub events: u64,
    pub before_solve: u64,
    pub in_solve: u64,
    /// Events that returned the fallback torque (level 1 unfinished).
    pub fell_back: u64,
    /// Fallbacks of any other kind (a solver failure, Clarabel's own time limit).
    pub other_fallbacks: u64,
    /// How far past the budget a cycle returned \[µs\] (0 when in time): p99 and max over every
    /// cycle, and the max over the cycles with an event.
    pub overshoot_p99_us: f64,
    pub overshoot_max_us: f64,
    pub overshoot_max_event_us: f64,
    /// Largest excess of a torque over its effort limit and of a torque step over its rate limit
    /// \[N·m\] (0: every torque within its limits).
    pub effort_excess_nm: f64,
    pub rate_excess_nm: f64,
}

/// Replays the first `cycles` cycles of each recording `passes` times through mode (b) with the
/// real-time settings (tact-qp's default Clarabel time limit) and the budget `fraction` of the
/// period.
pub fn replay_with_budget(
    recordings: &[(&Recording, &TaskSetup, usize)],
    resolution: Resolution,
    fraction: f64,
    passes: usize,
    name: &str,
) -> anyhow::Result<(Samples, DeadlineRun)> {
    let total: usize = recordings.iter().map(|r| r.2).sum();
    let mut s = Samples::with_capacity(total * passes);
    let mut run = DeadlineRun {
        name: name.to_string(),
        resolution: format!("{resolution:?}").to_lowercase(),
        budget_us: 0.0,
        cycles: 0,
        events: 0,
        before_solve: 0,
        in_solve: 0,
        fell_back: 0,
        other_fallbacks: 0,
        overshoot_p99_us: 0.0,
        overshoot_max_us: 0.0,
        overshoot_max_event_us: 0.0,
        effort_excess_nm: 0.0,
        rate_excess_nm: 0.0,
    };
    let mut overshoot = Vec::with_capacity(total * passes);
    for &(rec, setup, count) in recordings {
        let mut c = budgeted(setup, resolution, rec.run.barrier, fraction)?;
        let problem = c.qp().problem().clone();
        let budget_ns = fraction * problem.dt * 1e9;
        run.budget_us = budget_ns * 1e-3;
        let n = problem.n();
        let mut prev = vec![0.0; n];
        for _ in 0..passes {
            c.reset();
            let mut first = true;
            for cyc in rec.cycles.iter().take(count) {
                let input = CycleInput {
                    time: cyc.time,
                    q: cyc.q.as_slice(),
                    qd: cyc.qd.as_slice(),
                    head: cyc.head.map(|h| h.sample()),
                };
                s.time(|| c.cycle(&input)[0]);
                let ns = *s.ns.last().unwrap_or(&0) as f64;
                let over = (ns - budget_ns).max(0.0);
                overshoot.push(over as u64);
                run.cycles += 1;
                let qt = c.qp().telemetry();
                s.iterations.push(
                    qt.levels
                        .iter()
                        .chain([&qt.weighted])
                        .map(|l| l.iterations)
                        .max()
                        .unwrap_or(0),
                );
                if let Some(e) = qt.deadline {
                    run.events += 1;
                    match e.cause {
                        DeadlineCause::BeforeSolve(_) => run.before_solve += 1,
                        DeadlineCause::InSolve(_) => run.in_solve += 1,
                    }
                    if e.answer.is_none() {
                        run.fell_back += 1;
                    }
                    run.overshoot_max_event_us = run.overshoot_max_event_us.max(over * 1e-3);
                } else if c.telemetry().outcome.is_fallback() {
                    run.other_fallbacks += 1;
                }
                let tau = c.torques();
                for i in 0..n {
                    let effort = (tau[i] - problem.tau_max[i]).max(problem.tau_min[i] - tau[i]);
                    run.effort_excess_nm = run.effort_excess_nm.max(effort.max(0.0));
                    if !first {
                        let step = (tau[i] - prev[i]).abs() - problem.dtau_max(i);
                        run.rate_excess_nm = run.rate_excess_nm.max(step.max(0.0));
                    }
                }
                prev.copy_from_slice(tau);
                first = false;
            }
        }
    }
    overshoot.sort_unstable();
    run.overshoot_p99_us = percentile(&overshoot, 0.99) * 1e-3;
    run.overshoot_max_us = overshoot.last().map_or(0.0, |&v| v as f64 * 1e-3);
    Ok((s, run))
}
