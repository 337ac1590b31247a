//! Grouped bar charts of study metrics, written as SVG and PNG; scatter and step charts ([`xy`]).
//!
//! A [`GroupedBars`] chart has one panel per task; in each panel one group of bars per scenario and one
//! bar per controller (one colour per controller, the same in every panel), with a whisker from the
//! smallest to the largest value over seeds where they differ. Text is laid out and rasterised with a
//! font embedded in the crate (a subset of DejaVu Sans, `fonts/`), so a PNG needs no font installed on
//! the machine.
use std::path::Path;
use std::sync::Once;

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

pub mod xy;
pub use xy::{Corner, RefLine, SeriesKind, XyChart, XyPanel, XySeries};

/// DejaVu Sans, subset to Latin-1, Greek and a few symbols (see `fonts/LICENSE`).
const FONT: &[u8] = include_bytes!("../fonts/DejaVuSans-subset.ttf");
const FAMILY: &str = "sans-serif";

/// Why a chart could not be written.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    #[error("{file}: {message}")]
    Draw { file: String, message: String },
    #[error("the chart has no panels or no series")]
    Empty,
}

/// One bar: the mean over seeds and the range.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bar {
    pub mean: f64,
    pub min: f64,
    pub max: f64,
}

/// One panel (a task): groups along x, one bar per series in each group.
#[derive(Debug, Clone, PartialEq)]
pub struct Panel {
    pub title: String,
    pub groups: Vec<String>,
    /// `values[group][series]`; `None` where the combination was not run.
    pub values: Vec<Vec<Option<Bar>>>,
}

/// A figure of grouped bars.
#[derive(Debug, Clone, PartialEq)]
pub struct GroupedBars {
    pub title: String,
    /// The y axis label, with its unit, e.g. `max deviation \[m\]`.
    pub y_label: String,
    /// The x axis label, e.g. `scenario`.
    pub x_label: String,
    /// The series (controllers), in legend order.
    pub series: Vec<String>,
    pub panels: Vec<Panel>,
}

/// Tableau 10.
const PALETTE: [RGBColor; 10] = [
    RGBColor(0x4e, 0x79, 0xa7),
    RGBColor(0xf2, 0x8e, 0x2b),
    RGBColor(0xe1, 0x57, 0x59),
    RGBColor(0x76, 0xb7, 0xb2),
    RGBColor(0x59, 0xa1, 0x4f),
    RGBColor(0xed, 0xc9, 0x48),
    RGBColor(0xb0, 0x7a, 0xa1),
    RGBColor(0xff, 0x9d, 0xa7),
    RGBColor(0x9c, 0x75, 0x5f),
    RGBColor(0xba, 0xb0, 0xac),
];

/// The colour of series `k`.
pub fn series_colour(k: usize) -> RGBColor {
    PALETTE[k % PALETTE.len()]
}

fn register_font() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        // The embedded file is a valid TrueType font; a failure here would be a build defect, caught
        // by the crate's tests.
        let _ = plotters::style::register_font(FAMILY, FontStyle::Normal, FONT);
        let _ = plotters::style::register_font(FAMILY, FontStyle::Bold, FONT);
    });
}

/// Registers the embedded font with plotters (once per process) and returns its family name, for other
/// crates' figures: text drawn in this family is laid out and rasterised from the embedded font, so a
/// PNG needs no font installed on the machine. The subset covers Latin-1, Greek, sub- and superscript
/// digits and a few symbols (− √ ∞ ≈ ≤ ≥ ⋅ ← →); other characters render as nothing in a PNG.
pub fn embedded_font_family() -> &'static str {
    register_font();
    FAMILY
}

const TITLE_H: u32 = 34;
const LEGEND_H: u32 = 26;
const PANEL_H: u32 = 380;
const BAR_W: u32 = 16;
const GROUP_GAP: u32 = 22;
const Y_AREA: u32 = 70;
const X_AREA: u32 = 62;

/// Splits a label at hyphens into lines of at most about `width` characters.
fn wrap(label: &str, width: usize) -> Vec<String> {
    let mut lines: Vec<String> = Vec::new();
    let mut line = String::new();
    let parts: Vec<&str> = label.split_inclusive(['-', '+']).collect();
    for part in parts {
        if !line.is_empty() && line.chars().count() + part.chars().count() > width {
            lines.push(std::mem::take(&mut line));
        }
        line.push_str(part);
    }
    if !line.is_empty() {
        lines.push(line);
    }
    lines
}

impl GroupedBars {
    fn panel_width(&self, panel: &Panel) -> u32 {
        let group = self.series.len() as u32 * BAR_W + GROUP_GAP;
        (Y_AREA + 20 + panel.groups.len().max(1) as u32 * group).max(300)
    }

    /// The figure's size in pixels.
    pub fn size(&self) -> (u32, u32) {
        let panels: u32 = self.panels.iter().map(|p| self.panel_width(p)).sum();
        // The title at 20 px: about 11 px per character.
        let title = 40 + 11 * self.title.chars().count() as u32;
        let w = panels.max(title).max(400);
        let legend_rows = self.legend_rows(w);
        (w, TITLE_H + LEGEND_H * legend_rows.len() as u32 + PANEL_H)
    }

    /// The legend entries laid out in rows that fit `width` (estimated at 7 px per character).
    fn legend_rows(&self, width: u32) -> Vec<Vec<usize>> {
        let mut rows: Vec<Vec<usize>> = vec![Vec::new()];
        let mut used = 10;
        for (k, name) in self.series.iter().enumerate() {
            let w = 30 + 7 * name.chars().count() as u32;
            if used + w > width
                && let Some(last) = rows.last()
                && !last.is_empty()
            {
                rows.push(Vec::new());
                used = 10;
            }
            if let Some(last) = rows.last_mut() {
                last.push(k);
            }
            used += w;
        }
        rows
    }

    /// Writes the figure as SVG.
    pub fn write_svg(&self, path: &Path) -> Result<(), PlotError> {
        register_font();
        let size = self.size();
        let root = SVGBackend::new(path, size).into_drawing_area();
        self.draw(&root).map_err(|message| PlotError::Draw {
            file: path.display().to_string(),
            message,
        })
    }

    /// Writes the figure as PNG.
    pub fn write_png(&self, path: &Path) -> Result<(), PlotError> {
        register_font();
        let size = self.size();
        let root = BitMapBackend::new(path, size).into_drawing_area();
        self.draw(&root).map_err(|message| PlotError::Draw {
            file: path.display().to_string(),
            message,
        })
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        if self.panels.is_empty() || self.series.is_empty() {
            return Err(PlotError::Empty.to_string());
        }
        let e = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
        root.fill(&WHITE).map_err(e)?;
        let (width, _) = self.size();
        let title = (FAMILY, 20).into_font().color(&BLACK);
        root.draw(&Text::new(
            self.title.clone(),
            (width as i32 / 2, 8),
            title.pos(Pos::new(HPos::Center, VPos::Top)),
        ))
        .map_err(e)?;
        // The legend, centred under the title.
        let legend = (FAMILY, 14).into_font().color(&BLACK);
        let rows = self.legend_rows(width);
        for (r, row) in rows.iter().enumerate() {
            let row_w: i32 = row
                .iter()
                .map(|&k| 30 + 7 * self.series[k].chars().count() as i32)
                .sum();
            let mut x = (width as i32 - row_w) / 2;
            let y = (TITLE_H + LEGEND_H * r as u32) as i32 + 6;
            for &k in row {
                let c = series_colour(k);
                root.draw(&Rectangle::new([(x, y), (x + 14, y + 14)], c.filled()))
                    .map_err(e)?;
                root.draw(&Text::new(
                    self.series[k].clone(),
                    (x + 20, y + 7),
                    legend.pos(Pos::new(HPos::Left, VPos::Center)),
                ))
                .map_err(e)?;
                x += 30 + 7 * self.series[k].chars().count() as i32;
            }
        }
        let top = TITLE_H + LEGEND_H * rows.len() as u32;
        let (_, body) = root.split_vertically(top);
        let mut rest = body;
        for panel in &self.panels {
            let w = self.panel_width(panel);
            let (area, next) = rest.split_horizontally(w);
            rest = next;
            self.draw_panel(&area, root, panel)?;
        }
        root.present().map_err(e)?;
        Ok(())
    }

    fn draw_panel<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
        root: &DrawingArea<DB, Shift>,
        panel: &Panel,
    ) -> Result<(), String> {
        let e = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
        let groups = panel.groups.len().max(1);
        let bars = panel.values.iter().flatten().flatten();
        let (mut lo, mut hi) = (0.0f64, 0.0f64);
        for b in bars {
            for v in [b.mean, b.min, b.max] {
                if v.is_finite() {
                    lo = lo.min(v);
                    hi = hi.max(v);
                }
            }
        }
        if hi - lo <= 0.0 {
            hi = lo + 1.0;
        }
        let pad = 0.08 * (hi - lo);
        let y_range = if lo < 0.0 { lo - pad } else { 0.0 }..hi + pad;
        let mut chart = ChartBuilder::on(area)
            .caption(&panel.title, (FAMILY, 16))
            .margin(8)
            .x_label_area_size(X_AREA)
            .y_label_area_size(Y_AREA)
            .build_cartesian_2d(0.0..groups as f64, y_range)
            .map_err(e)?;
        chart
            .configure_mesh()
            .disable_x_mesh()
            .x_labels(0)
            .y_labels(8)
            .max_light_lines(2)
            .y_desc(self.y_label.as_str())
            .x_desc(self.x_label.as_str())
            .label_style((FAMILY, 12))
            .axis_desc_style((FAMILY, 14))
            .y_label_formatter(&|v| format_tick(*v))
            .draw()
            .map_err(e)?;
        let series = self.series.len();
        let group_px = (series as u32 * BAR_W + GROUP_GAP) as f64;
        // A bar's share of a group (one group spans 1.0 in x).
        let bar = BAR_W as f64 / group_px;
        let first = GROUP_GAP as f64 * 0.5 / group_px;
        for (g, row) in panel.values.iter().enumerate() {
            for (k, value) in row.iter().enumerate() {
                let Some(b) = value else { continue };
                if !b.mean.is_finite() {
                    continue;
                }
                let x0 = g as f64 + first + k as f64 * bar;
                let x1 = x0 + bar * 0.9;
                let c = series_colour(k);
                chart
                    .draw_series(std::iter::once(Rectangle::new(
                        [(x0, 0.0), (x1, b.mean)],
                        c.filled(),
                    )))
                    .map_err(e)?;
                if b.max > b.min && b.min.is_finite() && b.max.is_finite() {
                    let xm = 0.5 * (x0 + x1);
                    let cap = 0.3 * (x1 - x0);
                    let style = BLACK.stroke_width(1);
                    let lines = [
                        vec![(xm, b.min), (xm, b.max)],
                        vec![(xm - cap, b.min), (xm + cap, b.min)],
                        vec![(xm - cap, b.max), (xm + cap, b.max)],
                    ];
                    chart
                        .draw_series(lines.into_iter().map(|l| PathElement::new(l, style)))
                        .map_err(e)?;
                }
            }
        }
        // Group labels under the axis, wrapped at hyphens.
        let y_min = chart.y_range().start;
        let label = (FAMILY, 12).into_font().color(&BLACK);
        let chars = ((group_px / 7.0).floor() as usize).max(6);
        for (g, name) in panel.groups.iter().enumerate() {
            let (px, py) = chart.backend_coord(&(g as f64 + 0.5, y_min));
            for (line_no, line) in wrap(name, chars).iter().enumerate() {
                root.draw(&Text::new(
                    line.clone(),
                    (px, py + 6 + 14 * line_no as i32),
                    label.pos(Pos::new(HPos::Center, VPos::Top)),
                ))
                .map_err(e)?;
            }
        }
        Ok(())
    }
}

/// A tick label: few significant digits, exponent form for very small or large values.
pub fn format_tick(v: f64) -> String {
    let a = v.abs();
    if v == 0.0 {
        "0".into()
    } else if !(1e-3..1e5).contains(&a) {
        format!("{v:.1e}")
    } else {
        let s = format!("{v:.4}");
        let s = s.trim_end_matches('0').trim_end_matches('.');
        s.to_string()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn chart() -> GroupedBars {
        let b = |m: f64| {
            Some(Bar {
                mean: m,
                min: 0.8 * m,
                max: 1.1 * m,
            })
        };
        GroupedBars {
            title: "max deviation from the undisturbed path".into(),
            y_label: "max deviation [m]".into(),
            x_label: "scenario".into(),
            series: vec!["superposition".into(), "qp-strict".into()],
            panels: vec![
                Panel {
                    title: "tray".into(),
                    groups: vec!["none".into(), "early-inattentive".into()],
                    values: vec![vec![b(0.0), b(0.0)], vec![b(0.05), None]],
                },
                Panel {
                    title: "ironing".into(),
                    groups: vec!["push-vertical".into()],
                    values: vec![vec![b(0.02), b(0.01)]],
                },
            ],
        }
    }

    #[test]
    fn writes_svg_and_png_with_text() {
        let dir = std::env::temp_dir().join(format!("tact-plot-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let c = chart();
        c.write_svg(&dir.join("a.svg")).unwrap();
        c.write_png(&dir.join("a.png")).unwrap();
        let svg = std::fs::read_to_string(dir.join("a.svg")).unwrap();
        for text in [
            "max deviation [m]",
            "superposition",
            "tray",
            "ironing",
            "inattentive",
        ] {
            assert!(svg.contains(text), "{text} missing from the SVG");
        }
        let png = std::fs::read(dir.join("a.png")).unwrap();
        assert_eq!(&png[1..4], b"PNG");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn labels_wrap_at_hyphens() {
        assert_eq!(wrap("early-inattentive", 10), ["early-", "inattentive"]);
        assert_eq!(wrap("none", 10), ["none"]);
        assert_eq!(format_tick(0.05), "0.05");
        assert_eq!(format_tick(1.0e-5), "1.0e-5");
    }

    #[test]
    fn empty_chart_is_refused() {
        let mut c = chart();
        c.series.clear();
        let err = c
            .write_svg(&std::env::temp_dir().join("never.svg"))
            .unwrap_err();
        assert!(err.to_string().contains("no panels or no series"), "{err}");
    }
}
