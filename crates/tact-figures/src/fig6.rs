//! Fig. 6 left: the risk indicator r = exp(−d²/(2σ_d²)) · exp(−(ω − π)²/(2σ_ω²)) of `tact_risk` with
//! the defaults of docs/method.md (σ_d = 0.25 m, σ_ω = 1 rad), over the head's distance d to the robot and the angle
//! ω between its gaze and the direction to the robot (ω = 0: looking at the robot; π: facing away). Left,
//! a heat map with contours; right, r against d for a few gaze angles. Claim 8.
use std::f64::consts::PI;
use std::path::{Path, PathBuf};

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use tact_risk::RiskIndicator;

use crate::Result;
use crate::draw::{self, Figure};
use crate::measure::RiskNumbers;

/// File stem.
pub const NAME: &str = "fig6-risk";
/// The distance axis \[m\].
pub const D_MAX: f64 = 1.0;
const CELLS: (usize, usize) = (100, 63);
const CONTOURS: [f64; 5] = [0.1, 0.3, 0.5, 0.7, 0.9];

/// The risk data.
pub struct RiskData {
    pub indicator: RiskIndicator,
    pub numbers: RiskNumbers,
}

impl RiskData {
    /// The indicator with the defaults of docs/method.md and its value at a few points.
    pub fn compute() -> Result<Self> {
        let indicator = RiskIndicator::default();
        let p = *indicator.params();
        let r = |d, w| indicator.risk_at(d, w);
        let numbers = RiskNumbers {
            sigma_distance_m: p.sigma_distance,
            sigma_gaze_rad: p.sigma_gaze,
            r_touching_facing_away: r(0.0, PI),
            r_sigma_facing_away: r(p.sigma_distance, PI),
            r_touching_watching: r(0.0, 0.0),
            r_sigma_side: r(p.sigma_distance, PI / 2.0),
            r_1m_facing_away: r(1.0, PI),
        };
        Ok(Self { indicator, numbers })
    }
}

/// Writes `fig6-risk.svg` and `.png`.
pub fn write(dir: &Path, data: &RiskData) -> Result<Vec<PathBuf>> {
    draw::write_figure(data, dir, NAME)
}

/// A colour map from white-yellow (0) through orange and red to dark red (1).
pub fn heat(v: f64) -> RGBColor {
    const STOPS: [(f64, (f64, f64, f64)); 5] = [
        (0.0, (255.0, 255.0, 229.0)),
        (0.25, (254.0, 217.0, 118.0)),
        (0.5, (253.0, 141.0, 60.0)),
        (0.75, (227.0, 26.0, 28.0)),
        (1.0, (128.0, 0.0, 38.0)),
    ];
    let v = v.clamp(0.0, 1.0);
    let k = STOPS
        .iter()
        .position(|s| s.0 >= v)
        .unwrap_or(STOPS.len() - 1)
        .max(1);
    let (a, b) = (STOPS[k - 1], STOPS[k]);
    let w = (v - a.0) / (b.0 - a.0);
    let mix = |x: f64, y: f64| (x + (y - x) * w).round() as u8;
    RGBColor(mix(a.1.0, b.1.0), mix(a.1.1, b.1.1), mix(a.1.2, b.1.2))
}

impl Figure for RiskData {
    fn size(&self) -> (u32, u32) {
        (1280, 560)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> draw::DrawResult {
        let n = &self.numbers;
        let subtitle = format!(
            "tact_risk, σ_d = {} m, σ_ω = {} rad: r(0, π) = {:.2}, r(σ_d, π) = {:.3}, r(σ_d, π/2) = {:.3}, r(0, 0) = {:.4}, r(1 m, π) = {:.1e} (claim 8)",
            n.sigma_distance_m,
            n.sigma_gaze_rad,
            n.r_touching_facing_away,
            n.r_sigma_facing_away,
            n.r_sigma_side,
            n.r_touching_watching,
            n.r_1m_facing_away
        );
        let body = draw::title(
            root,
            "Fig. 6 (left): risk r over the head's distance d and gaze angle ω",
            Some(&subtitle),
        )?;
        let (w, _) = body.dim_in_pixel();
        let (left, right) = body.split_horizontally(w * 55 / 100);
        let (map_area, bar_area) = left.split_horizontally(w * 55 / 100 - 90);

        // Heat map.
        let mut c = draw::chart(
            &map_area,
            "r(d, ω), contours every 0.2 from 0.1",
            0.0..D_MAX,
            0.0..PI,
            "distance d from the head to the robot [m]",
            "gaze angle ω [rad] (0: looking at the robot)",
        )?;
        let (nx, ny) = CELLS;
        let (dx, dy) = (D_MAX / nx as f64, PI / ny as f64);
        let mut cells = Vec::with_capacity(nx * ny);
        for i in 0..nx {
            for j in 0..ny {
                let (d, w) = ((i as f64 + 0.5) * dx, (j as f64 + 0.5) * dy);
                let v = self.indicator.risk_at(d, w);
                cells.push(Rectangle::new(
                    [
                        (i as f64 * dx, j as f64 * dy),
                        ((i + 1) as f64 * dx, (j + 1) as f64 * dy),
                    ],
                    heat(v).filled(),
                ));
            }
        }
        c.draw_series(cells).map_err(draw::de)?;
        let p = *self.indicator.params();
        for level in CONTOURS {
            // r = level ⇔ d²/(2σ_d²) + (ω − π)²/(2σ_ω²) = −ln(level): a quarter ellipse.
            let rho = (-2.0 * level.ln()).sqrt();
            let pts: Vec<(f64, f64)> = (0..=90)
                .map(|k| {
                    let th = 0.5 * PI * k as f64 / 90.0;
                    (
                        p.sigma_distance * rho * th.cos(),
                        PI - p.sigma_gaze * rho * th.sin(),
                    )
                })
                .filter(|&(d, w)| d <= D_MAX && w >= 0.0)
                .collect();
            if let Some(&last) = pts.get(pts.len() / 2) {
                c.draw_series(std::iter::once(PathElement::new(
                    pts.clone(),
                    BLACK.stroke_width(1),
                )))
                .map_err(draw::de)?;
                c.draw_series(std::iter::once(Text::new(
                    format!("{level}"),
                    last,
                    draw::font(12).pos(Pos::new(HPos::Left, VPos::Bottom)),
                )))
                .map_err(draw::de)?;
            }
        }
        // Colour bar.
        let mut bar = ChartBuilder::on(&bar_area)
            .margin(draw::MARGIN)
            .margin_top(draw::MARGIN + draw::CAPTION + 8)
            .x_label_area_size(draw::X_LABEL_AREA)
            .y_label_area_size(40)
            .build_cartesian_2d(0.0..1.0, 0.0..1.0)
            .map_err(draw::de)?;
        bar.configure_mesh()
            .disable_x_mesh()
            .disable_y_mesh()
            .x_labels(0)
            .y_labels(6)
            .y_desc("r")
            .label_style(draw::font(12))
            .axis_desc_style(draw::font(14))
            .y_label_formatter(&|v| draw::tick(*v))
            .draw()
            .map_err(draw::de)?;
        bar.draw_series((0..100).map(|k| {
            let (a, b) = (k as f64 / 100.0, (k + 1) as f64 / 100.0);
            Rectangle::new([(0.0, a), (0.35, b)], heat(0.5 * (a + b)).filled())
        }))
        .map_err(draw::de)?;

        // r against d at a few gaze angles.
        let mut c = draw::chart(
            &right,
            "r against d at fixed gaze angles",
            0.0..D_MAX,
            0.0..1.05,
            "distance d [m]",
            "risk r",
        )?;
        let angles = [
            (PI, "ω = π (facing away)"),
            (0.75 * PI, "ω = 3π/4"),
            (0.5 * PI, "ω = π/2 (side on)"),
            (0.25 * PI, "ω = π/4"),
            (0.0, "ω = 0 (watching)"),
        ];
        for (k, (w, label)) in angles.iter().enumerate() {
            let pts: Vec<(f64, f64)> = (0..=200)
                .map(|i| {
                    let d = D_MAX * i as f64 / 200.0;
                    (d, self.indicator.risk_at(d, *w))
                })
                .collect();
            let col = heat(1.0 - 0.2 * k as f64);
            let col = if k == 4 {
                RGBColor(0x80, 0x80, 0x80)
            } else {
                col
            };
            draw::line(&mut c, pts, col.stroke_width(2), Some(label))?;
        }
        draw::dashed(
            &mut c,
            vec![(p.sigma_distance, 0.0), (p.sigma_distance, 1.05)],
            RGBColor(0x60, 0x60, 0x60).stroke_width(1),
            Some("d = σ_d"),
        )?;
        draw::legend(&mut c, SeriesLabelPosition::UpperRight)
    }
}
