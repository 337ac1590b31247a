//! What a run measured, as the report and the JSON hold it.
use serde::Serialize;
use tact_qp::LevelStatus;

use crate::bench::{Agreement, Disagreement, Tolerance};
use crate::machine::Machine;
use crate::stats::{Allocations, Row};

/// A ratio of two rows.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Ratio {
    pub name: String,
    pub numerator: String,
    pub denominator: String,
    pub p50: f64,
    pub p99: f64,
}

/// Fast paths of one mode.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FastPath {
    pub mode: String,
    pub cycles: usize,
    /// Cycles in which Clarabel never ran.
    pub cycles_without_solver: usize,
    pub hit_rate: f64,
    /// Per level (or the weighted QP): fast-path hits, Clarabel solves, inactive.
    pub levels: Vec<LevelFastPath>,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LevelFastPath {
    pub level: String,
    pub fast: usize,
    pub solved: usize,
    pub failed: usize,
    pub inactive: usize,
    /// fast / (fast + solved + failed).
    pub hit_rate: f64,
}

/// Fractions of cycles with active constraints.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ActiveFractions {
    pub recording: String,
    /// `all cycles` or `QP cycles`.
    pub over: String,
    pub cycles: usize,
    pub effort_limit: f64,
    pub rate_limit: f64,
    /// Effort or rate limit.
    pub torque_limits: f64,
    pub barrier_enabled: f64,
    pub barrier_active: f64,
    /// Level-1 rows not satisfiable (s* > 0).
    pub hard_infeasible: f64,
    pub safety_active: f64,
    /// Closed-loop cycles in which Clarabel ran.
    pub clarabel_called: f64,
}

/// Consistency checks of the run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Checks {
    /// max |τ_tact − (τ_mujoco + armature ∘ q̈)| over the RNEA states [N·m] (mj_rne leaves the
    /// armature out).
    pub rnea_max_diff_nm: f64,
    /// max |M_tact − M_mujoco| (entries, armature included in both) over the same states [kg·m²].
    pub mass_matrix_max_diff: f64,
    /// max |τ_replay − τ_recorded| of mode (b) strict replayed on the recorded states [N·m].
    pub replay_max_dtau_nm: f64,
    /// max |τ − τ_reference| [N·m] over every recorded QP input, strict and weighted, fast paths
    /// on and off: tact-qp's solver settings against [`reference_solver_settings`] (the settings
    /// before the tuning).
    pub reference_settings_max_dtau_nm: f64,
    /// max |x_replay − x_recorded| of Clarabel on the exported QPs.
    pub clarabel_replay_max_dx: f64,
    /// p50 and p99 of Clarabel's data update (update_P/q/A/b) alone, included in the
    /// `clarabel/*` rows \[µs\].
    pub clarabel_update_p50_us: f64,
    pub clarabel_update_p99_us: f64,
    /// Whether heap allocations were counted (the counting allocator is installed).
    pub allocations_counted: bool,
}

/// What a recording contributed.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RecordingSummary {
    pub name: String,
    pub task: String,
    pub scenario: String,
    pub cycles: usize,
    pub cycles_used: usize,
    pub qp_cycles: usize,
    pub qp_cycles_used: usize,
    pub qps_used: usize,
}

/// Everything a run measured.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Report {
    pub format: String,
    pub quick: bool,
    pub passes: usize,
    pub machine: Machine,
    pub recordings: Vec<RecordingSummary>,
    pub rows: Vec<Row>,
    pub ratios: Vec<Ratio>,
    pub allocations: Vec<Allocations>,
    pub fast_paths: Vec<FastPath>,
    /// Each checkpoint's attempts, hits and worth in time.
    pub checkpoints: Vec<crate::checkpoints::CheckpointStats>,
    pub active: Vec<ActiveFractions>,
    pub tolerance: Tolerance,
    pub agreement: Vec<Agreement>,
    pub disagreements: Vec<Disagreement>,
    pub checks: Checks,
    /// Whole undisturbed tray runs in MuJoCo per mode: the real-time factor.
    pub closed_loop: Vec<crate::closed_loop::ClosedLoop>,
    /// Mode (b) under its cycle budget (default and small).
    pub deadline: Vec<crate::deadline::DeadlineRun>,
    /// Problems of [`PROBLEMS`] that Clarabel never solved in the recordings (no rows for them).
    pub absent_problems: Vec<String>,
    pub wall_s: f64,
}

/// Rows every run has, in the order of the report (then `clarabel/<problem>` and
/// `<osqp config>/<problem>` for every problem of [`PROBLEMS`] that the recordings hold).
pub fn core_rows() -> Vec<String> {
    [
        "rnea/tact",
        "rnea/mujoco",
        "rnea/tact-positions-precomputed",
        "rnea/mujoco-positions-precomputed",
        "crba/tact",
        "crba/mujoco",
        "crba/tact-positions-precomputed",
        "crba/mujoco-positions-precomputed",
        "cycle/mode-a",
        "cycle/mode-b-strict",
        "cycle/mode-b-weighted",
        "cycle/mode-b-strict-fastest-pass",
        "cycle/mode-b-weighted-fastest-pass",
        "cycle/mode-b-strict-clarabel",
        "cycle/mode-b-weighted-clarabel",
        "cycle/mode-b-strict-budget-default",
        "cycle/mode-b-weighted-budget-default",
        "cycle/mode-b-strict-budget-small",
        "cycle/mode-b-weighted-budget-small",
        "qp-solve/strict",
        "qp-solve/weighted",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect()
}

pub(crate) fn level_stats(name: &str, s: &[LevelStatus]) -> LevelFastPath {
    let count = |f: &dyn Fn(&LevelStatus) -> bool| s.iter().filter(|x| f(x)).count();
    let fast = count(&|x| *x == LevelStatus::FastPath);
    let solved = count(&|x| *x == LevelStatus::Solved);
    let failed = count(&|x| matches!(x, LevelStatus::Failed(_)));
    let inactive = count(&|x| *x == LevelStatus::Inactive);
    let ran = fast + solved + failed;
    LevelFastPath {
        level: name.to_string(),
        fast,
        solved,
        failed,
        inactive,
        hit_rate: if ran > 0 {
            fast as f64 / ran as f64
        } else {
            f64::NAN
        },
    }
}

pub(crate) fn frac(num: usize, den: usize) -> f64 {
    if den == 0 {
        f64::NAN
    } else {
        num as f64 / den as f64
    }
}

pub(crate) fn active_fractions(
    name: &str,
    over: &str,
    cycles: &[&crate::format::Cycle],
) -> ActiveFractions {
    let n = cycles.len();
    let c = |f: &dyn Fn(&crate::format::Active) -> bool| {
        frac(cycles.iter().filter(|x| f(&x.active)).count(), n)
    };
    ActiveFractions {
        recording: name.to_string(),
        over: over.to_string(),
        cycles: n,
        effort_limit: c(&|a| a.effort),
        rate_limit: c(&|a| a.rate),
        torque_limits: c(&|a| a.effort || a.rate),
        barrier_enabled: c(&|a| a.barrier_enabled),
        barrier_active: c(&|a| a.barrier),
        hard_infeasible: c(&|a| a.hard_violation > 0.0),
        safety_active: c(&|a| a.safety),
        clarabel_called: c(&|a| a.solver_calls > 0),
    }
}
