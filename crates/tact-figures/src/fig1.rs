//! Fig. 1: the 2-D example, from [`crate::planar`] (a 1 kg point driven by the learned mixture of PD
//! systems plus the repulsion; no robot). Set up as `crates/tact-figures/tests/fig1.rs` and its example:
//! [`Fig1Demos::default`] (four synthetic demonstrations of a 1 m arch, loose at the start, tight at the
//! end, seed 1), six states, the defaults of docs/method.md; the head 10 cm to the left of the undisturbed path where
//! it passes at 20 % ("early") and 80 % ("late") of the movement, watching that point or looking straight
//! away from it.
//!
//! Panels: (a) the demonstrations; (b) the model, N(μ_i, Σ_i) at one standard deviation, and stochastic
//! reproductions with attractors drawn from it; (c) the attentive user early and late; (d) the
//! inattentive user; (e) |f_O| and (f) α along each movement.
use plotters::coord::Shift;
use plotters::prelude::*;
use tact_skill::synthetic::Fig1Demos;
use tact_skill::{ReproduceOptions, SkillModel};

use crate::planar::{
    Fig1Learn, Gaze, PlanarHead, PlanarRun, PlanarScenario, head_beside_path, movement_duration,
    run,
};

use crate::draw::{self, Figure, colour};
use crate::measure::{PlanarNumbers, PlanarRunNumbers};
use crate::{FigureError, Result};

/// File stem.
pub const NAME: &str = "fig1-planar";
/// Head offset from the path \[m\] (as `tests/fig1.rs`).
pub const OFFSET: f64 = 0.1;
/// Phase fractions of the early and late user.
pub const EARLY: f64 = 0.2;
pub const LATE: f64 = 0.8;
/// Stochastic reproductions in panel (b) and their seed.
pub const STOCHASTIC: usize = 8;
pub const STOCHASTIC_SEED: u64 = 3;
/// Length of the gaze line \[m\].
const HEAD_LINE: f64 = 0.12;
/// Dots every this many seconds along the runs.
const DOT_EVERY: f64 = 0.1;

/// One run with a user.
pub struct UserRun {
    pub label: String,
    pub early: bool,
    pub gaze: Gaze,
    pub head: PlanarHead,
    pub run: PlanarRun,
}

/// What Fig. 1 draws.
pub struct Fig1Data {
    pub demos: Vec<Vec<(f64, f64)>>,
    pub model: SkillModel,
    pub stochastic: Vec<Vec<(f64, f64)>>,
    pub reference: PlanarRun,
    pub runs: Vec<UserRun>,
    pub numbers: PlanarNumbers,
}

fn err(e: impl std::fmt::Display) -> FigureError {
    FigureError::Compute {
        figure: NAME,
        message: e.to_string(),
    }
}

/// Learns the model and makes the runs.
pub fn compute() -> Result<Fig1Data> {
    let spec = Fig1Demos::default();
    let demos = spec.generate().map_err(err)?;
    let model = spec.learn().map_err(err)?;
    let xy = |p: &[f64]| {
        p.chunks(2)
            .map(|c| (c[0], c[1]))
            .collect::<Vec<(f64, f64)>>()
    };
    let demos: Vec<_> = demos.iter().map(|d| xy(d.position())).collect();
    let steps = 2 * model.mean_samples().ceil() as usize;
    let stochastic = model
        .reproduce_stochastic(
            &ReproduceOptions {
                steps: Some(steps),
                ..ReproduceOptions::default()
            },
            STOCHASTIC,
            STOCHASTIC_SEED,
        )
        .map_err(err)?
        .iter()
        .map(|t| xy(&t.position))
        .collect();
    let reference = run(&model, &PlanarScenario::default()).map_err(err)?;
    let duration = movement_duration(&model);
    let mut runs = Vec::new();
    for (fraction, when) in [(EARLY, "early"), (LATE, "late")] {
        for (gaze, how) in [(Gaze::Watching, "watching"), (Gaze::LookingAway, "away")] {
            let head = head_beside_path(&reference, fraction * duration, OFFSET, gaze);
            let r = run(&model, &PlanarScenario::with_head(head)).map_err(err)?;
            runs.push(UserRun {
                label: format!("{when}-{how}"),
                early: fraction == EARLY,
                gaze,
                head,
                run: r,
            });
        }
    }
    let numbers = PlanarNumbers {
        runs: runs
            .iter()
            .map(|u| PlanarRunNumbers {
                run: u.label.clone(),
                deviation_m: u.run.path_deviation(&reference),
                min_phase_rate: u.run.min_phase_rate().1,
                max_force_n: u.run.max_force().1,
                lag_s: u.run.phase_lag(),
            })
            .collect(),
        max_phase_rate: PlanarScenario::default().max_phase_rate,
    };
    Ok(Fig1Data {
        demos,
        model,
        stochastic,
        reference,
        runs,
        numbers,
    })
}

/// Writes `fig1-planar.svg` and `.png`.
pub fn write(dir: &std::path::Path, data: &Fig1Data) -> Result<Vec<std::path::PathBuf>> {
    draw::write_figure(data, dir, NAME)
}

const PANEL: (u32, u32) = (620, 440);

fn points(run: &PlanarRun, step: usize) -> Vec<(f64, f64)> {
    draw::thin(&run.samples, step)
        .iter()
        .map(|s| (s.position.x, s.position.y))
        .collect()
}

impl Fig1Data {
    fn user_style(&self, u: &UserRun) -> (RGBColor, bool) {
        let c = match u.gaze {
            Gaze::Watching => colour::ATTENTIVE,
            Gaze::LookingAway => colour::INATTENTIVE,
        };
        (c, !u.early)
    }

    fn deviation(&self, u: &UserRun) -> f64 {
        u.run.path_deviation(&self.reference)
    }

    fn spatial_range(&self) -> (std::ops::Range<f64>, std::ops::Range<f64>) {
        let mut xs = Vec::new();
        let mut ys = Vec::new();
        let mut add = |p: (f64, f64)| {
            xs.push(p.0);
            ys.push(p.1);
        };
        self.demos.iter().flatten().for_each(|&p| add(p));
        self.stochastic.iter().flatten().for_each(|&p| add(p));
        for u in &self.runs {
            points(&u.run, 10).into_iter().for_each(&mut add);
            add((u.head.position.x, u.head.position.y));
            let g = u.head.gaze.normalize() * HEAD_LINE;
            add((u.head.position.x + g.x, u.head.position.y + g.y));
        }
        let x = draw::range_of(xs, 0.05, 0.1);
        let y = draw::range_of(ys, 0.08, 0.1);
        let (w, h) = draw::plot_area(PANEL.0, PANEL.1);
        draw::equal_aspect(x, y, w, h)
    }

    fn users<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
        caption: &str,
        gaze: Gaze,
    ) -> draw::DrawResult {
        let (x, y) = self.spatial_range();
        let mut c = draw::chart(area, caption, x, y, "x [m]", "y [m]")?;
        draw::line(
            &mut c,
            points(&self.reference, 10),
            colour::NOMINAL.stroke_width(2),
            Some("no user"),
        )?;
        let dot_step = (DOT_EVERY / self.reference.dt).round() as usize;
        for u in self.runs.iter().filter(|u| u.gaze == gaze) {
            let (col, late) = self.user_style(u);
            let label = format!(
                "user {} ({} %): deviation {:.1} cm",
                if late { "late" } else { "early" },
                if late { LATE * 100.0 } else { EARLY * 100.0 },
                self.deviation(u) * 100.0
            );
            let style = col.stroke_width(2);
            if late {
                draw::dashed(&mut c, points(&u.run, 10), style, Some(&label))?;
            } else {
                draw::line(&mut c, points(&u.run, 10), style, Some(&label))?;
            }
            draw::dots(&mut c, &points(&u.run, dot_step), 2, col.filled())?;
        }
        draw::dots(
            &mut c,
            &points(&self.reference, dot_step),
            2,
            colour::NOMINAL.filled(),
        )?;
        let mut first = true;
        for u in self.runs.iter().filter(|u| u.gaze == gaze) {
            let p = (u.head.position.x, u.head.position.y);
            let g = (u.head.gaze.x, u.head.gaze.y);
            if first {
                draw::head(&mut c, p, g, HEAD_LINE)?;
                first = false;
            } else {
                draw_head_unlabelled(&mut c, p, g, HEAD_LINE)?;
            }
        }
        draw::legend(&mut c, SeriesLabelPosition::LowerRight)?;
        draw::note(&c, "dots every 0.1 s", 0)
    }

    fn over_time<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
        caption: &str,
        y_desc: &str,
        value: impl Fn(&crate::planar::PlanarSample) -> f64,
        y_range: std::ops::Range<f64>,
    ) -> draw::DrawResult {
        let t_end = self.reference.last().time;
        let mut c = draw::chart(area, caption, 0.0..t_end, y_range, "time [s]", y_desc)?;
        let series = |r: &PlanarRun| -> Vec<(f64, f64)> {
            draw::thin(&r.samples, 10)
                .iter()
                .map(|s| (s.time, value(s)))
                .collect()
        };
        draw::line(
            &mut c,
            series(&self.reference),
            colour::NOMINAL.stroke_width(2),
            Some("no user"),
        )?;
        for u in &self.runs {
            let (col, late) = self.user_style(u);
            let label = format!(
                "{} {}",
                if late { "late" } else { "early" },
                match u.gaze {
                    Gaze::Watching => "attentive",
                    Gaze::LookingAway => "inattentive",
                }
            );
            let style = col.stroke_width(2);
            if late {
                draw::dashed(&mut c, series(&u.run), style, Some(&label))?;
            } else {
                draw::line(&mut c, series(&u.run), style, Some(&label))?;
            }
        }
        draw::legend(&mut c, SeriesLabelPosition::UpperRight)
    }
}

fn draw_head_unlabelled<DB: DrawingBackend>(
    c: &mut draw::Chart<'_, DB>,
    p: (f64, f64),
    g: (f64, f64),
    length: f64,
) -> draw::DrawResult {
    let n = (g.0 * g.0 + g.1 * g.1).sqrt().max(1e-12);
    c.draw_series(std::iter::once(PathElement::new(
        vec![p, (p.0 + length * g.0 / n, p.1 + length * g.1 / n)],
        BLACK.stroke_width(2),
    )))
    .map_err(draw::de)?;
    c.draw_series(std::iter::once(Circle::new(p, 6, colour::HEAD.filled())))
        .map_err(draw::de)?;
    Ok(())
}

impl Figure for Fig1Data {
    fn size(&self) -> (u32, u32) {
        (2 * PANEL.0, 3 * PANEL.1 + 58)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> draw::DrawResult {
        let body = draw::title(
            root,
            "Fig. 1: learning and reproduction in 2-D, with a user beside the path",
            Some(
                "tact_figures::planar: 4 synthetic demonstrations, 6 states, 1 kg point; σ_d = 0.25 m, σ_ω = 1 rad, f_max = 30 N, α_max = 2/s; head 10 cm beside the path",
            ),
        )?;
        let panels = body.split_evenly((3, 2));
        let (x, y) = self.spatial_range();

        // (a) Demonstrations.
        let mut c = draw::chart(
            &panels[0],
            "(a) demonstrations",
            x.clone(),
            y.clone(),
            "x [m]",
            "y [m]",
        )?;
        for (k, d) in self.demos.iter().enumerate() {
            draw::line(
                &mut c,
                draw::thin(d, 2),
                colour::DEMO.stroke_width(2),
                (k == 0).then_some("demonstration"),
            )?;
        }
        let starts: Vec<_> = self.demos.iter().map(|d| d[0]).collect();
        draw::dots(&mut c, &starts, 4, colour::DEMO.filled())?;
        draw::legend(&mut c, SeriesLabelPosition::LowerRight)?;
        draw::note(
            &c,
            "start: dots; spread wide at the start, tight at the end",
            0,
        )?;

        // (b) Model and stochastic reproductions.
        let mut c = draw::chart(
            &panels[1],
            "(b) model N(μ_i, Σ_i) and stochastic reproductions",
            x,
            y,
            "x [m]",
            "y [m]",
        )?;
        let dim = self.model.dim();
        for i in 0..self.model.states() {
            let mu = self.model.attractor(i);
            let s = self.model.covariance(i);
            let axes = draw::axes_of([s[0], s[1], s[dim], s[dim + 1]], |l| l.max(0.0).sqrt());
            draw::ellipse(&mut c, (mu[0], mu[1]), axes, colour::SIGMA)?;
        }
        let centres: Vec<_> = (0..self.model.states())
            .map(|i| (self.model.attractor(i)[0], self.model.attractor(i)[1]))
            .collect();
        c.draw_series(
            centres
                .iter()
                .map(|&p| Circle::new(p, 3, colour::SIGMA.filled())),
        )
        .map_err(draw::de)?
        .label("μ_i, Σ_i (1 s.d.)")
        .legend(draw::legend_dot(colour::SIGMA));
        for (k, s) in self.stochastic.iter().enumerate() {
            draw::line(
                &mut c,
                draw::thin(s, 2),
                colour::REPRO.stroke_width(1),
                (k == 0).then_some("reproduction, attractors ~ N(μ_i, Σ_i)"),
            )?;
        }
        draw::legend(&mut c, SeriesLabelPosition::LowerRight)?;

        // (c), (d) Users.
        self.users(
            &panels[2],
            "(c) user on the path, attentive (watching the point)",
            Gaze::Watching,
        )?;
        self.users(
            &panels[3],
            "(d) user on the path, inattentive (looking away)",
            Gaze::LookingAway,
        )?;

        // (e), (f) |f_O| and α.
        let f_max = self
            .runs
            .iter()
            .map(|u| u.run.max_force().1)
            .fold(1.0, f64::max);
        self.over_time(
            &panels[4],
            "(e) repulsive force |f_O| along the movement",
            "|f_O| [N]",
            |s| s.force_norm(),
            0.0..1.5 * f_max,
        )?;
        let a_max = self.numbers.max_phase_rate;
        self.over_time(
            &panels[5],
            "(f) phase rate α = (1 − r) α_max along the movement",
            "α [1/s]",
            |s| s.phase_rate,
            0.0..1.6 * a_max,
        )?;
        Ok(())
    }
}
