//! The numbers the figures show, computed as the claim tests compute them (`tests/claims.rs` on the
//! simulated WAM, `crates/tact-figures/tests/fig1.rs` in 2-D), so that a figure and the table of
//! `papers/calinon2010/README.md` quote the same measurement. [`Numbers`] gathers them for `numbers.json`.
use nalgebra::{Matrix3, Vector3};
use serde::Serialize;
use tact_skill::{Demonstration, SkillModel};

/// Every figure's numbers (a figure not made is `None`).
#[derive(Debug, Clone, Default, Serialize)]
pub struct Numbers {
    pub fig1: Option<PlanarNumbers>,
    pub fig3: Option<SpreadNumbers>,
    pub fig4: Option<TrayStiffness>,
    pub fig5: Option<IroningNumbers>,
    pub fig6: Option<RiskNumbers>,
    pub modes: Option<ModesNumbers>,
    /// The safety–task trade-off: a point per robot, task and strategy.
    pub tradeoff: Option<Vec<tact_study::tradeoff::TradeoffPoint>>,
}

/// One 2-D run of Fig. 1 (claims 4 to 6 in 2-D).
#[derive(Debug, Clone, Serialize)]
pub struct PlanarRunNumbers {
    /// `early-watching`, `late-away`, ...
    pub run: String,
    /// Largest distance from the run to the undisturbed path \[m\].
    pub deviation_m: f64,
    /// Smallest phase rate α [1/s].
    pub min_phase_rate: f64,
    /// Largest |f_O| \[N\].
    pub max_force_n: f64,
    /// Real time minus phase time at the end of the run \[s\].
    pub lag_s: f64,
}

/// Fig. 1's numbers.
#[derive(Debug, Clone, Serialize)]
pub struct PlanarNumbers {
    pub runs: Vec<PlanarRunNumbers>,
    /// α_max [1/s].
    pub max_phase_rate: f64,
}

/// Claim 1: spread of the demonstrations and of the stochastic reproductions on the WAM (Fig. 3).
#[derive(Debug, Clone, Serialize)]
pub struct SpreadNumbers {
    pub controller: String,
    /// The undisturbed tray run.
    pub reference: ReferenceNumbers,
    pub reproductions: usize,
    /// Mean standard deviation across runs over 35 % to 60 % of the movement \[m\].
    pub demos_mid_m: f64,
    /// Over 90 % to 100 % \[m\].
    pub demos_end_m: f64,
    pub reproductions_mid_m: f64,
    pub reproductions_end_m: f64,
}

/// Claim 2: the tray's softest stiffness in transport and at the end (Fig. 4).
#[derive(Debug, Clone, Serialize)]
pub struct TrayStiffness {
    /// Smallest eigenvalue of K̂ at 45 % of the movement [1/s²].
    pub softest_mid: f64,
    /// At 95 % [1/s²].
    pub softest_end: f64,
}

/// Claims 3 and 7 (Fig. 5).
#[derive(Debug, Clone, Serialize)]
pub struct IroningNumbers {
    /// Largest angle between K̂'s stiffest axis and the vertical at the tenths 1..9 of the movement [°].
    pub stiffest_axis_tilt_max_deg: f64,
    /// K̂'s eigenvalues at mid-movement, ascending [1/s²].
    pub stiffness_mid: [f64; 3],
    pub controller: String,
    /// Largest deviation from the undisturbed path \[m\] under a 10 N push parallel to the table.
    pub push_parallel_m: f64,
    /// The same, vertical.
    pub push_vertical_m: f64,
    /// The user beside the path early, looking away.
    pub user_away_m: f64,
    /// The user beside the path early, facing the robot.
    pub user_facing_m: f64,
    /// The undisturbed ironing run.
    pub reference: ReferenceNumbers,
}

/// Claim 8 (Fig. 6): the risk at a few points.
#[derive(Debug, Clone, Serialize)]
pub struct RiskNumbers {
    pub sigma_distance_m: f64,
    pub sigma_gaze_rad: f64,
    /// r(d = 0, ω = π).
    pub r_touching_facing_away: f64,
    /// r(σ_d, π).
    pub r_sigma_facing_away: f64,
    /// r(0, 0).
    pub r_touching_watching: f64,
    /// r(σ_d, π/2).
    pub r_sigma_side: f64,
    /// r(1 m, π).
    pub r_1m_facing_away: f64,
}

/// One run of the new figure.
#[derive(Debug, Clone, Serialize)]
pub struct ModeRunNumbers {
    pub controller: String,
    pub scenario: String,
    pub max_deviation_m: f64,
    pub min_head_distance_m: f64,
    pub min_phase_rate: f64,
    pub completion_time_s: Option<f64>,
    pub final_error_m: f64,
    pub peak_torque_nm: f64,
    pub fallbacks: u64,
    /// Of the steps with r > 0.05, the fraction whose closest point x_O lies within 8 cm of the tool
    /// point (where the repulsion acts near the tool rather than on the arm); `None` if there are none.
    pub repulsion_near_tool: Option<f64>,
}

/// Of the steps of `log` with r > 0.05, the fraction whose x_O lies within 8 cm of the tool point.
pub fn repulsion_near_tool(log: &[tact_sim::run::LogRow]) -> Option<f64> {
    let risky: Vec<_> = log.iter().filter(|l| l.risk > 0.05).collect();
    if risky.is_empty() {
        return None;
    }
    let near = risky
        .iter()
        .filter(|l| {
            let d: f64 = (0..3)
                .map(|k| (l.closest_point[k] - l.tool[k]).powi(2))
                .sum();
            d.sqrt() < 0.08
        })
        .count();
    Some(near as f64 / risky.len() as f64)
}

/// The new figure's numbers (claims 4 to 6 on the WAM).
#[derive(Debug, Clone, Serialize)]
pub struct ModesNumbers {
    /// Each controller's undisturbed run (scenario `none`).
    pub references: Vec<ModeRunNumbers>,
    pub runs: Vec<ModeRunNumbers>,
}

/// How the undisturbed run of a task on the WAM tracks its task (mode (a)).
#[derive(Debug, Clone, Serialize)]
pub struct ReferenceNumbers {
    /// Distance from the tool's final position to the last attractor \[m\].
    pub final_error_m: f64,
    /// When the phase clock reached the nominal duration \[s\].
    pub completion_time_s: Option<f64>,
    /// Largest height of the tool above the demonstrations' mean height at the same phase fraction,
    /// and lowest (negative: below) \[m\].
    pub max_above_demos_m: f64,
    pub max_below_demos_m: f64,
}

/// [`ReferenceNumbers`] of a run: `path` sampled every `dt` seconds over a movement of `duration`
/// seconds, against demonstrations whose mean height at phase fraction f is `mean_z(f)`.
pub fn reference_numbers(
    metrics: &tact_sim::metrics::Metrics,
    path: &[Vector3<f64>],
    dt: f64,
    duration: f64,
    mean_z: impl Fn(f64) -> f64,
) -> ReferenceNumbers {
    let (mut above, mut below) = (f64::NEG_INFINITY, f64::INFINITY);
    for (k, p) in path.iter().enumerate() {
        let f = k as f64 * dt / duration;
        if f > 1.0 {
            break;
        }
        let dz = p.z - mean_z(f);
        above = above.max(dz);
        below = below.min(dz);
    }
    ReferenceNumbers {
        final_error_m: metrics.final_error_m,
        completion_time_s: metrics.completion_time_s,
        max_above_demos_m: above,
        max_below_demos_m: below,
    }
}

/// The mean height of `demos` at phase fraction `f` (each resampled over its own length).
pub fn mean_height(demos: &[Demonstration], f: f64) -> f64 {
    let total: f64 = demos
        .iter()
        .map(|d| {
            let n = d.samples();
            let k = ((f.clamp(0.0, 1.0) * (n - 1) as f64).round() as usize).min(n - 1);
            d.position()[3 * k + 2]
        })
        .sum();
    total / demos.len().max(1) as f64
}

/// A demonstration resampled to `steps` points over its length, as `tests/claims.rs` (claim 1) does.
pub fn resample(d: &Demonstration, steps: usize) -> Vec<Vector3<f64>> {
    let p = d.position();
    let t = d.samples();
    (0..steps)
        .map(|i| {
            let k = ((i as f64 / steps as f64) * (t - 1) as f64).round() as usize;
            Vector3::new(p[3 * k], p[3 * k + 1], p[3 * k + 2])
        })
        .collect()
}

/// Standard deviation across runs of the position at each step, averaged over the steps of the window
/// [a, b) (fractions of `steps`), as `tests/claims.rs` (claim 1) computes it \[m\]. The window is cut to
/// the shortest path; NaN if nothing is left.
pub fn spread(paths: &[Vec<Vector3<f64>>], steps: usize, a: f64, b: f64) -> f64 {
    let shortest = paths.iter().map(Vec::len).min().unwrap_or(0);
    let (i0, i1) = (
        (a * steps as f64) as usize,
        ((b * steps as f64) as usize).min(shortest),
    );
    if paths.len() < 2 || i0 >= i1 {
        return f64::NAN;
    }
    let mut total = 0.0;
    for i in i0..i1 {
        let mean: Vector3<f64> =
            paths.iter().map(|p| p[i]).sum::<Vector3<f64>>() / paths.len() as f64;
        let var = paths
            .iter()
            .map(|p| (p[i] - mean).norm_squared())
            .sum::<f64>()
            / (paths.len() - 1) as f64;
        total += var.sqrt();
    }
    total / (i1 - i0) as f64
}

/// K̂(t) as a matrix.
pub fn stiffness(skill: &SkillModel, t: f64) -> Matrix3<f64> {
    let mut k = [0.0; 9];
    // A 3-D skill always takes a 9-long buffer.
    let _ = skill.stiffness_at(t, &mut k);
    Matrix3::from_row_slice(&k)
}

/// The softest direction of K̂(t) and its stiffness (claim 2).
pub fn softest(skill: &SkillModel, t: f64) -> (f64, Vector3<f64>) {
    let e = stiffness(skill, t).symmetric_eigen();
    let i = e.eigenvalues.imin();
    (e.eigenvalues[i], e.eigenvectors.column(i).into_owned())
}

/// The angle between the stiffest axis of K̂(t) and the vertical [°] (claim 3).
pub fn stiffest_axis_tilt_deg(skill: &SkillModel, t: f64) -> f64 {
    let e = stiffness(skill, t).symmetric_eigen();
    let stiffest = e.eigenvectors.column(e.eigenvalues.imax()).into_owned();
    stiffest.z.abs().clamp(0.0, 1.0).acos().to_degrees()
}

/// The largest [`stiffest_axis_tilt_deg`] at the tenths 1..9 of a movement of `duration` seconds, as
/// claim 3 checks it.
pub fn max_stiffest_axis_tilt_deg(skill: &SkillModel, duration: f64) -> f64 {
    (1..10)
        .map(|k| stiffest_axis_tilt_deg(skill, duration * k as f64 / 10.0))
        .fold(0.0, f64::max)
}

/// Eigenvalues of K̂(t), ascending.
pub fn stiffness_eigenvalues(skill: &SkillModel, t: f64) -> [f64; 3] {
    let e = stiffness(skill, t).symmetric_eigen();
    let mut v = [e.eigenvalues[0], e.eigenvalues[1], e.eigenvalues[2]];
    v.sort_by(f64::total_cmp);
    v
}

/// For each point of `path`, the distance to the nearest point of `reference` \[m\] (the per-step
/// quantity whose maximum is `tact_sim`'s `max_deviation_m`).
pub fn deviation_series(path: &[Vector3<f64>], reference: &[Vector3<f64>]) -> Vec<f64> {
    path.iter()
        .map(|x| {
            reference
                .iter()
                .map(|p| (p - x).norm_squared())
                .fold(f64::INFINITY, f64::min)
                .sqrt()
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spread_is_the_mean_standard_deviation_over_the_window() {
        // Two paths 2 mm apart along x for the first half, together for the second.
        let a: Vec<Vector3<f64>> = (0..10).map(|_| Vector3::zeros()).collect();
        let b: Vec<Vector3<f64>> = (0..10)
            .map(|i| Vector3::new(if i < 5 { 0.002 } else { 0.0 }, 0.0, 0.0))
            .collect();
        let paths = [a, b];
        // s.d. of {0, 2 mm} with N − 1 is √2 mm.
        assert!((spread(&paths, 10, 0.0, 0.5) - 0.002 / 2f64.sqrt()).abs() < 1e-15);
        assert_eq!(spread(&paths, 10, 0.5, 1.0), 0.0);
        // Cut to the shortest path; nothing left is NaN.
        assert!(spread(&paths, 20, 0.6, 1.0).is_nan());
    }

    #[test]
    fn deviation_series_is_the_distance_to_the_nearest_reference_point() {
        let reference = [Vector3::new(0.0, 0.0, 0.0), Vector3::new(1.0, 0.0, 0.0)];
        let path = [Vector3::new(0.1, 0.3, 0.0), Vector3::new(1.0, 0.0, 0.4)];
        let d = deviation_series(&path, &reference);
        assert!((d[0] - 0.1f64.hypot(0.3)).abs() < 1e-15);
        assert!((d[1] - 0.4).abs() < 1e-15);
    }

    #[test]
    fn repulsion_near_tool_counts_risky_steps_only() {
        let row = |risk: f64, x_o: [f64; 3]| tact_sim::run::LogRow {
            t: 0.0,
            phase_time: 0.0,
            risk,
            phase_rate: 2.0,
            distance: 0.3,
            tool: [0.0; 3],
            closest_point: x_o,
            head: [0.0; 3],
            tau: vec![0.0; 7],
            outcome: tact_control::CycleOutcome::Solved,
            mode: Vec::new(),
            render: Default::default(),
        };
        let log = [
            row(0.5, [0.05, 0.0, 0.0]),
            row(0.5, [0.3, 0.0, 0.0]),
            row(0.0, [0.0, 0.0, 0.0]),
        ];
        assert_eq!(repulsion_near_tool(&log), Some(0.5));
        assert_eq!(repulsion_near_tool(&log[2..]), None);
    }
}
