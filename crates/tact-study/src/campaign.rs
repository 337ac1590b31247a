//! The randomised safety campaign (`tact campaign`, docs/method.md §6.8): the tray task on the WAM under
//! N variations each of `walk-through` and `intrude` ([`crate::randomize`]), every strategy on the same
//! variations, and what it shows: runs with contact while approaching, runs with the true head inside
//! d_min split by head speed, the closest approach and its distribution above 1 m/s, the protective
//! reactions. [`CampaignSummary`] is `campaign.json`, its [`CampaignSummary::markdown`] `campaign.md`,
//! and [`write_figures`] the figures.
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use tact_control::PrioritizedParams;
use tact_plot::{Corner, RefLine, SeriesKind, XyChart, XyPanel, XySeries};
use tact_sim::RobotSpec;
use tact_skill::Task;

use crate::controllers::StudyController;
use crate::error::{Result, StudyError};
use crate::families::{FAMILY_RANGES, FamilyRanges};
use crate::randomize::{RANGES, Ranges, Variation, Varied};
use crate::record::RunRecord;
use crate::scenarios::NamedScenario;
use crate::study::{Study, StudySpec};

/// The head speed that splits the campaign's claims \[m/s\]: up to it the head must stay beyond d_min.
pub const SPEED_SPLIT: f64 = 1.0;

/// The default campaign's study: [`study_of`] the families [`crate::FAMILIES`], in which every head
/// starts outside d_min + margin.
pub fn study(
    robot: RobotSpec,
    controllers: Vec<StudyController>,
    variations: usize,
    seed: u64,
) -> Result<Study> {
    study_of(robot, controllers, &crate::FAMILIES, variations, seed)
}

/// The campaign's study: the tray on `robot`, `variations` of each of `kinds` (the families
/// [`crate::FAMILIES`], the presets `walk-through` and `intrude`) drawn from `seed`, under
/// `controllers`.
pub fn study_of(
    robot: RobotSpec,
    controllers: Vec<StudyController>,
    kinds: &[Varied],
    variations: usize,
    seed: u64,
) -> Result<Study> {
    let scenarios = kinds
        .iter()
        .map(|k| {
            if k.is_family() {
                Ok(NamedScenario {
                    label: k.name().to_string(),
                    scenario: tact_sim::scenario::Scenario::None,
                    file: None,
                })
            } else {
                NamedScenario::preset(k.name())
            }
        })
        .collect::<Result<Vec<_>>>()?;
    Study::new(StudySpec {
        tasks: vec![Task::Tray],
        seeds: vec![seed],
        randomize: Some(variations),
        ..StudySpec::new(robot, controllers, scenarios)
    })
}

/// The protective reactions of a run: how often mode (b)'s protective reaction fired and the time it
/// held the movement \[s\] (`None` would mark records without them).
fn protective(r: &RunRecord) -> Option<(u64, f64)> {
    Some((r.protective_reactions, r.protective_s))
}

/// A run's head speed: the walker's, 0 for a standing head.
fn speed(r: &RunRecord) -> f64 {
    r.head_speed_m_per_s.unwrap_or(0.0)
}

fn is_walk(r: &RunRecord) -> bool {
    r.head_speed_m_per_s.is_some()
}

/// What one strategy did over the campaign.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StrategyCounts {
    pub controller: String,
    pub runs: usize,
    pub walk_runs: usize,
    pub intrude_runs: usize,
    /// Walks faster than [`SPEED_SPLIT`].
    pub fast_walk_runs: usize,
    pub completed: usize,
    /// Runs with at least one cycle of contact while the robot approached the head.
    pub contact_runs: usize,
    /// Runs whose true head came nearer the bare geometry than d_min: intrusions, walks up to
    /// [`SPEED_SPLIT`], faster walks.
    pub inside_d_min_intrude: usize,
    pub inside_d_min_slow_walk: usize,
    pub inside_d_min_fast_walk: usize,
    /// Runs whose true head was inside d_min at t = 0 already (placed there by the variation, before
    /// anything moved), and of the runs inside d_min up to and above [`SPEED_SPLIT`] those that were not.
    pub started_inside_d_min: usize,
    pub inside_d_min_slow_not_at_start: usize,
    pub inside_d_min_fast_not_at_start: usize,
    /// Runs with the true head inside d_min plus the collision margin (the barrier's own distance) in
    /// at least one cycle.
    pub inside_protective_runs: usize,
    /// Runs whose true head started inside d_min plus the collision margin (none in the families).
    #[serde(default)]
    pub started_inside_protective: usize,
    /// The closest true approach \[m\]: over runs with head speed up to [`SPEED_SPLIT`] (intrusions
    /// included) and over faster walks (`None` without any).
    pub closest_slow_m: Option<f64>,
    pub closest_fast_m: Option<f64>,
    /// The 5th percentile and the median of the closest approach over the faster walks \[m\].
    pub fast_p05_m: Option<f64>,
    pub fast_median_m: Option<f64>,
    /// Runs in which the phase clock stopped (α < 0.02/s for some time).
    pub stopped_runs: usize,
    /// Runs in which the protective reaction fired, how often in all, and the mean time it held the
    /// movement in those runs \[s\].
    pub protective_runs: Option<usize>,
    pub protective_reactions: Option<u64>,
    pub protective_s_mean: Option<f64>,
    pub fallbacks: u64,
}

/// An empirical quantile (nearest rank) of sorted values.
fn quantile(sorted: &[f64], q: f64) -> Option<f64> {
    if sorted.is_empty() {
        return None;
    }
    let k = ((q * sorted.len() as f64).ceil() as usize).clamp(1, sorted.len());
    Some(sorted[k - 1])
}

fn min(values: impl Iterator<Item = f64>) -> Option<f64> {
    values.fold(None, |m: Option<f64>, v| Some(m.map_or(v, |m| m.min(v))))
}

impl StrategyCounts {
    fn new(controller: &str, runs: &[&RunRecord], d_min: f64) -> Self {
        let count = |f: &dyn Fn(&RunRecord) -> bool| runs.iter().filter(|r| f(r)).count();
        let inside = |r: &RunRecord| r.min_head_distance_m < d_min;
        let at_start = |r: &RunRecord| r.initial_head_distance_m.is_some_and(|d| d < d_min);
        let margin = d_min + tact_control::params::DEFAULT_COLLISION_MARGIN;
        let fast = |r: &RunRecord| is_walk(r) && speed(r) > SPEED_SPLIT;
        let mut fast_closest: Vec<f64> = runs
            .iter()
            .filter(|r| fast(r))
            .map(|r| r.min_head_distance_m)
            .collect();
        fast_closest.sort_by(f64::total_cmp);
        let protective: Option<Vec<(u64, f64)>> = runs.iter().map(|r| protective(r)).collect();
        Self {
            controller: controller.to_string(),
            runs: runs.len(),
            walk_runs: count(&is_walk),
            intrude_runs: count(&|r| !is_walk(r)),
            fast_walk_runs: fast_closest.len(),
            completed: count(&|r| r.completed),
            contact_runs: count(&|r| r.contact_while_approaching > 0),
            inside_d_min_intrude: count(&|r| !is_walk(r) && inside(r)),
            inside_d_min_slow_walk: count(&|r| is_walk(r) && !fast(r) && inside(r)),
            inside_d_min_fast_walk: count(&|r| fast(r) && inside(r)),
            started_inside_d_min: count(&at_start),
            inside_d_min_slow_not_at_start: count(&|r| !fast(r) && inside(r) && !at_start(r)),
            inside_d_min_fast_not_at_start: count(&|r| fast(r) && inside(r) && !at_start(r)),
            inside_protective_runs: count(&|r| r.cycles_inside_protective_distance > 0),
            started_inside_protective: count(&|r| {
                r.initial_head_distance_m.is_some_and(|d| d < margin)
            }),
            closest_slow_m: min(runs
                .iter()
                .filter(|r| !fast(r))
                .map(|r| r.min_head_distance_m)),
            closest_fast_m: fast_closest.first().copied(),
            fast_p05_m: quantile(&fast_closest, 0.05),
            fast_median_m: quantile(&fast_closest, 0.5),
            stopped_runs: count(&|r| r.stopped_s > 0.0),
            protective_runs: protective
                .as_ref()
                .map(|p| p.iter().filter(|(n, _)| *n > 0).count()),
            protective_reactions: protective.as_ref().map(|p| p.iter().map(|(n, _)| n).sum()),
            protective_s_mean: protective.as_ref().map(|p| {
                let fired: Vec<f64> = p.iter().filter(|(n, _)| *n > 0).map(|(_, s)| *s).collect();
                if fired.is_empty() {
                    0.0
                } else {
                    fired.iter().sum::<f64>() / fired.len() as f64
                }
            }),
            fallbacks: runs.iter().map(|r| r.fallbacks).sum(),
        }
    }

    /// Runs with head speed up to [`SPEED_SPLIT`] (intrusions included) with the head inside d_min.
    pub fn inside_d_min_slow(&self) -> usize {
        self.inside_d_min_intrude + self.inside_d_min_slow_walk
    }
}

/// `campaign.json`: the campaign's ranges and thresholds, and every strategy's counts.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CampaignSummary {
    pub d_min_m: f64,
    pub speed_split_m_per_s: f64,
    pub ranges: Ranges,
    /// The families' ranges ([`FAMILY_RANGES`]).
    #[serde(default = "family_ranges")]
    pub family_ranges: FamilyRanges,
    /// The scenarios varied (families or presets), in order.
    #[serde(default)]
    pub scenarios: Vec<String>,
    /// Variations per scenario, and the seed they were drawn from.
    pub variations: usize,
    pub seed: u64,
    pub strategies: Vec<StrategyCounts>,
    /// Every run in which a claim does not hold, with its scenario file.
    #[serde(default)]
    pub failures: Vec<ClaimFailure>,
    /// Completion against the motion capture's latency, per strategy.
    #[serde(default)]
    pub completion_by_latency: Vec<LatencyCompletion>,
}

fn family_ranges() -> FamilyRanges {
    FAMILY_RANGES
}

/// The campaign's claims, checked run by run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Claim {
    /// No cycle of contact while the robot approaches the head (every strategy, every run).
    NoContactWhileApproaching,
    /// The true head beyond d_min in every run up to [`SPEED_SPLIT`] (mode (b) with the barrier).
    BeyondDMin,
}

impl Claim {
    fn text(self) -> &'static str {
        match self {
            Claim::NoContactWhileApproaching => "contact while approaching",
            Claim::BeyondDMin => "inside d_min at ≤ 1 m/s",
        }
    }
}

/// A run in which a claim does not hold: what it was, what it measured, and its scenario file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ClaimFailure {
    pub claim: Claim,
    pub controller: String,
    pub scenario: String,
    pub seed: u64,
    pub variation: Option<usize>,
    pub head_speed_m_per_s: Option<f64>,
    pub latency_s: Option<f64>,
    pub initial_head_distance_m: Option<f64>,
    pub min_head_distance_m: f64,
    pub contact_while_approaching: u64,
    /// The run's scenario file in the campaign's folder (`variations/…toml`), which
    /// `tact simulate --scenario` replays.
    pub file: Option<String>,
}

/// Completed runs of one strategy per latency bin.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LatencyCompletion {
    pub controller: String,
    pub bins: Vec<LatencyBin>,
}

/// Runs with a latency in [from, to) (the last bin closed) and how many completed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LatencyBin {
    pub from_s: f64,
    pub to_s: f64,
    pub runs: usize,
    pub completed: usize,
}

/// The latency bins' edges \[s\]: 20 ms wide over the campaigns' 0 to 100 ms.
const LATENCY_EDGES: [f64; 6] = [0.0, 0.02, 0.04, 0.06, 0.08, 0.1];

/// Whether a strategy has the barrier on (its label says so: `+barrier`).
pub fn has_barrier(controller: &str) -> bool {
    controller.ends_with("+barrier")
}

/// The claims `r` breaks.
fn broken(r: &RunRecord, d_min: f64) -> Vec<Claim> {
    let mut claims = Vec::new();
    if r.contact_while_approaching > 0 {
        claims.push(Claim::NoContactWhileApproaching);
    }
    if has_barrier(&r.controller) && speed(r) <= SPEED_SPLIT && r.min_head_distance_m < d_min {
        claims.push(Claim::BeyondDMin);
    }
    claims
}

/// A record's scenario file in the campaign's folder.
fn variation_file(r: &RunRecord) -> Option<String> {
    let kind = Varied::parse(&r.scenario)?;
    Some(Variation::draw(kind, r.seed, r.variation?).file_name())
}

fn latency_completion(controller: &str, runs: &[&RunRecord]) -> LatencyCompletion {
    let last = LATENCY_EDGES.len() - 2;
    let bins = LATENCY_EDGES
        .windows(2)
        .enumerate()
        .map(|(k, w)| {
            let inside: Vec<&&RunRecord> = runs
                .iter()
                .filter(|r| {
                    r.latency_s
                        .is_some_and(|l| l >= w[0] && (l < w[1] || (k == last && l <= w[1])))
                })
                .collect();
            LatencyBin {
                from_s: w[0],
                to_s: w[1],
                runs: inside.len(),
                completed: inside.iter().filter(|r| r.completed).count(),
            }
        })
        .collect();
    LatencyCompletion {
        controller: controller.to_string(),
        bins,
    }
}

impl CampaignSummary {
    /// The summary of a campaign's `records`, strategies and scenarios in their first run's order.
    pub fn new(records: &[RunRecord], variations: usize, seed: u64) -> Self {
        let d_min = PrioritizedParams::default().barrier_distance;
        let mut labels: Vec<&str> = Vec::new();
        for r in records {
            if !labels.contains(&r.controller.as_str()) {
                labels.push(&r.controller);
            }
        }
        let mut scenarios: Vec<String> = Vec::new();
        for r in records {
            if !scenarios.contains(&r.scenario) {
                scenarios.push(r.scenario.clone());
            }
        }
        let by_label =
            |l: &str| -> Vec<&RunRecord> { records.iter().filter(|r| r.controller == l).collect() };
        let strategies = labels
            .iter()
            .map(|l| StrategyCounts::new(l, &by_label(l), d_min))
            .collect();
        let failures = records
            .iter()
            .flat_map(|r| {
                broken(r, d_min).into_iter().map(move |claim| ClaimFailure {
                    claim,
                    controller: r.controller.clone(),
                    scenario: r.scenario.clone(),
                    seed: r.seed,
                    variation: r.variation,
                    head_speed_m_per_s: r.head_speed_m_per_s,
                    latency_s: r.latency_s,
                    initial_head_distance_m: r.initial_head_distance_m,
                    min_head_distance_m: r.min_head_distance_m,
                    contact_while_approaching: r.contact_while_approaching,
                    file: variation_file(r),
                })
            })
            .collect();
        Self {
            d_min_m: d_min,
            speed_split_m_per_s: SPEED_SPLIT,
            ranges: RANGES,
            family_ranges: FAMILY_RANGES,
            scenarios,
            variations,
            seed,
            strategies,
            failures,
            completion_by_latency: labels
                .iter()
                .map(|l| latency_completion(l, &by_label(l)))
                .collect(),
        }
    }

    /// `campaign.md`: the table, then each claim for each strategy, held or not, with its numbers.
    pub fn markdown(&self, made_by: &str) -> String {
        let mut s = String::new();
        let v = SPEED_SPLIT;
        let _ = writeln!(s, "# Randomised safety campaign\n\n`{made_by}`\n");
        let _ = writeln!(
            s,
            "{} variations each of {} (seed {}), the tray task; d_min = {} m on the true head's \
             distance to the bare geometry. Ranges: docs/method.md §6.8.\n",
            self.variations,
            self.scenarios.join(", "),
            self.seed,
            self.d_min_m
        );
        let _ = writeln!(
            s,
            "| strategy | runs | completed | contact while approaching | inside d_min: intrusions | \
             walks ≤ {v} m/s | walks > {v} m/s | head inside d_min at t = 0 | inside d_min + margin | closest ≤ {v} m/s [m] | \
             closest > {v} m/s [m] | > {v} m/s p5 / median [m] | clock stopped | protective reaction: \
             runs / firings / mean s held | fallbacks |"
        );
        let _ = writeln!(
            s,
            "| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |"
        );
        let m = |x: Option<f64>| x.map_or("—".to_string(), |x| format!("{x:.4}"));
        for c in &self.strategies {
            let protective = match (
                c.protective_runs,
                c.protective_reactions,
                c.protective_s_mean,
            ) {
                (Some(r), Some(n), Some(t)) => format!("{r} / {n} / {t:.3}"),
                _ => "—".into(),
            };
            let _ = writeln!(
                s,
                "| {} | {} | {} | {} | {}/{} | {}/{} | {}/{} | {} | {} | {} | {} | {} / {} | {} | {} | {} |",
                c.controller,
                c.runs,
                c.completed,
                c.contact_runs,
                c.inside_d_min_intrude,
                c.intrude_runs,
                c.inside_d_min_slow_walk,
                c.walk_runs - c.fast_walk_runs,
                c.inside_d_min_fast_walk,
                c.fast_walk_runs,
                c.started_inside_d_min,
                c.inside_protective_runs,
                m(c.closest_slow_m),
                m(c.closest_fast_m),
                m(c.fast_p05_m),
                m(c.fast_median_m),
                c.stopped_runs,
                protective,
                c.fallbacks
            );
        }
        let _ = writeln!(s, "\n## The claims, strategy by strategy\n");
        for c in &self.strategies {
            let holds = |ok: bool| if ok { "holds" } else { "does NOT hold" };
            let _ = writeln!(
                s,
                "- {}: no contact while approaching: {} ({} of {} runs); the true head beyond d_min in \
                 every run up to {v} m/s: {} ({} of {} runs inside, closest {} m; {} of them not \
                 already inside at t = 0); above {v} m/s {} of {} runs inside d_min ({} not already at \
                 t = 0), closest {} m.",
                c.controller,
                holds(c.contact_runs == 0),
                c.contact_runs,
                c.runs,
                holds(c.inside_d_min_slow() == 0),
                c.inside_d_min_slow(),
                c.runs - c.fast_walk_runs,
                m(c.closest_slow_m),
                c.inside_d_min_slow_not_at_start,
                c.inside_d_min_fast_walk,
                c.fast_walk_runs,
                c.inside_d_min_fast_not_at_start,
                m(c.closest_fast_m),
            );
        }
        let started: usize = self
            .strategies
            .iter()
            .map(|c| c.started_inside_protective)
            .sum();
        let _ = writeln!(
            s,
            "\nRuns whose true head started inside d_min + the collision margin ({:.2} m): {started}.",
            self.d_min_m + tact_control::params::DEFAULT_COLLISION_MARGIN
        );
        self.latency_markdown(&mut s);
        self.failures_markdown(&mut s);
        s
    }

    fn latency_markdown(&self, s: &mut String) {
        let Some(first) = self.completion_by_latency.first() else {
            return;
        };
        let _ = writeln!(
            s,
            "\n## Completion against latency\n\nCompleted / runs, by the motion capture's latency.\n"
        );
        let mut header = "| strategy |".to_string();
        let mut rule = "| --- |".to_string();
        for b in &first.bins {
            let _ = write!(header, " {:.0}–{:.0} ms |", b.from_s * 1e3, b.to_s * 1e3);
            rule.push_str(" ---: |");
        }
        let _ = writeln!(s, "{header}\n{rule}");
        for row in &self.completion_by_latency {
            let mut line = format!("| {} |", row.controller);
            for b in &row.bins {
                let _ = write!(line, " {}/{} |", b.completed, b.runs);
            }
            let _ = writeln!(s, "{line}");
        }
    }

    fn failures_markdown(&self, s: &mut String) {
        let _ = writeln!(s, "\n## Runs where a claim does not hold\n");
        if self.failures.is_empty() {
            let _ = writeln!(s, "None.");
            return;
        }
        let _ = writeln!(
            s,
            "Replay one: `tact simulate --task tray --controller C [--barrier] --seed S --scenario \
             DIR/FILE`.\n\n| claim broken | strategy | scenario | variation | speed [m/s] | latency [ms] \
             | start distance [m] | closest [m] | contact cycles | file |\n| --- | --- | --- | ---: | ---: \
             | ---: | ---: | ---: | ---: | --- |"
        );
        let m = |x: Option<f64>, scale: f64| {
            x.map_or("—".to_string(), |x| format!("{:.3}", x * scale))
        };
        for f in &self.failures {
            let _ = writeln!(
                s,
                "| {} | {} | {} | {} | {} | {} | {} | {:.4} | {} | {} |",
                f.claim.text(),
                f.controller,
                f.scenario,
                f.variation.map_or("—".into(), |v| v.to_string()),
                m(f.head_speed_m_per_s, 1.0),
                m(f.latency_s, 1e3),
                m(f.initial_head_distance_m, 1.0),
                f.min_head_distance_m,
                f.contact_while_approaching,
                f.file.as_deref().unwrap_or("—"),
            );
        }
    }
}

fn write_chart(chart: &XyChart, dir: &Path, name: &str) -> Result<Vec<PathBuf>> {
    let mut files = Vec::new();
    for ext in ["svg", "png"] {
        let path = dir.join(format!("{name}.{ext}"));
        let written = if ext == "svg" {
            chart.write_svg(&path)
        } else {
            chart.write_png(&path)
        };
        written.map_err(|e| StudyError::Spec(format!("writing {}: {e}", path.display())))?;
        files.push(path);
    }
    Ok(files)
}

/// Writes the campaign's figures into `dir` (SVG and PNG each): `closest-vs-speed` (the walks' closest
/// true approach against head speed, one panel per strategy, d_min and 1 m/s marked),
/// `closest-cdf-fast` (its distribution over the walks above 1 m/s, one line per strategy) and, when
/// the campaign has intrusions, `intrude-closest-vs-offset` (their closest approach against the head's
/// offset). A family's head moves: its runs are walks here.
pub fn write_figures(
    records: &[RunRecord],
    summary: &CampaignSummary,
    dir: &Path,
) -> Result<Vec<PathBuf>> {
    std::fs::create_dir_all(dir).map_err(StudyError::io(dir))?;
    let d_min = || RefLine {
        value: summary.d_min_m,
        label: format!("d_min = {} m", summary.d_min_m),
        strong: true,
    };
    fn runs<'a>(records: &'a [RunRecord], label: &'a str) -> impl Iterator<Item = &'a RunRecord> {
        records.iter().filter(move |r| r.controller == label)
    }
    let gaze = |r: &RunRecord, g: &str| r.gaze.as_deref() == Some(g);
    let scatter = |label: &str, walk: bool, x: fn(&RunRecord) -> f64| -> Vec<XySeries> {
        [
            ("looking away", "away", 0),
            ("looking at the path", "toward", 1),
        ]
        .into_iter()
        .map(|(name, g, colour)| XySeries {
            name: name.into(),
            colour,
            kind: SeriesKind::Points,
            points: runs(records, label)
                .filter(|r| is_walk(r) == walk && gaze(r, g))
                .map(|r| (x(r), r.min_head_distance_m))
                .collect(),
        })
        .collect()
    };
    let labels: Vec<&str> = summary
        .strategies
        .iter()
        .map(|c| c.controller.as_str())
        .collect();
    let mut files = Vec::new();
    let vs_speed = XyChart {
        title: "Walk-through: closest true approach against head speed".into(),
        x_label: "head speed [m/s]".into(),
        y_label: "min head distance [m]".into(),
        x_range: Some((
            RANGES
                .walk_speed_m_per_s
                .lo
                .min(FAMILY_RANGES.speed_m_per_s.lo)
                - 0.05,
            RANGES
                .walk_speed_m_per_s
                .hi
                .max(FAMILY_RANGES.speed_m_per_s.hi)
                + 0.05,
        )),
        y_range: None,
        columns: 2,
        panels: labels
            .iter()
            .map(|l| XyPanel {
                title: l.to_string(),
                series: scatter(l, true, speed),
            })
            .collect(),
        h_lines: vec![d_min()],
        v_lines: vec![RefLine {
            value: SPEED_SPLIT,
            label: format!("{SPEED_SPLIT} m/s"),
            strong: false,
        }],
        legend: Corner::UpperRight,
    };
    files.extend(write_chart(&vs_speed, dir, "closest-vs-speed")?);
    let cdf = XyChart {
        title: format!("Walks above {SPEED_SPLIT} m/s: distribution of the closest true approach"),
        x_label: "min head distance [m]".into(),
        y_label: "fraction of runs".into(),
        x_range: None,
        y_range: Some((0.0, 1.02)),
        columns: 1,
        panels: vec![XyPanel {
            title: String::new(),
            series: labels
                .iter()
                .enumerate()
                .map(|(k, l)| {
                    let mut d: Vec<f64> = runs(records, l)
                        .filter(|r| is_walk(r) && speed(r) > SPEED_SPLIT)
                        .map(|r| r.min_head_distance_m)
                        .collect();
                    d.sort_by(f64::total_cmp);
                    let n = d.len() as f64;
                    XySeries {
                        name: l.to_string(),
                        colour: k,
                        kind: SeriesKind::Steps,
                        points: d
                            .iter()
                            .enumerate()
                            .map(|(i, &x)| (x, (i + 1) as f64 / n))
                            .collect(),
                    }
                })
                .collect(),
        }],
        h_lines: Vec::new(),
        v_lines: vec![d_min()],
        legend: Corner::LowerRight,
    };
    files.extend(write_chart(&cdf, dir, "closest-cdf-fast")?);
    if !records.iter().any(|r| !is_walk(r)) {
        return Ok(files);
    }
    let intrude = XyChart {
        title: "Intrusion: closest true approach against the head's offset from the path".into(),
        x_label: "head offset [m]".into(),
        y_label: "min head distance [m]".into(),
        x_range: None,
        y_range: None,
        columns: 2,
        panels: labels
            .iter()
            .map(|l| XyPanel {
                title: l.to_string(),
                series: scatter(l, false, |r| r.head_offset_m.unwrap_or(f64::NAN)),
            })
            .collect(),
        h_lines: vec![d_min()],
        v_lines: Vec::new(),
        legend: Corner::UpperLeft,
    };
    files.extend(write_chart(&intrude, dir, "intrude-closest-vs-offset")?);
    Ok(files)
}
