//! Scatter and step charts (a randomised study's closest approach against head speed, its distribution
//! as a CDF): panels in a grid sharing the axes' ranges, each with its series and legend, and reference
//! lines across every panel (a threshold such as d_min), as SVG or PNG with the embedded font.
use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::{FAMILY, PlotError, format_tick, register_font, series_colour};

/// How a series is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SeriesKind {
    /// One dot per point.
    Points,
    /// A staircase from (x₀, 0) through the points in order (an empirical CDF).
    Steps,
}

/// Where a panel's legend goes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Corner {
    UpperLeft,
    UpperRight,
    LowerLeft,
    LowerRight,
}

/// One series of a panel.
#[derive(Debug, Clone, PartialEq)]
pub struct XySeries {
    pub name: String,
    /// Its colour: the index into the palette ([`series_colour`]).
    pub colour: usize,
    pub kind: SeriesKind,
    pub points: Vec<(f64, f64)>,
}

/// One panel: a title and its series.
#[derive(Debug, Clone, PartialEq)]
pub struct XyPanel {
    pub title: String,
    pub series: Vec<XySeries>,
}

/// A horizontal or vertical line across every panel, labelled: red and solid when `strong` (a
/// threshold), else grey and dashed.
#[derive(Debug, Clone, PartialEq)]
pub struct RefLine {
    pub value: f64,
    pub label: String,
    pub strong: bool,
}

/// A figure of scatter or step panels.
#[derive(Debug, Clone, PartialEq)]
pub struct XyChart {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    /// The axes' ranges; `None`: from the data (and the reference lines), padded.
    pub x_range: Option<(f64, f64)>,
    pub y_range: Option<(f64, f64)>,
    /// Panels per row.
    pub columns: usize,
    pub panels: Vec<XyPanel>,
    /// Lines y = value and x = value.
    pub h_lines: Vec<RefLine>,
    pub v_lines: Vec<RefLine>,
    /// Where each panel's legend goes.
    pub legend: Corner,
}

const PANEL_W: u32 = 480;
const PANEL_H: u32 = 360;
const TITLE_H: u32 = 40;

fn extent(values: impl Iterator<Item = f64>) -> Option<(f64, f64)> {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        });
    if lo > hi {
        return None;
    }
    let span = if hi > lo { hi - lo } else { 1.0 };
    Some((lo - 0.05 * span, hi + 0.05 * span))
}

impl XyChart {
    fn grid(&self) -> (u32, u32) {
        let cols = self.columns.clamp(1, self.panels.len().max(1));
        let rows = self.panels.len().div_ceil(cols).max(1);
        (cols as u32, rows as u32)
    }

    /// The figure's size in pixels.
    pub fn size(&self) -> (u32, u32) {
        let (cols, rows) = self.grid();
        // The title at 20 px: about 11 px per character.
        let title = 40 + 11 * self.title.chars().count() as u32;
        ((cols * PANEL_W).max(title), TITLE_H + rows * PANEL_H)
    }

    fn ranges(&self) -> ((f64, f64), (f64, f64)) {
        let points = || {
            self.panels
                .iter()
                .flat_map(|p| &p.series)
                .flat_map(|s| &s.points)
        };
        let x = self.x_range.or_else(|| {
            extent(
                points()
                    .map(|p| p.0)
                    .chain(self.v_lines.iter().map(|l| l.value)),
            )
        });
        let y = self.y_range.or_else(|| {
            extent(
                points()
                    .map(|p| p.1)
                    .chain(self.h_lines.iter().map(|l| l.value)),
            )
        });
        (x.unwrap_or((0.0, 1.0)), y.unwrap_or((0.0, 1.0)))
    }

    /// Writes the figure as SVG.
    pub fn write_svg(&self, path: &Path) -> Result<(), PlotError> {
        register_font();
        let root = SVGBackend::new(path, self.size()).into_drawing_area();
        self.draw(&root).map_err(|message| PlotError::Draw {
            file: path.display().to_string(),
            message,
        })
    }

    /// Writes the figure as PNG.
    pub fn write_png(&self, path: &Path) -> Result<(), PlotError> {
        register_font();
        let root = BitMapBackend::new(path, self.size()).into_drawing_area();
        self.draw(&root).map_err(|message| PlotError::Draw {
            file: path.display().to_string(),
            message,
        })
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        if self.panels.is_empty() {
            return Err(PlotError::Empty.to_string());
        }
        let e = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
        root.fill(&WHITE).map_err(e)?;
        let (body, title) = {
            let (t, b) = root.split_vertically(TITLE_H);
            (b, t)
        };
        title
            .titled(&self.title, (FAMILY, 20))
            .map(|_| ())
            .map_err(e)?;
        let (cols, rows) = self.grid();
        let areas = body.split_evenly((rows as usize, cols as usize));
        for (panel, area) in self.panels.iter().zip(areas.iter()) {
            self.draw_panel(area, panel)?;
        }
        root.present().map_err(e)?;
        Ok(())
    }

    fn draw_panel<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
        panel: &XyPanel,
    ) -> Result<(), String> {
        let e = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
        let ((x0, x1), (y0, y1)) = self.ranges();
        let mut chart = ChartBuilder::on(area)
            .caption(&panel.title, (FAMILY, 16))
            .margin(10)
            .x_label_area_size(44)
            .y_label_area_size(62)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(e)?;
        chart
            .configure_mesh()
            .max_light_lines(2)
            .x_desc(self.x_label.as_str())
            .y_desc(self.y_label.as_str())
            .label_style((FAMILY, 12))
            .axis_desc_style((FAMILY, 13))
            .x_label_formatter(&|v| format_tick(*v))
            .y_label_formatter(&|v| format_tick(*v))
            .draw()
            .map_err(e)?;
        let lines = self
            .h_lines
            .iter()
            .map(|l| (l, true))
            .chain(self.v_lines.iter().map(|l| (l, false)));
        for (l, horizontal) in lines {
            let (colour, width, pieces) = if l.strong {
                (RGBColor(0xc0, 0x10, 0x10), 2, 1)
            } else {
                (RGBColor(0x60, 0x60, 0x60), 1, 40)
            };
            let v = l.value;
            let (a, b) = if horizontal { (x0, x1) } else { (y0, y1) };
            let segments = (0..pieces).map(move |k| {
                let t0 = a + (b - a) * k as f64 / pieces as f64;
                let t1 = t0 + (b - a) / pieces as f64 * if pieces > 1 { 0.5 } else { 1.0 };
                let ends = if horizontal {
                    vec![(t0, v), (t1, v)]
                } else {
                    vec![(v, t0), (v, t1)]
                };
                PathElement::new(ends, colour.stroke_width(width))
            });
            chart
                .draw_series(segments)
                .map_err(e)?
                .label(l.label.clone())
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 16, y)], colour.stroke_width(width))
                });
        }
        for s in &panel.series {
            let c = series_colour(s.colour);
            let drawn = match s.kind {
                SeriesKind::Points => chart
                    .draw_series(
                        s.points
                            .iter()
                            .filter(|p| p.0.is_finite() && p.1.is_finite())
                            .map(|&p| Circle::new(p, 2, c.mix(0.7).filled())),
                    )
                    .map_err(e)?,
                SeriesKind::Steps => {
                    let mut line = Vec::with_capacity(2 * s.points.len() + 1);
                    if let Some(&(x, _)) = s.points.first() {
                        line.push((x, 0.0));
                    }
                    for (k, &(x, y)) in s.points.iter().enumerate() {
                        if k > 0 {
                            line.push((x, s.points[k - 1].1));
                        }
                        line.push((x, y));
                    }
                    chart
                        .draw_series(std::iter::once(PathElement::new(line, c.stroke_width(2))))
                        .map_err(e)?
                }
            };
            drawn
                .label(s.name.clone())
                .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 10, y + 5)], c.filled()));
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .label_font((FAMILY, 12))
            .position(match self.legend {
                Corner::UpperLeft => SeriesLabelPosition::UpperLeft,
                Corner::UpperRight => SeriesLabelPosition::UpperRight,
                Corner::LowerLeft => SeriesLabelPosition::LowerLeft,
                Corner::LowerRight => SeriesLabelPosition::LowerRight,
            })
            .draw()
            .map_err(e)?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_scatter_and_a_cdf_are_written() {
        let dir = std::env::temp_dir().join(format!("tact-plot-xy-{}", std::process::id()));
        let keep = std::env::var_os("TACT_KEEP").is_some();
        std::fs::create_dir_all(&dir).unwrap();
        let chart = XyChart {
            title: "closest approach".into(),
            x_label: "head speed [m/s]".into(),
            y_label: "min head distance [m]".into(),
            x_range: None,
            y_range: None,
            columns: 2,
            panels: (0..3)
                .map(|k| XyPanel {
                    title: format!("strategy {k}"),
                    series: vec![
                        XySeries {
                            name: "runs".into(),
                            colour: k,
                            kind: SeriesKind::Points,
                            points: vec![(0.3, 0.2), (1.2, 0.12), (1.6, f64::NAN)],
                        },
                        XySeries {
                            name: "cdf".into(),
                            colour: k,
                            kind: SeriesKind::Steps,
                            points: vec![(0.1, 0.0), (0.2, 0.5), (0.3, 1.0)],
                        },
                    ],
                })
                .collect(),
            h_lines: vec![RefLine {
                value: 0.15,
                label: "d_min".into(),
                strong: true,
            }],
            v_lines: vec![RefLine {
                value: 1.0,
                label: "1 m/s".into(),
                strong: false,
            }],
            legend: Corner::UpperRight,
        };
        chart.write_svg(&dir.join("a.svg")).unwrap();
        chart.write_png(&dir.join("a.png")).unwrap();
        let svg = std::fs::read_to_string(dir.join("a.svg")).unwrap();
        assert!(svg.contains("d_min") && svg.contains("strategy 2"));
        assert!(std::fs::metadata(dir.join("a.png")).unwrap().len() > 1000);
        if !keep {
            let _ = std::fs::remove_dir_all(&dir);
        }
    }
}
