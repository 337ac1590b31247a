//! What every figure shares: writing one drawing as SVG and PNG, the embedded font, colours, charts with
//! labelled axes, equal-aspect ranges, ellipses, heads with their gaze line, legends.
use std::ops::Range;
use std::path::{Path, PathBuf};

use nalgebra::{Matrix2, Vector2};
use plotters::coord::Shift;
use plotters::coord::types::RangedCoordf64;
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use crate::{FigureError, Result};

/// A drawing error, as text (plotters' errors are generic over the backend).
pub type DrawResult<T = ()> = std::result::Result<T, String>;

/// A 2-D chart with f64 axes.
pub type Chart<'a, DB> = ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// A figure: its size and how to draw it on any backend.
pub trait Figure {
    /// Width and height in pixels.
    fn size(&self) -> (u32, u32);
    /// Draws the whole figure on `root` (already filled white).
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult;
}

/// plotters' drawing-area error as text.
pub fn de<E: std::error::Error + Send + Sync>(e: DrawingAreaErrorKind<E>) -> String {
    e.to_string()
}

/// The embedded font's family (registered with plotters on first use).
pub fn family() -> &'static str {
    tact_plot::embedded_font_family()
}

/// A font of the embedded family at `size` px.
pub fn font(size: u32) -> TextStyle<'static> {
    (family(), size).into_font().color(&BLACK)
}

/// Writes `figure` as `dir/name.svg` and `dir/name.png`; returns both paths.
pub fn write_figure<F: Figure>(figure: &F, dir: &Path, name: &str) -> Result<Vec<PathBuf>> {
    family();
    let svg = dir.join(format!("{name}.svg"));
    let png = dir.join(format!("{name}.png"));
    let fail = |file: &Path, message: String| FigureError::Draw {
        file: file.display().to_string(),
        message,
    };
    {
        let root = SVGBackend::new(&svg, figure.size()).into_drawing_area();
        root.fill(&WHITE).map_err(|e| fail(&svg, de(e)))?;
        figure.draw(&root).map_err(|m| fail(&svg, m))?;
        root.present().map_err(|e| fail(&svg, de(e)))?;
    }
    {
        let root = BitMapBackend::new(&png, figure.size()).into_drawing_area();
        root.fill(&WHITE).map_err(|e| fail(&png, de(e)))?;
        figure.draw(&root).map_err(|m| fail(&png, m))?;
        root.present().map_err(|e| fail(&png, de(e)))?;
    }
    Ok(vec![svg, png])
}

/// Draws the figure title centred at the top of `root` and returns the area below it.
pub fn title<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    text: &str,
    subtitle: Option<&str>,
) -> DrawResult<DrawingArea<DB, Shift>> {
    let (w, _) = root.dim_in_pixel();
    root.draw(&Text::new(
        text.to_string(),
        (w as i32 / 2, 8),
        font(22).pos(Pos::new(HPos::Center, VPos::Top)),
    ))
    .map_err(de)?;
    let mut top = 38;
    if let Some(s) = subtitle {
        root.draw(&Text::new(
            s.to_string(),
            (w as i32 / 2, 36),
            font(14)
                .color(&RGBColor(0x44, 0x44, 0x44))
                .pos(Pos::new(HPos::Center, VPos::Top)),
        ))
        .map_err(de)?;
        top = 58;
    }
    Ok(root.split_vertically(top).1)
}

/// Colours used across the figures.
pub mod colour {
    use plotters::style::RGBColor;
    /// Demonstrations.
    pub const DEMO: RGBColor = RGBColor(0x9a, 0x9a, 0x9a);
    /// Reproductions.
    pub const REPRO: RGBColor = RGBColor(0x20, 0x20, 0x20);
    /// The undisturbed (generalised) reproduction.
    pub const NOMINAL: RGBColor = RGBColor(0x2c, 0xa0, 0x2c);
    /// Attentive user (Fig. 1's red).
    pub const ATTENTIVE: RGBColor = RGBColor(0xd6, 0x27, 0x28);
    /// Inattentive user (Fig. 1's blue).
    pub const INATTENTIVE: RGBColor = RGBColor(0x1f, 0x5f, 0xb4);
    /// The head.
    pub const HEAD: RGBColor = RGBColor(0xe0, 0x10, 0x10);
    /// Σ̂ ellipses.
    pub const SIGMA: RGBColor = RGBColor(0x70, 0x70, 0x70);
    /// K̂ ellipses.
    pub const STIFFNESS: RGBColor = RGBColor(0x2c, 0xa0, 0x2c);
    /// Series 0, 1, 2 of a comparison (mode (a), (b) strict, (b) with the barrier).
    pub const SERIES: [RGBColor; 4] = [
        RGBColor(0x1f, 0x77, 0xb4),
        RGBColor(0xff, 0x7f, 0x0e),
        RGBColor(0x2c, 0xa0, 0x2c),
        RGBColor(0x94, 0x67, 0xbd),
    ];
    /// A push force.
    pub const PUSH: RGBColor = RGBColor(0x8c, 0x56, 0x4b);
}

/// The tight range of `values` with `pad` (a fraction of the span, at least `min_span` wide).
pub fn range_of(values: impl IntoIterator<Item = f64>, pad: f64, min_span: f64) -> Range<f64> {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values {
        if v.is_finite() {
            lo = lo.min(v);
            hi = hi.max(v);
        }
    }
    if !lo.is_finite() {
        return 0.0..1.0;
    }
    let span = (hi - lo).max(min_span);
    let mid = 0.5 * (lo + hi);
    let half = 0.5 * span * (1.0 + 2.0 * pad);
    mid - half..mid + half
}

/// The union of ranges.
pub fn union(a: &Range<f64>, b: &Range<f64>) -> Range<f64> {
    a.start.min(b.start)..a.end.max(b.end)
}

/// Expands `x` or `y` so that one metre has the same length on both axes of a plot area of
/// `w` × `h` pixels.
pub fn equal_aspect(x: Range<f64>, y: Range<f64>, w: u32, h: u32) -> (Range<f64>, Range<f64>) {
    let (sx, sy) = (x.end - x.start, y.end - y.start);
    let (w, h) = (w.max(1) as f64, h.max(1) as f64);
    if sx / w > sy / h {
        let want = sx / w * h;
        let m = 0.5 * (y.start + y.end);
        (x, m - 0.5 * want..m + 0.5 * want)
    } else {
        let want = sy / h * w;
        let m = 0.5 * (x.start + x.end);
        (m - 0.5 * want..m + 0.5 * want, y)
    }
}

/// Pixel sizes of the chart furniture, so that [`plot_area`] can predict the plotting area.
pub const MARGIN: u32 = 10;
pub const X_LABEL_AREA: u32 = 46;
pub const Y_LABEL_AREA: u32 = 62;
pub const CAPTION: u32 = 17;

/// The plotting area a chart built by [`chart`] on an area of `w` × `h` pixels gets (approximately).
pub fn plot_area(w: u32, h: u32) -> (u32, u32) {
    (
        w.saturating_sub(2 * MARGIN + Y_LABEL_AREA),
        h.saturating_sub(2 * MARGIN + X_LABEL_AREA + CAPTION + 8),
    )
}

/// A chart on `area` with a caption, labelled axes (units in the labels) and a light mesh.
pub fn chart<'a, DB: DrawingBackend>(
    area: &'a DrawingArea<DB, Shift>,
    caption: &str,
    x: Range<f64>,
    y: Range<f64>,
    x_desc: &str,
    y_desc: &str,
) -> DrawResult<Chart<'a, DB>> {
    let mut c = ChartBuilder::on(area)
        .caption(caption, font(CAPTION))
        .margin(MARGIN)
        .x_label_area_size(X_LABEL_AREA)
        .y_label_area_size(Y_LABEL_AREA)
        .build_cartesian_2d(x, y)
        .map_err(de)?;
    c.configure_mesh()
        .x_labels(6)
        .y_labels(6)
        .max_light_lines(1)
        .light_line_style(RGBColor(0xee, 0xee, 0xee))
        .bold_line_style(RGBColor(0xdd, 0xdd, 0xdd))
        .x_desc(x_desc)
        .y_desc(y_desc)
        .label_style(font(12))
        .axis_desc_style(font(14))
        .x_label_formatter(&|v| tick(*v))
        .y_label_formatter(&|v| tick(*v))
        .draw()
        .map_err(de)?;
    Ok(c)
}

/// A tick label with no trailing zeros.
pub fn tick(v: f64) -> String {
    if v.abs() < 1e-12 {
        return "0".into();
    }
    let s = if v.abs() >= 100.0 {
        format!("{v:.0}")
    } else if v.abs() >= 1.0 {
        format!("{v:.2}")
    } else {
        format!("{v:.3}")
    };
    let s = if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    };
    s.replace('-', "−")
}

/// The legend of the series drawn with labels, in the given corner.
pub fn legend<'a, DB: DrawingBackend + 'a>(
    chart: &mut Chart<'a, DB>,
    position: SeriesLabelPosition,
) -> DrawResult {
    chart
        .configure_series_labels()
        .position(position)
        .background_style(WHITE.mix(0.85))
        .border_style(RGBColor(0xbb, 0xbb, 0xbb))
        .label_font(font(12))
        .margin(6)
        .draw()
        .map_err(de)
}

/// A legend entry's line sample.
pub fn legend_line(style: ShapeStyle) -> impl Fn((i32, i32)) -> PathElement<(i32, i32)> {
    move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], style)
}

/// A legend entry's dot sample.
pub fn legend_dot(colour: RGBColor) -> impl Fn((i32, i32)) -> Circle<(i32, i32), i32> {
    move |(x, y)| Circle::new((x + 9, y), 4, colour.filled())
}

/// Every `step`-th item of `points` and the last one.
pub fn thin<T: Copy>(points: &[T], step: usize) -> Vec<T> {
    let step = step.max(1);
    let mut out: Vec<T> = points.iter().step_by(step).copied().collect();
    if let Some(&last) = points.last()
        && !(points.len() - 1).is_multiple_of(step)
    {
        out.push(last);
    }
    out
}

/// A line through `points`.
pub fn line<DB: DrawingBackend>(
    chart: &mut Chart<'_, DB>,
    points: Vec<(f64, f64)>,
    style: ShapeStyle,
    label: Option<&str>,
) -> DrawResult {
    let series = chart
        .draw_series(std::iter::once(PathElement::new(points, style)))
        .map_err(de)?;
    if let Some(l) = label {
        series.label(l).legend(legend_line(style));
    }
    Ok(())
}

/// A dashed line through `points`.
pub fn dashed<DB: DrawingBackend>(
    chart: &mut Chart<'_, DB>,
    points: Vec<(f64, f64)>,
    style: ShapeStyle,
    label: Option<&str>,
) -> DrawResult {
    let series = chart
        .draw_series(std::iter::once(DashedPathElement::new(points, 6, 4, style)))
        .map_err(de)?;
    if let Some(l) = label {
        series
            .label(l)
            .legend(move |(x, y)| DashedPathElement::new(vec![(x, y), (x + 18, y)], 5, 3, style));
    }
    Ok(())
}

/// Dots of radius `r` px at `points`.
pub fn dots<DB: DrawingBackend>(
    chart: &mut Chart<'_, DB>,
    points: &[(f64, f64)],
    r: i32,
    style: ShapeStyle,
) -> DrawResult {
    chart
        .draw_series(points.iter().map(|&p| Circle::new(p, r, style)))
        .map_err(de)?;
    Ok(())
}

/// The outline of the ellipse centred at `c` whose semi-axes are `axes[k].1` along the unit vectors
/// `axes[k].0`, as `n` points (closed).
pub fn ellipse_points(c: (f64, f64), axes: [(Vector2<f64>, f64); 2], n: usize) -> Vec<(f64, f64)> {
    (0..=n)
        .map(|k| {
            let th = std::f64::consts::TAU * k as f64 / n as f64;
            let p = axes[0].0 * (axes[0].1 * th.cos()) + axes[1].0 * (axes[1].1 * th.sin());
            (c.0 + p.x, c.1 + p.y)
        })
        .collect()
}

/// The eigen-axes of a symmetric 2×2 matrix (row-major) with eigenvalues mapped by `f` to semi-axes.
pub fn axes_of(m: [f64; 4], f: impl Fn(f64) -> f64) -> [(Vector2<f64>, f64); 2] {
    let a = Matrix2::new(m[0], 0.5 * (m[1] + m[2]), 0.5 * (m[1] + m[2]), m[3]);
    let e = a.symmetric_eigen();
    let v0 = e.eigenvectors.column(0).into_owned();
    let v1 = e.eigenvectors.column(1).into_owned();
    [(v0, f(e.eigenvalues[0])), (v1, f(e.eigenvalues[1]))]
}

/// A filled, outlined ellipse.
pub fn ellipse<DB: DrawingBackend>(
    chart: &mut Chart<'_, DB>,
    c: (f64, f64),
    axes: [(Vector2<f64>, f64); 2],
    colour: RGBColor,
) -> DrawResult {
    let pts = ellipse_points(c, axes, 48);
    chart
        .draw_series(std::iter::once(Polygon::new(
            pts.clone(),
            colour.mix(0.22).filled(),
        )))
        .map_err(de)?;
    chart
        .draw_series(std::iter::once(PathElement::new(
            pts,
            colour.stroke_width(1),
        )))
        .map_err(de)?;
    Ok(())
}

/// The user's head as a red point with a black line of `length` along its gaze `g` (in the plot's two
/// coordinates).
pub fn head<DB: DrawingBackend>(
    chart: &mut Chart<'_, DB>,
    p: (f64, f64),
    g: (f64, f64),
    length: f64,
) -> DrawResult {
    let n = (g.0 * g.0 + g.1 * g.1).sqrt();
    let (ux, uy) = if n > 1e-12 {
        (g.0 / n, g.1 / n)
    } else {
        (0.0, 0.0)
    };
    chart
        .draw_series(std::iter::once(PathElement::new(
            vec![p, (p.0 + length * ux, p.1 + length * uy)],
            BLACK.stroke_width(2),
        )))
        .map_err(de)?;
    chart
        .draw_series(std::iter::once(Circle::new(p, 6, colour::HEAD.filled())))
        .map_err(de)?
        .label("user's head and gaze")
        .legend(legend_dot(colour::HEAD));
    Ok(())
}

/// A text note at a pixel offset from the top-left corner of the chart's plotting area.
pub fn note<DB: DrawingBackend>(chart: &Chart<'_, DB>, text: &str, line: i32) -> DrawResult {
    let area = chart.plotting_area().strip_coord_spec();
    area.draw(&Text::new(
        text.to_string(),
        (6, 6 + 15 * line),
        font(12).pos(Pos::new(HPos::Left, VPos::Top)),
    ))
    .map_err(de)?;
    Ok(())
}
