//! Drawing: line panels and particle plots with plotters, to PNG, with the embedded DejaVu Sans
//! font (no system fonts needed). Nothing here knows about SPH: callers hand over numbers.

use plotters::prelude::*;
use std::path::Path;

/// The font family every figure uses (registered from the `dejavu` crate by [`init_fonts`]).
const FONT: &str = "sans-serif";

/// Registers the embedded fonts with plotters; call once before drawing.
pub fn init_fonts() -> Result<(), String> {
    plotters::style::register_font(FONT, FontStyle::Normal, dejavu::sans::regular())
        .map_err(|_| "the embedded DejaVu Sans font cannot be read".to_string())?;
    plotters::style::register_font(FONT, FontStyle::Bold, dejavu::sans::bold())
        .map_err(|_| "the embedded DejaVu Sans Bold font cannot be read".to_string())
}

/// Distinct line colours (Okabe–Ito, readable by colour-blind readers), by series index.
pub fn colour(k: usize) -> RGBColor {
    const C: [RGBColor; 8] = [
        RGBColor(0, 114, 178),
        RGBColor(213, 94, 0),
        RGBColor(0, 158, 115),
        RGBColor(204, 121, 167),
        RGBColor(230, 159, 0),
        RGBColor(86, 180, 233),
        RGBColor(0, 0, 0),
        RGBColor(240, 228, 66),
    ];
    C[k % C.len()]
}

/// How a series is drawn.
#[derive(Clone, Copy, Debug)]
pub enum Mark {
    /// A line through the points (analytic solutions, time series).
    Line,
    /// Filled dots (particle values).
    Dots,
    /// A line with dots at the points (sweeps).
    LineDots,
}

/// One series of a panel.
pub struct Series {
    /// Legend entry (empty: none).
    pub label: String,
    /// Points in data units.
    pub points: Vec<(f64, f64)>,
    /// How to draw it.
    pub mark: Mark,
    /// Its colour.
    pub colour: RGBColor,
}

impl Series {
    /// A series with a label, points, mark and colour.
    pub fn new(
        label: impl Into<String>,
        points: Vec<(f64, f64)>,
        mark: Mark,
        colour: RGBColor,
    ) -> Self {
        Series {
            label: label.into(),
            points,
            mark,
            colour,
        }
    }
}

/// One x–y panel.
pub struct Panel {
    /// Panel title.
    pub title: String,
    /// x-axis label, with unit.
    pub x_label: String,
    /// y-axis label, with unit.
    pub y_label: String,
    /// The series.
    pub series: Vec<Series>,
    /// Fixed y range (default: the data's, padded).
    pub y_range: Option<(f64, f64)>,
}

impl Panel {
    /// A panel with automatic ranges.
    pub fn new(
        title: impl Into<String>,
        x_label: impl Into<String>,
        y_label: impl Into<String>,
    ) -> Self {
        Panel {
            title: title.into(),
            x_label: x_label.into(),
            y_label: y_label.into(),
            series: vec![],
            y_range: None,
        }
    }

    /// Adds a series.
    pub fn with(mut self, s: Series) -> Self {
        self.series.push(s);
        self
    }
}

/// The range of `values`, padded by 5 % on each side (a unit range around a constant).
fn padded(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    let pad = if hi > lo {
        0.05 * (hi - lo)
    } else {
        0.5 * lo.abs().max(1e-12)
    };
    (lo - pad, hi + pad)
}

fn err(e: impl std::fmt::Display) -> String {
    e.to_string()
}

type Area<'a> = DrawingArea<BitMapBackend<'a>, plotters::coord::Shift>;

/// A white PNG canvas of `size` pixels with `title` in a 40-pixel band at the top: the canvas
/// and the area below the band.
fn titled<'a>(
    path: &'a Path,
    size: (u32, u32),
    title: &str,
) -> Result<(Area<'a>, Area<'a>), String> {
    let root = BitMapBackend::new(path, size).into_drawing_area();
    root.fill(&WHITE).map_err(err)?;
    let (head, body) = root.split_vertically(40);
    head.draw_text(
        title,
        &TextStyle::from((FONT, 21).into_font()).color(&BLACK),
        (10, 10),
    )
    .map_err(err)?;
    Ok((root, body))
}

/// The height of a panel's legend box as a fraction of the plotting area: 16 px per labelled
/// series and some padding in a plotting area of about 350 px (measured on the drawn PNGs).
fn legend_height(panel: &Panel) -> f64 {
    let n = panel.series.iter().filter(|s| !s.label.is_empty()).count();
    (0.03 + 0.05 * n as f64).min(0.6)
}

/// The corner for a panel's legend that covers the fewest data points, and how many it covers.
/// The legend box is taken as 40 px plus 7 px per character of the longest label (the 13 px
/// legend font) of a plotting area `plot_px` wide, and [`legend_height`] of its height.
fn legend_corner(
    panel: &Panel,
    xr: (f64, f64),
    yr: (f64, f64),
    plot_px: u32,
) -> (SeriesLabelPosition, usize) {
    let longest = panel
        .series
        .iter()
        .map(|s| s.label.chars().count())
        .max()
        .unwrap_or(0);
    let bw = ((40 + 7 * longest) as f64 / f64::from(plot_px.max(1))).min(0.9);
    let bh = legend_height(panel);
    let covered = |right: bool, upper: bool| {
        panel
            .series
            .iter()
            .flat_map(|s| s.points.iter())
            .filter(|p| {
                let u = (p.0 - xr.0) / (xr.1 - xr.0);
                let v = (p.1 - yr.0) / (yr.1 - yr.0);
                let in_x = if right { u >= 1.0 - bw } else { u <= bw };
                let in_y = if upper { v >= 1.0 - bh } else { v <= bh };
                in_x && in_y
            })
            .count()
    };
    // In order of preference; the first with the fewest covered points wins.
    [
        (SeriesLabelPosition::UpperRight, true, true),
        (SeriesLabelPosition::UpperLeft, false, true),
        (SeriesLabelPosition::LowerRight, true, false),
        (SeriesLabelPosition::LowerLeft, false, false),
    ]
    .into_iter()
    .map(|(pos, right, upper)| (pos, covered(right, upper)))
    .min_by_key(|c| c.1)
    .unwrap_or((SeriesLabelPosition::UpperRight, 0))
}

/// Draws `panels` in a grid of `cols` columns, each `size` pixels, under a figure title.
pub fn draw_panels(
    path: &Path,
    title: &str,
    panels: &[Panel],
    cols: usize,
    size: (u32, u32),
) -> Result<(), String> {
    let rows = panels.len().div_ceil(cols);
    let (w, h) = (size.0 * cols as u32, size.1 * rows as u32 + 40);
    let (root, body) = titled(path, (w, h), title)?;
    let areas = body.split_evenly((rows, cols));
    for (panel, area) in panels.iter().zip(areas.iter()) {
        let all = || panel.series.iter().flat_map(|s| s.points.iter());
        let (x0, x1) = padded(all().map(|p| p.0));
        let (y0, mut y1) = panel.y_range.unwrap_or_else(|| padded(all().map(|p| p.1)));
        // The plotting area: the panel less the y-label area (75 px) and margins (2 × 12 px).
        let plot_px = size.0.saturating_sub(75 + 24);
        let (mut corner, covered) = legend_corner(panel, (x0, x1), (y0, y1), plot_px);
        if covered > 0 && panel.y_range.is_none() {
            // No free corner: raise the top so that the legend sits above the data.
            y1 = y0 + (y1 - y0) / (1.0 - legend_height(panel));
            corner = SeriesLabelPosition::UpperRight;
        }
        let mut chart = ChartBuilder::on(area)
            .caption(&panel.title, (FONT, 17))
            .margin(12)
            .x_label_area_size(45)
            .y_label_area_size(75)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(err)?;
        chart
            .configure_mesh()
            .x_desc(&panel.x_label)
            .y_desc(&panel.y_label)
            .label_style((FONT, 14))
            .axis_desc_style((FONT, 15))
            .x_labels(6)
            .y_labels(6)
            .x_label_formatter(&|v| short(*v))
            .y_label_formatter(&|v| short(*v))
            .light_line_style(WHITE.mix(0.0))
            .draw()
            .map_err(err)?;
        let mut legend = false;
        for s in &panel.series {
            let c = s.colour;
            let pts = s.points.clone();
            let anno = match s.mark {
                Mark::Line => chart
                    .draw_series(LineSeries::new(pts, c.stroke_width(2)))
                    .map_err(err)?,
                Mark::Dots => chart
                    .draw_series(pts.into_iter().map(|p| Circle::new(p, 3, c.filled())))
                    .map_err(err)?,
                Mark::LineDots => {
                    chart
                        .draw_series(LineSeries::new(pts.clone(), c.stroke_width(2)))
                        .map_err(err)?;
                    chart
                        .draw_series(pts.into_iter().map(|p| Circle::new(p, 4, c.filled())))
                        .map_err(err)?
                }
            };
            if !s.label.is_empty() {
                legend = true;
                let mark = s.mark;
                let anno = anno.label(&s.label);
                match mark {
                    Mark::Dots => {
                        anno.legend(move |(x, y)| Circle::new((x + 10, y), 3, c.filled()));
                    }
                    _ => {
                        anno.legend(move |(x, y)| {
                            PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2))
                        });
                    }
                }
            }
        }
        if legend {
            chart
                .configure_series_labels()
                .label_font((FONT, 13))
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK)
                .position(corner)
                .draw()
                .map_err(err)?;
        }
    }
    root.present().map_err(err)
}

/// A number for an axis label: few digits, scientific where needed.
pub fn short(v: f64) -> String {
    let a = v.abs();
    // Round-off next to zero (e.g. -1e-16) is zero on an axis.
    if a < 1e-12 {
        "0".into()
    } else if !(1e-3..1e4).contains(&a) {
        format!("{v:.1e}")
    } else {
        let s = format!("{v:.4}");
        let s = s.trim_end_matches('0').trim_end_matches('.');
        s.to_string()
    }
}

/// One particle plot: coloured particles in a fixed window, its aspect ratio kept.
pub struct Scatter {
    /// Panel title.
    pub title: String,
    /// Coloured particles `(x, y, value)` \[m, m, unit of the colour bar\].
    pub points: Vec<(f64, f64, f64)>,
    /// Grey particles (walls) `(x, y)` \[m\].
    pub grey: Vec<(f64, f64)>,
    /// Window `(x0, x1, y0, y1)` \[m\].
    pub window: (f64, f64, f64, f64),
}

/// Draws particle plots stacked vertically, `width` pixels wide, with one shared colour bar
/// of `v_range` labelled `value_label` (with unit).
pub fn draw_scatters(
    path: &Path,
    title: &str,
    plots: &[Scatter],
    value_label: &str,
    v_range: (f64, f64),
    width: u32,
) -> Result<(), String> {
    let bar_w = 150u32;
    let plot_w = width - bar_w;
    let (lm, bm, tm) = (75u32, 45u32, 35u32);
    let heights: Vec<u32> = plots
        .iter()
        .map(|s| {
            let (x0, x1, y0, y1) = s.window;
            let px_per_m = f64::from(plot_w - lm - 20) / (x1 - x0);
            ((y1 - y0) * px_per_m).round() as u32 + bm + tm
        })
        .collect();
    let total: u32 = heights.iter().sum::<u32>() + 40;
    let (root, body) = titled(path, (width, total.max(260)), title)?;
    let (plots_area, bar_area) = body.split_horizontally(plot_w);
    let (v0, v1) = v_range;
    let cmap = |v: f64| {
        let t = ((v - v0) / (v1 - v0)).clamp(0.0, 1.0);
        ViridisRGB.get_color(t as f32)
    };
    let mut rest = plots_area;
    for (s, &hgt) in plots.iter().zip(&heights) {
        let (area, below) = rest.split_vertically(hgt);
        rest = below;
        let (x0, x1, y0, y1) = s.window;
        let mut chart = ChartBuilder::on(&area)
            .caption(&s.title, (FONT, 15))
            .margin_right(20)
            .x_label_area_size(bm)
            .y_label_area_size(lm)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(err)?;
        chart
            .configure_mesh()
            .x_desc("x [m]")
            .y_desc("y [m]")
            .label_style((FONT, 13))
            .axis_desc_style((FONT, 14))
            .x_label_formatter(&|v| short(*v))
            .y_label_formatter(&|v| short(*v))
            .disable_mesh()
            .draw()
            .map_err(err)?;
        let inside = |x: f64, y: f64| x >= x0 && x <= x1 && y >= y0 && y <= y1;
        chart
            .draw_series(
                s.grey
                    .iter()
                    .filter(|p| inside(p.0, p.1))
                    .map(|&p| Circle::new(p, 2, RGBColor(170, 170, 170).filled())),
            )
            .map_err(err)?;
        chart
            .draw_series(
                s.points
                    .iter()
                    .filter(|p| inside(p.0, p.1))
                    .map(|&(x, y, v)| Circle::new((x, y), 2, cmap(v).filled())),
            )
            .map_err(err)?;
    }
    // The colour bar.
    let mut bar = ChartBuilder::on(&bar_area)
        .margin_top(40)
        .margin_bottom(60)
        .margin_right(30)
        .y_label_area_size(85)
        .build_cartesian_2d(0.0..1.0, v0..v1)
        .map_err(err)?;
    let n = 100;
    bar.draw_series((0..n).map(|k| {
        let a = v0 + (v1 - v0) * k as f64 / n as f64;
        let b = v0 + (v1 - v0) * (k + 1) as f64 / n as f64;
        Rectangle::new([(0.0, a), (1.0, b)], cmap(0.5 * (a + b)).filled())
    }))
    .map_err(err)?;
    bar.configure_mesh()
        .disable_x_axis()
        .disable_mesh()
        .y_desc(value_label)
        .label_style((FONT, 13))
        .axis_desc_style((FONT, 14))
        .y_label_formatter(&|v| short(*v))
        .draw()
        .map_err(err)?;
    root.present().map_err(err)
}
