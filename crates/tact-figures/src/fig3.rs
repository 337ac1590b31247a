//! Fig. 3: the tray's demonstrations (top row, grey) beside stochastic reproductions on the simulated WAM
//! (bottom row, black; mode (a), each run with its own attractors drawn from N(μ_i, Σ_i), claim 1's
//! draws), per axis over time. Claim 1: the reproductions vary along the movement like the
//! demonstrations, loose in transport and tight at the end.
use std::path::{Path, PathBuf};

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::Result;
use crate::draw::{self, Figure, colour};
use crate::fig4::TrayData;

/// File stem.
pub const NAME: &str = "fig3-stochastic";

/// Writes `fig3-stochastic.svg` and `.png` from the tray's data.
pub fn write(dir: &Path, data: &TrayData) -> Result<Vec<PathBuf>> {
    draw::write_figure(&Fig3(data), dir, NAME)
}

struct Fig3<'a>(&'a TrayData);

const PANEL: (u32, u32) = (470, 340);
const AXES: [&str; 3] = ["x [m]", "y [m]", "z [m]"];

impl Figure for Fig3<'_> {
    fn size(&self) -> (u32, u32) {
        (3 * PANEL.0, 2 * PANEL.1 + 58)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> draw::DrawResult {
        let d = self.0;
        let r = &d.runs;
        let s = &d.spread;
        let subtitle = format!(
            "Spread across runs (mean s.d.) over 35-60 % / 90-100 % of the movement: demonstrations {:.1} / {:.1} mm, {} reproductions {:.1} / {:.1} mm (claim 1)",
            s.demos_mid_m * 1e3,
            s.demos_end_m * 1e3,
            s.reproductions,
            s.reproductions_mid_m * 1e3,
            s.reproductions_end_m * 1e3
        );
        let body = draw::title(
            root,
            "Fig. 3: tray demonstrations and stochastic reproductions on the simulated WAM",
            Some(&subtitle),
        )?;
        let panels = body.split_evenly((2, 3));
        let t_end = r
            .stochastic
            .iter()
            .chain(std::iter::once(&r.reference))
            .filter_map(|x| x.log.last().map(|l| l.t))
            .fold(r.duration, f64::max);
        for axis in 0..3 {
            let demo_series: Vec<Vec<(f64, f64)>> = r
                .demos
                .iter()
                .map(|demo| {
                    let pts: Vec<(f64, f64)> = demo
                        .position()
                        .chunks(3)
                        .enumerate()
                        .map(|(n, p)| (n as f64 * demo.dt(), p[axis]))
                        .collect();
                    draw::thin(&pts, 2)
                })
                .collect();
            let run_series: Vec<Vec<(f64, f64)>> = r
                .stochastic
                .iter()
                .map(|run| {
                    let pts: Vec<(f64, f64)> =
                        run.log.iter().map(|l| (l.t, l.tool[axis])).collect();
                    draw::thin(&pts, 10)
                })
                .collect();
            let y = draw::range_of(
                demo_series.iter().chain(&run_series).flatten().map(|p| p.1),
                0.06,
                0.05,
            );
            let mut c = draw::chart(
                &panels[axis],
                &format!("demonstrations, {}", &AXES[axis][..1]),
                0.0..t_end,
                y.clone(),
                "time [s]",
                AXES[axis],
            )?;
            for (k, sr) in demo_series.into_iter().enumerate() {
                draw::line(
                    &mut c,
                    sr,
                    colour::DEMO.stroke_width(2),
                    (k == 0).then_some("demonstration (synthetic)"),
                )?;
            }
            draw::legend(&mut c, SeriesLabelPosition::UpperRight)?;
            let mut c = draw::chart(
                &panels[3 + axis],
                &format!("stochastic reproductions on the WAM, {}", &AXES[axis][..1]),
                0.0..t_end,
                y,
                "time [s]",
                AXES[axis],
            )?;
            for (k, sr) in run_series.into_iter().enumerate() {
                draw::line(
                    &mut c,
                    sr,
                    colour::REPRO.stroke_width(1),
                    (k == 0).then_some("reproduction, attractors ~ N(μ_i, Σ_i)"),
                )?;
            }
            draw::legend(&mut c, SeriesLabelPosition::UpperRight)?;
        }
        Ok(())
    }
}
