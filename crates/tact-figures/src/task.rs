//! What Figs. 3 to 5 share: a task learned from its synthetic demonstrations, its generalised (kinematic)
//! reproduction, its undisturbed run and its stochastic reproductions on the simulated WAM under mode (a),
//! and the panels that draw them in a 2-D view (a pair of world axes).
use std::ops::Range;

use plotters::coord::Shift;
use plotters::prelude::*;
use tact_sim::controllers::ControllerKind;
use tact_sim::run::RunResult;
use tact_sim::scenario::Scenario;
use tact_skill::{Demonstration, ReproduceOptions, Task, Trajectory};

use crate::draw::{self, colour};
use crate::sim::{Job, Lab, stochastic_setups};
use crate::{FigureError, Result};

/// The controller of the paper's figures: mode (a).
pub const PAPER_MODE: ControllerKind = ControllerKind::Superposition;

/// A task's demonstrations, model and runs on the WAM.
pub struct TaskRuns {
    pub task: Task,
    pub demos: Vec<Demonstration>,
    pub skill: std::sync::Arc<tact_skill::SkillModel>,
    /// The kinematic reproduction with the model's attractors (the generalised path), twice the
    /// movement's length.
    pub nominal: Trajectory,
    /// The undisturbed run on the WAM.
    pub reference: RunResult,
    /// Runs with attractors drawn from N(μ_i, Σ_i), claim 1's draws.
    pub stochastic: Vec<RunResult>,
    /// Nominal duration T̄·dt \[s\].
    pub duration: f64,
}

impl TaskRuns {
    /// Generates the demonstrations (as the lab learned them) and runs the reference and the stochastic
    /// reproductions on the WAM.
    pub fn compute(lab: &Lab, task: Task, figure: &'static str) -> Result<Self> {
        let err = |e: String| FigureError::Compute { figure, message: e };
        let setup = lab.setup(task);
        let demos = tact_skill::synthetic::generate(task, 7, crate::sim::DEMO_SEED)
            .map_err(|e| err(e.to_string()))?;
        let nominal = setup
            .skill
            .reproduce(&ReproduceOptions {
                steps: Some(2 * setup.skill.mean_samples().ceil() as usize),
                ..ReproduceOptions::default()
            })
            .map_err(|e| err(e.to_string()))?;
        let stochastic = stochastic_setups(setup, lab.stochastic_runs())?;
        let mut jobs = vec![Job::new(setup, PAPER_MODE, Scenario::None, None)];
        jobs.extend(
            stochastic
                .iter()
                .map(|s| Job::new(s, PAPER_MODE, Scenario::None, None)),
        );
        let mut results = lab.run_all(&jobs)?;
        let reference = results.remove(0);
        Ok(Self {
            task,
            demos,
            skill: std::sync::Arc::clone(&setup.skill),
            nominal,
            reference,
            stochastic: results,
            duration: setup.duration(),
        })
    }

    /// How the undisturbed run tracks the task.
    pub fn reference_numbers(&self) -> crate::measure::ReferenceNumbers {
        crate::measure::reference_numbers(
            &self.reference.metrics,
            &self.reference.tool_path,
            0.001,
            self.duration,
            |f| crate::measure::mean_height(&self.demos, f),
        )
    }

    /// The position of the kinematic reproduction at phase time `t`.
    pub fn nominal_at(&self, t: f64) -> [f64; 3] {
        let k = self.nominal.phase.partition_point(|&p| p < t);
        let k = k.min(self.nominal.steps() - 1);
        let p = self.nominal.position_at(k);
        [p[0], p[1], p[2]]
    }

    /// Phase times at which the ellipses are drawn: `n` + 1 evenly from 0 to the duration.
    pub fn ellipse_times(&self, n: usize) -> Vec<f64> {
        (0..=n)
            .map(|k| self.duration * k as f64 / n as f64)
            .collect()
    }
}

/// A 2-D view: which world axes go horizontally and vertically.
#[derive(Debug, Clone, Copy)]
pub struct View {
    pub name: &'static str,
    pub h: usize,
    pub v: usize,
}

const AXIS: [&str; 3] = ["x [m]", "y [m]", "z [m]"];

impl View {
    pub fn h_label(&self) -> &'static str {
        AXIS[self.h]
    }
    pub fn v_label(&self) -> &'static str {
        AXIS[self.v]
    }
    /// The view's coordinates of a world point.
    pub fn of(&self, p: &[f64]) -> (f64, f64) {
        (p[self.h], p[self.v])
    }
    /// The 2×2 block of a 3×3 row-major matrix on the view's axes.
    pub fn block(&self, m: &[f64; 9]) -> [f64; 4] {
        [
            m[3 * self.h + self.h],
            m[3 * self.h + self.v],
            m[3 * self.v + self.h],
            m[3 * self.v + self.v],
        ]
    }
}

/// A demonstration's points in a view, every `step`-th.
pub fn demo_points(d: &Demonstration, view: View, step: usize) -> Vec<(f64, f64)> {
    let pts: Vec<(f64, f64)> = d.position().chunks(3).map(|p| view.of(p)).collect();
    draw::thin(&pts, step)
}

/// A run's tool path in a view, every `step`-th point.
pub fn run_points(r: &RunResult, view: View, step: usize) -> Vec<(f64, f64)> {
    let pts: Vec<(f64, f64)> = r.tool_path.iter().map(|p| view.of(p.as_slice())).collect();
    draw::thin(&pts, step)
}

/// How the ellipses of a task figure are drawn.
#[derive(Debug, Clone, Copy)]
pub struct EllipseScale {
    /// Number of intervals between ellipse times.
    pub count: usize,
    /// Metres of semi-axis per unit of stiffness eigenvalue [m·s²].
    pub stiffness: f64,
}

impl TaskRuns {
    /// The range of everything drawn in `view`, with equal aspect for a panel of `panel` pixels.
    pub fn view_range(
        &self,
        view: View,
        panel: (u32, u32),
        extra: &[(f64, f64)],
        scale: EllipseScale,
    ) -> (Range<f64>, Range<f64>) {
        let mut pts: Vec<(f64, f64)> = Vec::new();
        for d in &self.demos {
            pts.extend(demo_points(d, view, 5));
        }
        for r in self
            .stochastic
            .iter()
            .chain(std::iter::once(&self.reference))
        {
            pts.extend(run_points(r, view, 50));
        }
        pts.extend_from_slice(extra);
        let reach = scale.stiffness * self.skill.params().kp_max;
        for t in self.ellipse_times(scale.count) {
            let c = view.of(&self.nominal_at(t));
            pts.push((c.0 - reach, c.1 - reach));
            pts.push((c.0 + reach, c.1 + reach));
        }
        let x = draw::range_of(pts.iter().map(|p| p.0), 0.04, 0.05);
        let y = draw::range_of(pts.iter().map(|p| p.1), 0.04, 0.05);
        let (w, h) = draw::plot_area(panel.0, panel.1);
        draw::equal_aspect(x, y, w, h)
    }

    /// The demonstrations.
    pub fn demos_panel<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
        caption: &str,
        view: View,
        range: (Range<f64>, Range<f64>),
    ) -> draw::DrawResult {
        let mut c = draw::chart(
            area,
            caption,
            range.0,
            range.1,
            view.h_label(),
            view.v_label(),
        )?;
        for (k, d) in self.demos.iter().enumerate() {
            draw::line(
                &mut c,
                demo_points(d, view, 2),
                colour::DEMO.stroke_width(2),
                (k == 0).then_some("demonstration (synthetic)"),
            )?;
        }
        let starts: Vec<_> = self
            .demos
            .iter()
            .map(|d| view.of(&d.position()[..3]))
            .collect();
        c.draw_series(
            starts
                .iter()
                .map(|&p| Circle::new(p, 3, colour::DEMO.filled())),
        )
        .map_err(draw::de)?
        .label("start")
        .legend(draw::legend_dot(colour::DEMO));
        draw::legend(&mut c, SeriesLabelPosition::LowerRight)
    }

    fn nominal_line<DB: DrawingBackend>(
        &self,
        c: &mut draw::Chart<'_, DB>,
        view: View,
    ) -> draw::DrawResult {
        let end = self.nominal.phase.partition_point(|&p| p <= self.duration);
        let pts: Vec<(f64, f64)> = (0..end.max(1))
            .map(|n| view.of(self.nominal.position_at(n)))
            .collect();
        draw::line(
            c,
            pts,
            colour::REPRO.stroke_width(1),
            Some("generalised path (kinematic)"),
        )
    }

    /// Σ̂(t) = Σ h_i Σ_i at one standard deviation along the generalised path.
    pub fn sigma_panel<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
        caption: &str,
        view: View,
        range: (Range<f64>, Range<f64>),
        scale: EllipseScale,
    ) -> draw::DrawResult {
        let mut c = draw::chart(
            area,
            caption,
            range.0,
            range.1,
            view.h_label(),
            view.v_label(),
        )?;
        for d in &self.demos {
            draw::line(
                &mut c,
                demo_points(d, view, 2),
                colour::DEMO.mix(0.45).stroke_width(1),
                None,
            )?;
        }
        for t in self.ellipse_times(scale.count) {
            let mut m = [0.0; 9];
            self.skill
                .covariance_at(t, &mut m)
                .map_err(|e| e.to_string())?;
            let axes = draw::axes_of(view.block(&m), |l| l.max(0.0).sqrt());
            draw::ellipse(&mut c, view.of(&self.nominal_at(t)), axes, colour::SIGMA)?;
        }
        self.nominal_line(&mut c, view)?;
        let mut m = [0.0; 9];
        self.skill
            .covariance_at(0.5 * self.duration, &mut m)
            .map_err(|e| e.to_string())?;
        draw::note(
            &c,
            &format!(
                "s.d. at T/2: x {:.1}, y {:.1}, z {:.1} mm",
                m[0].max(0.0).sqrt() * 1e3,
                m[4].max(0.0).sqrt() * 1e3,
                m[8].max(0.0).sqrt() * 1e3
            ),
            0,
        )?;
        c.draw_series(std::iter::empty::<Circle<(f64, f64), i32>>())
            .map_err(draw::de)?
            .label("Σ(t), 1 s.d., every tenth of T")
            .legend(|(x, y)| {
                Rectangle::new(
                    [(x + 2, y - 5), (x + 16, y + 5)],
                    colour::SIGMA.mix(0.4).filled(),
                )
            });
        draw::legend(&mut c, SeriesLabelPosition::LowerRight)
    }

    /// K̂(t) = Σ h_i K_i, semi-axes proportional to its eigenvalues, along the generalised path.
    pub fn stiffness_panel<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
        caption: &str,
        view: View,
        range: (Range<f64>, Range<f64>),
        scale: EllipseScale,
    ) -> draw::DrawResult {
        let mut c = draw::chart(
            area,
            caption,
            range.0,
            range.1,
            view.h_label(),
            view.v_label(),
        )?;
        for t in self.ellipse_times(scale.count) {
            let mut m = [0.0; 9];
            self.skill
                .stiffness_at(t, &mut m)
                .map_err(|e| e.to_string())?;
            let axes = draw::axes_of(view.block(&m), |l| l.max(0.0) * scale.stiffness);
            draw::ellipse(
                &mut c,
                view.of(&self.nominal_at(t)),
                axes,
                colour::STIFFNESS,
            )?;
        }
        self.nominal_line(&mut c, view)?;
        let mut k = [0.0; 9];
        self.skill
            .stiffness_at(0.5 * self.duration, &mut k)
            .map_err(|e| e.to_string())?;
        draw::note(
            &c,
            &format!(
                "K(T/2) diagonal: x {:.0}, y {:.0}, z {:.0} s⁻²",
                k[0], k[4], k[8]
            ),
            0,
        )?;
        c.draw_series(std::iter::empty::<Circle<(f64, f64), i32>>())
            .map_err(draw::de)?
            .label(format!(
                "K(t): semi-axis = eigenvalue × {:.3} mm·s²",
                scale.stiffness * 1e3
            ))
            .legend(|(x, y)| {
                Rectangle::new(
                    [(x + 2, y - 5), (x + 16, y + 5)],
                    colour::STIFFNESS.mix(0.4).filled(),
                )
            });
        draw::legend(&mut c, SeriesLabelPosition::LowerRight)
    }

    /// The stochastic reproductions on the WAM and the undisturbed run.
    pub fn reproductions_panel<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
        caption: &str,
        view: View,
        range: (Range<f64>, Range<f64>),
    ) -> draw::DrawResult {
        let mut c = draw::chart(
            area,
            caption,
            range.0,
            range.1,
            view.h_label(),
            view.v_label(),
        )?;
        for (k, r) in self.stochastic.iter().enumerate() {
            draw::line(
                &mut c,
                run_points(r, view, 10),
                colour::REPRO.stroke_width(1),
                (k == 0).then_some("WAM, attractors ~ N(μ_i, Σ_i)"),
            )?;
        }
        draw::line(
            &mut c,
            run_points(&self.reference, view, 10),
            colour::NOMINAL.stroke_width(2),
            Some("WAM, learned attractors"),
        )?;
        draw::legend(&mut c, SeriesLabelPosition::LowerRight)
    }
}
