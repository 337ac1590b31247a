//! Where a campaign's time goes (`profile.json`, `profile.md`, and a section of `campaign.md`): each run's
//! loop timed section by section ([`RunProfile`]: MuJoCo, the controller, the true head's closest point,
//! the metrics, the log), the undisturbed references, the learning and the scenes; the cost per simulated
//! second against the floor of MuJoCo's step plus the controller's cycle; and the wall time a campaign of
//! 10⁴ runs of the same mix would take on the same workers.
use std::fmt::Write as _;

use serde::{Deserialize, Serialize};
use tact_sim::run::RunProfile;

use crate::record::RunRecord;
use crate::study::StudyProfile;

/// The size the projection is made for: `tact campaign --runs 10000`.
pub const PROJECTED_RUNS: usize = 10_000;

/// A campaign's time, summed over its runs and workers.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct CampaignProfile {
    pub runs: usize,
    pub threads: usize,
    /// The campaign's wall time, writing excluded \[s\].
    pub wall_s: f64,
    /// Simulated time of the runs (references excluded) \[s\].
    pub simulated_s: f64,
    /// The runs' loops, section by section, summed over runs \[s\] (CPU time of the workers).
    pub runs_profile: RunProfile,
    /// The learning, the scenes, the references.
    pub study: StudyProfile,
    /// Every worker-second of the runs and references per simulated second of the runs.
    pub cost_per_simulated_s: f64,
    /// MuJoCo's step plus the controller's cycle per simulated second: the floor a campaign approaches.
    pub floor_per_simulated_s: f64,
    /// cost / floor.
    pub ratio_to_floor: f64,
    /// Wall time per run on `threads` workers \[s\].
    pub wall_per_run_s: f64,
    /// [`PROJECTED_RUNS`] runs of the same mix on `threads` workers \[s\]: the learning and the scenes once,
    /// the rest in proportion to the runs.
    pub projected_wall_s: f64,
}

impl CampaignProfile {
    /// The profile of a campaign's `records` and its `study` profile, run on `threads` workers in
    /// `wall_s` seconds.
    pub fn new(records: &[RunRecord], study: &StudyProfile, threads: usize, wall_s: f64) -> Self {
        let runs_profile = study.runs_profile;
        let simulated_s: f64 = records.iter().map(|r| r.simulated_s).sum();
        let per_sim = |s: f64| {
            if simulated_s > 0.0 {
                s / simulated_s
            } else {
                f64::NAN
            }
        };
        let cost = per_sim(runs_profile.total_s + study.references_wall_s);
        let floor = per_sim(runs_profile.mujoco_s + runs_profile.controller_s);
        let fixed = study.learn_s + study.scenes_s;
        let runs = records.len();
        let per_run = if runs > 0 {
            (wall_s - fixed).max(0.0) / runs as f64
        } else {
            f64::NAN
        };
        Self {
            runs,
            threads,
            wall_s,
            simulated_s,
            runs_profile,
            study: *study,
            cost_per_simulated_s: cost,
            floor_per_simulated_s: floor,
            ratio_to_floor: cost / floor,
            wall_per_run_s: per_run,
            projected_wall_s: fixed + per_run * PROJECTED_RUNS as f64,
        }
    }

    /// The section of `campaign.md`: the breakdown and the ratio.
    pub fn markdown_section(&self) -> String {
        let mut s = String::new();
        let p = &self.runs_profile;
        let steps = p.steps.max(1) as f64;
        let total =
            p.total_s + self.study.references_wall_s + self.study.learn_s + self.study.scenes_s;
        let _ = writeln!(
            s,
            "## Where the time went\n\n{} runs, {:.0} s simulated, in {:.1} s wall on {} worker(s) \
             ({:.3} s per run). Worker-seconds, summed over runs:\n",
            self.runs, self.simulated_s, self.wall_s, self.threads, self.wall_per_run_s
        );
        let _ = writeln!(
            s,
            "| part | s | share | µs per simulated step |\n| --- | ---: | ---: | ---: |"
        );
        let row = |s: &mut String, name: &str, v: f64, per_step: bool| {
            let per = if per_step {
                format!("{:.2}", v / steps * 1e6)
            } else {
                "—".into()
            };
            let _ = writeln!(
                s,
                "| {name} | {v:.2} | {:.1} % | {per} |",
                100.0 * v / total.max(1e-12)
            );
        };
        row(&mut s, "MuJoCo step", p.mujoco_s, true);
        row(&mut s, "controller cycle", p.controller_s, true);
        row(&mut s, "true head's closest point", p.closest_point_s, true);
        row(&mut s, "metrics and task quality", p.metrics_s, true);
        row(&mut s, "per-step log", p.log_s, true);
        row(&mut s, "rest of the loop", p.other_s(), true);
        row(
            &mut s,
            &format!("undisturbed references ({})", self.study.references),
            self.study.references_wall_s,
            false,
        );
        row(
            &mut s,
            "learning, building the controllers (wall)",
            self.study.learn_s,
            false,
        );
        row(&mut s, "scenes (wall)", self.study.scenes_s, false);
        let _ = writeln!(
            s,
            "\nCost per simulated second: {:.4} worker-s, against {:.4} for MuJoCo's step plus the \
             controller's cycle alone: a ratio of {:.3}. Projected wall time of {} runs of this mix on {} \
             worker(s): {:.0} s ({:.1} h).",
            self.cost_per_simulated_s,
            self.floor_per_simulated_s,
            self.ratio_to_floor,
            PROJECTED_RUNS,
            self.threads,
            self.projected_wall_s,
            self.projected_wall_s / 3600.0
        );
        s
    }

    /// `profile.md`.
    pub fn markdown(&self, made_by: &str) -> String {
        format!(
            "# Campaign profile\n\n`{made_by}`\n\n{}",
            self.markdown_section()
        )
    }
}
