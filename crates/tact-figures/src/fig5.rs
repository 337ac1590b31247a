//! Fig. 5: ironing. Top two rows, as Fig. 4 from above (x along the strokes, y across) and from the side
//! (x, z up): the demonstrations, Σ̂(t), K̂(t) and the stochastic reproductions on the simulated WAM (mode
//! (a)). Bottom row, the perturbed reproductions on the WAM, each against the undisturbed run: the user
//! beside the path early in the movement looking away, the same user facing the robot, a constant 10 N
//! push parallel to the table (along y) from 25 % to 75 % of the movement, and the same push vertical
//! (claim 7's runs). Claim 3: the stiffness is high vertically and low in the table plane.
use std::path::{Path, PathBuf};

use plotters::coord::Shift;
use plotters::prelude::*;
use tact_sim::run::RunResult;
use tact_sim::scenario::{DEFAULT_OFFSET, EARLY, Gaze, PushDirection, Scenario};
use tact_skill::Task;

use crate::Result;
use crate::draw::{self, Figure, colour};
use crate::measure::{self, IroningNumbers};
use crate::sim::{Job, Lab};
use crate::task::{EllipseScale, PAPER_MODE, TaskRuns, View, run_points};

/// File stem.
pub const NAME: &str = "fig5-ironing";
/// Length of the gaze line \[m\].
const HEAD_LINE: f64 = 0.08;
/// The push of claim 7 \[N\].
pub const PUSH: f64 = 10.0;

/// A perturbed run and how it was perturbed.
pub struct Perturbed {
    pub label: &'static str,
    pub scenario: Scenario,
    pub run: RunResult,
    /// The head's position and gaze (world), for the intrusions.
    pub head: Option<([f64; 3], [f64; 3])>,
}

/// The ironing data.
pub struct IroningData {
    pub runs: TaskRuns,
    pub perturbed: Vec<Perturbed>,
    pub numbers: IroningNumbers,
}

impl IroningData {
    /// Runs the ironing task on the WAM: the reference, the stochastic reproductions, the four perturbed
    /// runs.
    pub fn compute(lab: &Lab) -> Result<Self> {
        let runs = TaskRuns::compute(lab, Task::Ironing, NAME)?;
        let setup = lab.setup(Task::Ironing);
        let intrude = |gaze| Scenario::Intrude {
            head_at: EARLY,
            head_offset: DEFAULT_OFFSET,
            gaze,
        };
        let push = |direction| Scenario::Push {
            force: PUSH,
            direction,
        };
        let cases: [(&'static str, Scenario); 4] = [
            ("user beside the path, looking away", intrude(Gaze::Away)),
            (
                "user beside the path, facing the robot",
                intrude(Gaze::Toward),
            ),
            ("10 N parallel to the table", push(PushDirection::Parallel)),
            ("10 N vertical", push(PushDirection::Vertical)),
        ];
        let jobs: Vec<Job<'_>> = cases
            .iter()
            .map(|(_, s)| Job::new(setup, PAPER_MODE, *s, Some(&runs.reference)))
            .collect();
        let results = lab.run_all(&jobs)?;
        let perturbed: Vec<Perturbed> = cases
            .iter()
            .zip(results)
            .map(|((label, scenario), run)| {
                let head = matches!(scenario, Scenario::Intrude { .. }).then(|| {
                    let plan = tact_study::paired::plan_on_path(
                        setup,
                        &runs.reference.tool_path,
                        &(*scenario).into(),
                    );
                    let pose = plan.head_pose(0.0);
                    let g = pose.gaze();
                    (pose.position.into(), [g.x, g.y, g.z])
                });
                Perturbed {
                    label,
                    scenario: *scenario,
                    run,
                    head,
                }
            })
            .collect();
        let dev = |k: usize| perturbed[k].run.metrics.max_deviation_m;
        let numbers = IroningNumbers {
            stiffest_axis_tilt_max_deg: measure::max_stiffest_axis_tilt_deg(
                &runs.skill,
                runs.duration,
            ),
            stiffness_mid: measure::stiffness_eigenvalues(&runs.skill, 0.5 * runs.duration),
            controller: PAPER_MODE.name().to_string(),
            user_away_m: dev(0),
            user_facing_m: dev(1),
            push_parallel_m: dev(2),
            push_vertical_m: dev(3),
            reference: runs.reference_numbers(),
        };
        Ok(Self {
            runs,
            perturbed,
            numbers,
        })
    }
}

/// Writes `fig5-ironing.svg` and `.png`.
pub fn write(dir: &Path, data: &IroningData) -> Result<Vec<PathBuf>> {
    draw::write_figure(data, dir, NAME)
}

const PANEL: (u32, u32) = (470, 380);
const TOP: View = View {
    name: "from above",
    h: 0,
    v: 1,
};
const SIDE: View = View {
    name: "from the side",
    h: 0,
    v: 2,
};
const SCALE: EllipseScale = EllipseScale {
    count: 10,
    // 3 cm of semi-axis at the WAM's κ_max.
    stiffness: 0.03 / tact_control::sizing::WAM.stiffness_max,
};

impl IroningData {
    fn perturbed_panel<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
        p: &Perturbed,
        view: View,
        range: (std::ops::Range<f64>, std::ops::Range<f64>),
        col: RGBColor,
        legend_at: SeriesLabelPosition,
    ) -> draw::DrawResult {
        let caption = format!("{}, {}", p.label, view.name);
        let mut c = draw::chart(
            area,
            &caption,
            range.0,
            range.1,
            view.h_label(),
            view.v_label(),
        )?;
        draw::line(
            &mut c,
            run_points(&self.runs.reference, view, 10),
            colour::NOMINAL.stroke_width(2),
            Some("undisturbed"),
        )?;
        let label = format!(
            "perturbed: deviation {:.1} mm",
            p.run.metrics.max_deviation_m * 1e3
        );
        draw::line(
            &mut c,
            run_points(&p.run, view, 10),
            col.stroke_width(2),
            Some(&label),
        )?;
        if let Scenario::Push { .. } = p.scenario {
            let d = self.runs.duration;
            let pushed: Vec<(f64, f64)> = p
                .run
                .log
                .iter()
                .filter(|l| l.t >= 0.25 * d && l.t < 0.75 * d)
                .map(|l| view.of(&l.tool))
                .collect();
            draw::line(
                &mut c,
                draw::thin(&pushed, 10),
                colour::PUSH.stroke_width(4),
                Some("while pushed (25-75 % of T)"),
            )?;
        }
        if let Some((pos, gaze)) = p.head {
            draw::head(&mut c, view.of(&pos), view.of(&gaze), HEAD_LINE)?;
        }
        draw::legend(&mut c, legend_at)
    }
}

impl Figure for IroningData {
    fn size(&self) -> (u32, u32) {
        (4 * PANEL.0, 3 * PANEL.1 + 58)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> draw::DrawResult {
        let n = &self.numbers;
        let subtitle = format!(
            "7 synthetic demonstrations, 8 states; WAM in MuJoCo, mode (a). K(T/2) eigenvalues {:.0}, {:.0}, {:.0} s⁻²; stiffest axis within {:.1}° of vertical (claim 3); 10 N push: {:.1} mm parallel vs {:.1} mm vertical (claim 7)",
            n.stiffness_mid[0],
            n.stiffness_mid[1],
            n.stiffness_mid[2],
            n.stiffest_axis_tilt_max_deg,
            n.push_parallel_m * 1e3,
            n.push_vertical_m * 1e3
        );
        let body = draw::title(root, "Fig. 5: ironing a napkin", Some(&subtitle))?;
        let panels = body.split_evenly((3, 4));
        let r = &self.runs;
        for (row, view) in [TOP, SIDE].iter().enumerate() {
            let range = r.view_range(*view, PANEL, &[], SCALE);
            let p = |k: usize| &panels[row * 4 + k];
            r.demos_panel(
                p(0),
                &format!("demonstrations, {}", view.name),
                *view,
                range.clone(),
            )?;
            r.sigma_panel(
                p(1),
                &format!("covariance Σ(t), {}", view.name),
                *view,
                range.clone(),
                SCALE,
            )?;
            r.stiffness_panel(
                p(2),
                &format!("stiffness K(t), {}", view.name),
                *view,
                range.clone(),
                SCALE,
            )?;
            r.reproductions_panel(
                p(3),
                &format!("stochastic reproductions, {}", view.name),
                *view,
                range,
            )?;
        }
        // The perturbed runs: the intrusions at one scale (with the head), the two pushes at another,
        // the same for both (so the parallel and the vertical deformation compare at sight).
        let (w, h) = draw::plot_area(PANEL.0, PANEL.1);
        let fit = |pts: &[(f64, f64)]| {
            let x = draw::range_of(pts.iter().map(|p| p.0), 0.06, 0.05);
            let y = draw::range_of(pts.iter().map(|p| p.1), 0.06, 0.05);
            draw::equal_aspect(x, y, w, h)
        };
        let mut near: Vec<(f64, f64)> = run_points(&r.reference, TOP, 20);
        let mut pushed = near.clone();
        for p in &self.perturbed {
            match p.head {
                Some((pos, gaze)) => {
                    near.extend(run_points(&p.run, TOP, 20));
                    near.push(TOP.of(&pos));
                    let end: Vec<f64> = (0..3).map(|k| pos[k] + HEAD_LINE * gaze[k]).collect();
                    near.push(TOP.of(&end));
                }
                None => pushed.extend(run_points(&p.run, TOP, 20)),
            }
        }
        let intrusion_range = fit(&near);
        // Room for the legend under the path.
        let low = pushed.iter().map(|p| p.1).fold(f64::INFINITY, f64::min);
        let high = pushed.iter().map(|p| p.1).fold(f64::NEG_INFINITY, f64::max);
        pushed.push((pushed[0].0, low - 0.6 * (high - low)));
        let (px, py) = fit(&pushed);
        let z_mid = r.reference.tool_path.iter().map(|p| p.z).sum::<f64>()
            / r.reference.tool_path.len().max(1) as f64;
        let half = 0.5 * (py.end - py.start);
        let pz = z_mid - 0.4 * half..z_mid + 1.6 * half;
        let (lower, upper) = (
            SeriesLabelPosition::LowerLeft,
            SeriesLabelPosition::UpperLeft,
        );
        let styles = [
            (
                TOP,
                colour::INATTENTIVE,
                intrusion_range.clone(),
                lower.clone(),
            ),
            (TOP, colour::ATTENTIVE, intrusion_range, lower.clone()),
            (TOP, colour::SERIES[3], (px.clone(), py), lower),
            (SIDE, colour::SERIES[3], (px, pz), upper),
        ];
        for (k, (p, (view, col, range, at))) in self.perturbed.iter().zip(styles).enumerate() {
            self.perturbed_panel(&panels[8 + k], p, view, range, col, at)?;
        }
        Ok(())
    }
}
