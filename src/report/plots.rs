//! Plots (plotters): every figure as a PNG for the page and an SVG beside it for papers, with
//! ticks from [`ticks`](crate::report::ticks), distinct strokes (colour × dash) for many lines,
//! reference lines drawn on top, and small multiples for figures with many lines.

use std::path::Path;
use std::sync::Once;

use plotters::coord::ranged1d::{DefaultFormatting, KeyPointHint, Ranged};
use plotters::coord::Shift;
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use serde::Serialize;

use crate::report::atomic::{write_atomic, write_atomic_with, WriteError};
use crate::report::ticks::{self, Ticks};

/// Width of every figure [px]; shown at about half that on the page, so its text reads at the
/// size of the page's own.
pub const WIDTH: u32 = 1600;
/// Height of a figure with one panel [px].
const HEIGHT: u32 = 800;
/// Height of each panel of a figure with several [px].
const PANEL_HEIGHT: u32 = 520;

/// How a line is dashed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Dash {
    /// Continuous.
    Solid,
    /// 16 px on, 8 off.
    Dashed,
    /// 4 on, 6 off.
    Dotted,
    /// 30 on, 8 off.
    Long,
}

/// The stroke of one line.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Stroke {
    /// Colour.
    pub color: RGBColor,
    /// Dash pattern.
    pub dash: Dash,
    /// Width [px].
    pub width: u32,
}

/// Okabe & Ito's colour-blind-safe palette (yellow left out: it vanishes on white), then grey.
const PALETTE: [RGBColor; 8] = [
    RGBColor(0, 114, 178),
    RGBColor(213, 94, 0),
    RGBColor(0, 158, 115),
    RGBColor(204, 121, 167),
    RGBColor(230, 159, 0),
    RGBColor(86, 180, 233),
    RGBColor(0, 0, 0),
    RGBColor(140, 140, 140),
];

impl Stroke {
    /// The `i`-th of 32 distinct strokes: 8 colours, then the next dash pattern.
    pub fn nth(i: usize) -> Stroke {
        const DASHES: [Dash; 4] = [Dash::Solid, Dash::Dashed, Dash::Dotted, Dash::Long];
        Stroke {
            color: PALETTE[i % PALETTE.len()],
            dash: DASHES[(i / PALETTE.len()) % DASHES.len()],
            width: 3,
        }
    }

    /// A measured (solid) line in colour `i`.
    pub fn measured(i: usize) -> Stroke {
        Stroke {
            color: PALETTE[i % PALETTE.len()],
            dash: Dash::Solid,
            width: 3,
        }
    }

    /// A commanded (dashed, thinner) line in colour `i`: drawn over the measured one, both show.
    pub fn commanded(i: usize) -> Stroke {
        Stroke {
            color: PALETTE[i % PALETTE.len()],
            dash: Dash::Dashed,
            width: 2,
        }
    }

    fn style(&self) -> ShapeStyle {
        self.color.stroke_width(self.width)
    }
}

/// One line of a panel.
pub struct Series<'a> {
    /// Legend label.
    pub label: String,
    /// x values.
    pub x: &'a [f64],
    /// y values.
    pub y: Vec<f64>,
    /// How it is drawn.
    pub stroke: Stroke,
}

/// A horizontal reference line (a limit, a threshold), drawn on top of the data.
pub struct HLine {
    /// Its value.
    pub value: f64,
    /// Legend label (empty: not in the legend, e.g. the second of a ±limit pair).
    pub label: String,
}

impl HLine {
    /// A reference line at `value`.
    pub fn new(value: f64, label: impl Into<String>) -> Self {
        HLine {
            value,
            label: label.into(),
        }
    }
}

/// One panel: a y axis and its lines.
pub struct Panel<'a> {
    /// Panel title (small multiples), if any.
    pub title: Option<String>,
    /// y-axis title.
    pub y_label: String,
    /// The lines, drawn in order.
    pub series: Vec<Series<'a>>,
    /// Reference lines.
    pub hlines: Vec<HLine>,
    /// Log scale on y (non-positive values are left out).
    pub log_y: bool,
}

/// A figure: a title, a shared x axis and one or more panels stacked vertically.
pub struct Figure<'a> {
    /// Title.
    pub title: String,
    /// x-axis title.
    pub x_label: String,
    /// The panels, top to bottom.
    pub panels: Vec<Panel<'a>>,
}

impl<'a> Figure<'a> {
    /// A figure with one panel.
    pub fn single(
        title: impl Into<String>,
        x_label: &str,
        y_label: impl Into<String>,
        series: Vec<Series<'a>>,
        hlines: Vec<HLine>,
        log_y: bool,
    ) -> Self {
        Figure {
            title: title.into(),
            x_label: x_label.into(),
            panels: vec![Panel {
                title: None,
                y_label: y_label.into(),
                series,
                hlines,
                log_y,
            }],
        }
    }
}

/// The tick labels one axis of a drawn figure shows.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AxisLabels {
    /// Panel index, top first.
    pub panel: usize,
    /// `x` or `y`.
    pub axis: &'static str,
    /// The axis title as drawn.
    pub title: String,
    /// The tick labels, in axis order.
    pub labels: Vec<String>,
}

/// What was drawn: the files and every axis's labels (`figures.json` lists them, and the tests
/// check them).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FigureInfo {
    /// The PNG's file name.
    pub png: String,
    /// The SVG's file name.
    pub svg: String,
    /// The figure's title.
    pub title: String,
    /// Its axes.
    pub axes: Vec<AxisLabels>,
}

/// An axis whose tick positions are exactly [`Ticks`]'s, linear or logarithmic.
struct Axis {
    lo: f64,
    hi: f64,
    log: bool,
    ticks: Ticks,
}

impl Axis {
    fn position(&self, v: f64) -> f64 {
        if self.log {
            (v.ln() - self.lo.ln()) / (self.hi.ln() - self.lo.ln())
        } else {
            (v - self.lo) / (self.hi - self.lo)
        }
    }
}

impl Ranged for Axis {
    type ValueType = f64;
    type FormatOption = DefaultFormatting;

    fn map(&self, v: &f64, limit: (i32, i32)) -> i32 {
        let p = self.position(*v).clamp(-10.0, 10.0);
        limit.0 + (p * f64::from(limit.1 - limit.0)).round() as i32
    }

    fn key_points<H: KeyPointHint>(&self, hint: H) -> Vec<f64> {
        if hint.weight().allow_light_points() {
            self.ticks.minor.clone()
        } else {
            self.ticks.major.clone()
        }
    }

    fn range(&self) -> std::ops::Range<f64> {
        self.lo..self.hi
    }
}

static FONT: Once = Once::new();

pub(crate) fn register_font() {
    FONT.call_once(|| {
        // The font is embedded (dejavu crate): plots need no system fonts.
        let _ = plotters::style::register_font(
            "sans-serif",
            FontStyle::Normal,
            dejavu::sans::regular(),
        );
    });
}

fn finite_range(values: impl Iterator<Item = f64>) -> Option<(f64, f64)> {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
    lo.is_finite().then_some((lo, hi))
}

/// The x range of a figure (shared by its panels).
fn x_range(fig: &Figure) -> (f64, f64) {
    let xr = finite_range(
        fig.panels
            .iter()
            .flat_map(|p| p.series.iter().flat_map(|s| s.x.iter().copied())),
    )
    .unwrap_or((0.0, 1.0));
    if xr.1 > xr.0 {
        xr
    } else {
        (xr.0, xr.0 + 1.0)
    }
}

/// The y range of a panel, padded, and its ticks.
fn y_axis(panel: &Panel) -> ((f64, f64), Ticks) {
    let values = || {
        panel
            .series
            .iter()
            .flat_map(|s| s.y.iter().copied())
            .chain(panel.hlines.iter().map(|l| l.value))
    };
    if panel.log_y {
        let positive = finite_range(values().filter(|v| *v > 0.0)).unwrap_or((1e-3, 1.0));
        // Half a decade of room either way.
        let (lo, hi) = (positive.0 / 3.0, positive.1 * 3.0);
        let hi = if hi > lo * 10.0 { hi } else { lo * 10.0 };
        ((lo, hi), ticks::log(lo, hi))
    } else {
        let (lo, hi) = finite_range(values()).unwrap_or((0.0, 1.0));
        let pad = ((hi - lo) * 0.06)
            .max(hi.abs().max(lo.abs()) * 1e-6)
            .max(1e-12);
        let (lo, hi) = (lo - pad, hi + pad);
        ((lo, hi), ticks::linear(lo, hi, 6))
    }
}

/// Draws `fig` as `dir/<stem>.png` and `dir/<stem>.svg` (atomically) and returns what it drew.
pub fn draw(dir: &Path, stem: &str, fig: &Figure) -> Result<FigureInfo, WriteError> {
    register_font();
    let n = fig.panels.len().max(1) as u32;
    let h = if n == 1 {
        HEIGHT
    } else {
        PANEL_HEIGHT * n + 140
    };
    let (png, svg) = (format!("{stem}.png"), format!("{stem}.svg"));
    let fail = |file: &str, e: String| WriteError {
        path: dir.join(file),
        source: std::io::Error::other(e),
    };
    let mut pixels = vec![255u8; (WIDTH * h * 3) as usize];
    let axes = {
        let root = BitMapBackend::with_buffer(&mut pixels, (WIDTH, h)).into_drawing_area();
        let axes = render(&root, fig).map_err(|e| fail(&png, e))?;
        root.present().map_err(|e| fail(&png, e.to_string()))?;
        axes
    };
    let img = image::RgbImage::from_raw(WIDTH, h, pixels).expect("buffer is w·h·3");
    write_atomic_with(&dir.join(&png), |buf| {
        image::DynamicImage::ImageRgb8(img)
            .write_to(&mut std::io::Cursor::new(buf), image::ImageFormat::Png)
            .map_err(std::io::Error::other)
    })?;
    let mut text = String::new();
    {
        let root = SVGBackend::with_string(&mut text, (WIDTH, h)).into_drawing_area();
        render(&root, fig).map_err(|e| fail(&svg, e))?;
        root.present().map_err(|e| fail(&svg, e.to_string()))?;
    }
    write_atomic(&dir.join(&svg), text.as_bytes())?;
    Ok(FigureInfo {
        png,
        svg,
        title: fig.title.clone(),
        axes,
    })
}

/// Writes `figures.json`: every figure's files and tick labels.
pub fn write_manifest(dir: &Path, figures: &[FigureInfo]) -> Result<(), WriteError> {
    let text = serde_json::to_string_pretty(figures).expect("serializes") + "\n";
    write_atomic(&dir.join("figures.json"), text.as_bytes())
}

fn render<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    fig: &Figure,
) -> Result<Vec<AxisLabels>, String> {
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    root.fill(&WHITE).map_err(err)?;
    let body = root
        .margin(16, 0, 0, 24)
        .titled(&fig.title, ("sans-serif", 36))
        .map_err(err)?;
    let xr = x_range(fig);
    let x_ticks = ticks::linear(xr.0, xr.1, 8);
    let areas = body.split_evenly((fig.panels.len().max(1), 1));
    let mut axes = Vec::new();
    let last = fig.panels.len().saturating_sub(1);
    for (i, (panel, area)) in fig.panels.iter().zip(&areas).enumerate() {
        let (yr, y_ticks) = y_axis(panel);
        let bottom = i == last;
        let y_title = y_ticks.title(&panel.y_label);
        let x = Axis {
            lo: xr.0,
            hi: xr.1,
            log: false,
            ticks: x_ticks.clone(),
        };
        let y = Axis {
            lo: yr.0,
            hi: yr.1,
            log: panel.log_y,
            ticks: y_ticks.clone(),
        };
        let x_title = if bottom { fig.x_label.as_str() } else { "" };
        draw_panel(area, panel, x, y, x_title, &y_title, bottom)?;
        if bottom {
            axes.push(AxisLabels {
                panel: i,
                axis: "x",
                title: fig.x_label.clone(),
                labels: x_ticks.labels.clone(),
            });
        }
        axes.push(AxisLabels {
            panel: i,
            axis: "y",
            title: y_title,
            labels: y_ticks.labels,
        });
    }
    Ok(axes)
}

/// A path of `points` in `stroke`, dashed as it says.
fn path<DB: DrawingBackend>(
    chart: &mut ChartContext<DB, Cartesian2d<Axis, Axis>>,
    points: Vec<(f64, f64)>,
    stroke: Stroke,
    label: &str,
) -> Result<(), String> {
    let style = stroke.style();
    let (on, off) = match stroke.dash {
        Dash::Solid => (0, 0),
        Dash::Dashed => (16, 8),
        Dash::Dotted => (4, 6),
        Dash::Long => (30, 8),
    };
    let drawn = if on == 0 {
        chart.draw_series(LineSeries::new(points, style))
    } else {
        chart.draw_series(DashedLineSeries::new(points, on, off, style))
    }
    .map_err(|e| e.to_string())?;
    if !label.is_empty() {
        drawn.label(label).legend(move |(x, y)| {
            let (on, off) = if on == 0 {
                (40, 0)
            } else {
                (on.min(12), off.min(6))
            };
            DashedPathElement::new(vec![(x, y), (x + 40, y)], on, off.max(1), style)
        });
    }
    Ok(())
}

/// The corner of the panel with the fewest data points, for the legend (upper right first).
fn quietest_corner<DB: DrawingBackend>(
    panel: &Panel,
    chart: &ChartContext<DB, Cartesian2d<Axis, Axis>>,
) -> SeriesLabelPosition {
    let (x, y) = (
        &chart.as_coord_spec().x_spec(),
        &chart.as_coord_spec().y_spec(),
    );
    let mut counts = [0usize; 4];
    for s in &panel.series {
        for (&u, &v) in s.x.iter().zip(&s.y) {
            if !(u.is_finite() && v.is_finite()) || (panel.log_y && v <= 0.0) {
                continue;
            }
            let (px, py) = (x.position(u), y.position(v));
            let (right, left, top, low) = (px > 0.6, px < 0.4, py > 0.65, py < 0.35);
            counts[0] += usize::from(right && top);
            counts[1] += usize::from(left && top);
            counts[2] += usize::from(right && low);
            counts[3] += usize::from(left && low);
        }
    }
    let best = (0..4).min_by_key(|&i| counts[i]).unwrap_or(0);
    [
        SeriesLabelPosition::UpperRight,
        SeriesLabelPosition::UpperLeft,
        SeriesLabelPosition::LowerRight,
        SeriesLabelPosition::LowerLeft,
    ][best]
        .clone()
}

fn draw_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    panel: &Panel,
    x: Axis,
    y: Axis,
    x_title: &str,
    y_title: &str,
    bottom: bool,
) -> Result<(), String> {
    let (x_ticks, y_ticks) = (x.ticks.clone(), y.ticks.clone());
    let widest = y_ticks
        .labels
        .iter()
        .map(|l| l.chars().count())
        .max()
        .unwrap_or(1);
    let mut builder = ChartBuilder::on(area);
    if let Some(t) = &panel.title {
        builder.caption(t, ("sans-serif", 28));
    }
    builder
        .margin(20)
        .x_label_area_size(if bottom { 80 } else { 36 })
        .y_label_area_size(widest as u32 * 15 + 70);
    let mut chart = builder
        .build_cartesian_2d(x, y)
        .map_err(|e| e.to_string())?;
    chart
        .configure_mesh()
        .x_desc(x_title)
        .y_desc(y_title)
        .x_label_formatter(&|v| {
            if bottom {
                x_ticks.label(*v)
            } else {
                String::new()
            }
        })
        .y_label_formatter(&|v| y_ticks.label(*v))
        .label_style(("sans-serif", 24))
        .axis_desc_style(("sans-serif", 26))
        .bold_line_style(BLACK.mix(0.18))
        .light_line_style(BLACK.mix(0.06))
        .draw()
        .map_err(|e| e.to_string())?;
    let (xr, yr) = (chart.x_range(), chart.y_range());
    let corner = quietest_corner(panel, &chart);
    for s in &panel.series {
        let points: Vec<(f64, f64)> =
            s.x.iter()
                .zip(&s.y)
                .filter(|(x, y)| x.is_finite() && y.is_finite() && (!panel.log_y || **y > 0.0))
                .map(|(x, y)| (*x, *y))
                .collect();
        path(&mut chart, points, s.stroke, &s.label)?;
    }
    // Reference lines last: on top of the data, never hidden by it.
    let reference = Stroke {
        color: RGBColor(0, 0, 0),
        dash: Dash::Dashed,
        width: 2,
    };
    for l in &panel.hlines {
        if l.value.is_finite() && (!panel.log_y || l.value > 0.0) && l.value >= yr.start.min(yr.end)
        {
            path(
                &mut chart,
                vec![(xr.start, l.value), (xr.end, l.value)],
                reference,
                &l.label,
            )?;
        }
    }
    if panel.series.iter().any(|s| !s.label.is_empty())
        || panel.hlines.iter().any(|l| !l.label.is_empty())
    {
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK.mix(0.3))
            .label_font(("sans-serif", 22))
            .legend_area_size(50)
            .position(corner)
            .draw()
            .map_err(|e| e.to_string())?;
    }
    Ok(())
}
