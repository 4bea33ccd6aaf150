//! Plots (plotters): every figure as a PNG for the page and an SVG beside it for papers, with
//! ticks from [`ticks`](crate::report::ticks), distinct strokes (colour × dash) for many lines,
//! reference lines in strokes of their own labelled at the line, small multiples for figures
//! with many lines, and two guarantees whatever the data: every series stays inside its plot
//! area, and the legend is beside the plot area, never over the data.
//!
//! Each figure is drawn in two layers with one layout: the frame (axes, grid, titles, legend)
//! and, panel by panel, the data (series, error bars, reference lines). A panel's data layer is
//! kept only inside that panel's plot area: composited pixel by pixel in the PNG, under a
//! `clipPath` in the SVG.

use std::fmt::Write as _;
use std::path::Path;
use std::sync::Once;

use plotters::coord::ranged1d::{DefaultFormatting, KeyPointHint, Ranged};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use serde::Serialize;

use crate::report::atomic::{write_atomic, write_atomic_with, WriteError};
use crate::report::caption::wrap;
use crate::report::ticks::{self, Ticks};

/// Width of every figure [px]; shown at about half that on the page, so its text reads at the
/// size of the page's own.
pub const WIDTH: u32 = 1600;
/// Height of a figure with one panel [px].
const HEIGHT: u32 = 800;
/// Height of each panel of a figure with several [px].
const PANEL_HEIGHT: u32 = 520;
/// Font size of the legend and of the reference labels [px].
const KEY_FONT: u32 = 22;
/// Height of one legend row [px].
const KEY_ROW: i32 = 30;
/// Length of a legend swatch [px].
const SWATCH: i32 = 44;

/// How a line is dashed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Dash {
    /// Continuous.
    Solid,
    /// 16 px on, 8 off.
    Dashed,
    /// 4 on, 6 off.
    Dotted,
    /// 30 on, 8 off.
    Long,
    /// 14 on, 5 off, 3 on, 5 off: reference lines only.
    DashDot,
    /// 14 on, 4 off, 3 on, 4 off, 3 on, 4 off: reference lines only.
    DashDotDot,
}

impl Dash {
    /// The on/off lengths [px] (empty: solid).
    fn pattern(self) -> &'static [f64] {
        match self {
            Dash::Solid => &[],
            Dash::Dashed => &[16.0, 8.0],
            Dash::Dotted => &[4.0, 6.0],
            Dash::Long => &[30.0, 8.0],
            Dash::DashDot => &[14.0, 5.0, 3.0, 5.0],
            Dash::DashDotDot => &[14.0, 4.0, 3.0, 4.0, 3.0, 4.0],
        }
    }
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

/// Strokes of reference lines: colours outside [`PALETTE`] and dashes no data line uses, so a
/// limit is never read as a series, nor one limit as another.
const REFERENCES: [Stroke; 4] = [
    Stroke {
        color: RGBColor(100, 40, 140),
        dash: Dash::DashDot,
        width: 2,
    },
    Stroke {
        color: RGBColor(160, 20, 60),
        dash: Dash::DashDotDot,
        width: 2,
    },
    Stroke {
        color: RGBColor(110, 70, 20),
        dash: Dash::DashDot,
        width: 3,
    },
    Stroke {
        color: RGBColor(20, 90, 90),
        dash: Dash::DashDotDot,
        width: 3,
    },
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

    /// The stroke of the `i`-th distinct reference line of a panel.
    pub fn reference(i: usize) -> Stroke {
        REFERENCES[i % REFERENCES.len()]
    }

    fn style(&self) -> ShapeStyle {
        self.color.stroke_width(self.width)
    }
}

/// How a series is marked.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mark {
    /// A line through the points (broken where a value is missing).
    Line,
    /// A dot per point, unconnected (e.g. one per run of a random sweep).
    Dots,
}

/// One series of a panel.
pub struct Series<'a> {
    /// Legend label (empty: not in the legend).
    pub label: String,
    /// x values.
    pub x: &'a [f64],
    /// y values.
    pub y: Vec<f64>,
    /// How it is drawn.
    pub stroke: Stroke,
    /// Line or dots.
    pub mark: Mark,
    /// Half-heights of error bars at each point (±), if any.
    pub spread: Option<Vec<f64>>,
}

impl<'a> Series<'a> {
    /// A line.
    pub fn line(label: impl Into<String>, x: &'a [f64], y: Vec<f64>, stroke: Stroke) -> Self {
        Series {
            label: label.into(),
            x,
            y,
            stroke,
            mark: Mark::Line,
            spread: None,
        }
    }

    /// Unconnected dots.
    pub fn dots(label: impl Into<String>, x: &'a [f64], y: Vec<f64>, stroke: Stroke) -> Self {
        Series {
            mark: Mark::Dots,
            ..Series::line(label, x, y, stroke)
        }
    }

    /// The same with error bars of half-height `spread` (± one value per point).
    pub fn with_spread(self, spread: Vec<f64>) -> Self {
        Series {
            spread: Some(spread),
            ..self
        }
    }
}

/// A horizontal reference line (a limit, a threshold), drawn on top of the data in a stroke
/// of its own and labelled at the line, beside the plot area.
pub struct HLine {
    /// Its value.
    pub value: f64,
    /// Its label (empty: the second of a pair such as ±limit, in the stroke and with the label
    /// of the one before).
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

/// One panel: a y axis and its series.
pub struct Panel<'a> {
    /// Panel title (small multiples), if any.
    pub title: Option<String>,
    /// y-axis title.
    pub y_label: String,
    /// The series, drawn in order.
    pub series: Vec<Series<'a>>,
    /// Reference lines.
    pub hlines: Vec<HLine>,
    /// Log scale on y (non-positive values are left out).
    pub log_y: bool,
}

/// A figure: a title, a shared x axis and one or more panels stacked vertically.
pub struct Figure<'a> {
    /// Title (wrapped or scaled down to fit).
    pub title: String,
    /// x-axis title.
    pub x_label: String,
    /// The panels, top to bottom.
    pub panels: Vec<Panel<'a>>,
    /// Names of the x positions 0, 1, … for a categorical x axis (empty: numeric).
    pub x_categories: Vec<String>,
}

impl<'a> Figure<'a> {
    /// A figure with these panels and a numeric x axis.
    pub fn new(title: impl Into<String>, x_label: &str, panels: Vec<Panel<'a>>) -> Self {
        Figure {
            title: title.into(),
            x_label: x_label.into(),
            panels,
            x_categories: Vec::new(),
        }
    }

    /// A figure with one panel.
    pub fn single(
        title: impl Into<String>,
        x_label: &str,
        y_label: impl Into<String>,
        series: Vec<Series<'a>>,
        hlines: Vec<HLine>,
        log_y: bool,
    ) -> Self {
        Figure::new(
            title,
            x_label,
            vec![Panel {
                title: None,
                y_label: y_label.into(),
                series,
                hlines,
                log_y,
            }],
        )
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

/// A rectangle of pixels: `[left, top, right, bottom]`, right and bottom exclusive.
pub type PixelRect = [i32; 4];

/// A reference line as drawn.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ReferenceMark {
    /// Its label.
    pub label: String,
    /// Its value.
    pub value: f64,
    /// The pixel row it is drawn on.
    pub row: i32,
    /// Its colour (RGB).
    pub color: [u8; 3],
    /// Its dash pattern.
    pub dash: Dash,
}

/// Where a panel was drawn, in pixels of the PNG.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PanelLayout {
    /// The plot area: every series pixel of the panel is inside it.
    pub plot: PixelRect,
    /// The legend and the reference labels, beside the plot area (none without labels).
    pub key: Option<PixelRect>,
    /// The reference lines drawn.
    pub references: Vec<ReferenceMark>,
}

/// What was drawn: the files, every axis's labels and the panels' layout (`figures.json`
/// lists them, and the tests check them).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FigureInfo {
    /// The PNG's file name.
    pub png: String,
    /// The SVG's file name.
    pub svg: String,
    /// The figure's title.
    pub title: String,
    /// Its size [px] (width, height).
    pub size: (u32, u32),
    /// Its axes.
    pub axes: Vec<AxisLabels>,
    /// Its panels, top first.
    pub panels: Vec<PanelLayout>,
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
        // Far outside values are held a few plot sizes away: the data layer is clipped anyway.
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

/// The x range of a figure (shared by its panels): padded when it has dots or error bars, so
/// that those at the ends are whole.
fn x_range(fig: &Figure) -> (f64, f64) {
    if !fig.x_categories.is_empty() {
        return (-0.5, fig.x_categories.len() as f64 - 0.5);
    }
    let xr = finite_range(
        fig.panels
            .iter()
            .flat_map(|p| p.series.iter().flat_map(|s| s.x.iter().copied())),
    )
    .unwrap_or((0.0, 1.0));
    let marked = fig
        .panels
        .iter()
        .flat_map(|p| &p.series)
        .any(|s| s.mark == Mark::Dots || s.spread.is_some());
    let (lo, hi) = if xr.1 > xr.0 {
        xr
    } else {
        (xr.0 - 0.5, xr.0 + 0.5)
    };
    if marked {
        let pad = (hi - lo) * 0.05;
        (lo - pad, hi + pad)
    } else {
        (lo, hi)
    }
}

/// The x ticks: the categories' names, or 1-2-5 steps.
fn x_ticks(fig: &Figure, (lo, hi): (f64, f64)) -> Ticks {
    if fig.x_categories.is_empty() {
        return ticks::linear(lo, hi, 8);
    }
    Ticks {
        major: (0..fig.x_categories.len()).map(|i| i as f64).collect(),
        minor: Vec::new(),
        labels: fig.x_categories.clone(),
        scale: None,
    }
}

/// The y range of a panel, padded, and its ticks.
fn y_axis(panel: &Panel) -> ((f64, f64), Ticks) {
    let values = || {
        panel
            .series
            .iter()
            .flat_map(|s| {
                let spread = s.spread.as_deref().unwrap_or(&[]);
                s.y.iter().enumerate().flat_map(move |(i, &y)| {
                    let d = spread
                        .get(i)
                        .copied()
                        .filter(|d| d.is_finite())
                        .unwrap_or(0.0);
                    [y - d.abs(), y + d.abs()]
                })
            })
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

/// The legend rows of a panel: (label, stroke, mark).
fn legend_rows<'p>(panel: &'p Panel) -> Vec<(&'p str, Stroke, Mark)> {
    panel
        .series
        .iter()
        .filter(|s| !s.label.is_empty())
        .map(|s| (s.label.as_str(), s.stroke, s.mark))
        .collect()
}

/// The reference lines of a panel with their strokes and labels (a line without a label takes
/// the one before's).
fn references(panel: &Panel) -> Vec<(f64, String, Stroke)> {
    let mut out: Vec<(f64, String, Stroke)> = Vec::new();
    let mut distinct = 0;
    for l in &panel.hlines {
        let (label, stroke) = match (l.label.is_empty(), out.last()) {
            (true, Some((_, label, stroke))) => (label.clone(), *stroke),
            _ => {
                distinct += 1;
                (l.label.clone(), Stroke::reference(distinct - 1))
            }
        };
        out.push((l.value, label, stroke));
    }
    out
}

/// Where a figure's parts go: computed once, the same for the frame and the data layers.
struct Layout {
    title_lines: Vec<String>,
    title_size: u32,
    key_width: i32,
    y_label_width: u32,
}

fn layout<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, fig: &Figure) -> Layout {
    let measure = |text: &str, size: u32| -> u32 {
        root.estimate_text_size(text, &TextStyle::from(("sans-serif", size).into_font()))
            .map_or(text.chars().count() as u32 * size / 2, |(w, _)| w)
    };
    let room = WIDTH - 48;
    let (title_size, title_lines) = [36, 32, 28]
        .iter()
        .find(|&&s| measure(&fig.title, s) <= room)
        .map(|&s| (s, vec![fig.title.clone()]))
        .unwrap_or_else(|| (28, wrap(&fig.title, room, |t| measure(t, 28))));
    let mut widest_key = 0u32;
    for p in &fig.panels {
        for (label, _, _) in legend_rows(p) {
            widest_key = widest_key.max(measure(label, KEY_FONT));
        }
        for (_, label, _) in references(p) {
            widest_key = widest_key.max(measure(&label, KEY_FONT));
        }
    }
    // At most a third of the width: longer labels are cut, the data keep their room.
    let key_width = if widest_key == 0 {
        0
    } else {
        (widest_key as i32 + SWATCH + 36).min(WIDTH as i32 / 3)
    };
    let widest_tick = fig
        .panels
        .iter()
        .flat_map(|p| y_axis(p).1.labels)
        .map(|l| l.chars().count())
        .max()
        .unwrap_or(1);
    Layout {
        title_lines,
        title_size,
        key_width,
        y_label_width: widest_tick as u32 * 15 + 70,
    }
}

/// Which layer [`render`] draws.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Layer {
    /// Axes, grid, titles, legend, reference labels.
    Frame,
    /// The series and reference lines of one panel.
    Data(usize),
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
    let size = (WIDTH * h * 3) as usize;
    let mut pixels = vec![255u8; size];
    let drawn = {
        let root = BitMapBackend::with_buffer(&mut pixels, (WIDTH, h)).into_drawing_area();
        let drawn = render(&root, fig, Layer::Frame).map_err(|e| fail(&png, e))?;
        root.present().map_err(|e| fail(&png, e.to_string()))?;
        drawn
    };
    let mut layer = vec![255u8; size];
    for (i, panel) in drawn.panels.iter().enumerate() {
        layer.fill(255);
        {
            let root = BitMapBackend::with_buffer(&mut layer, (WIDTH, h)).into_drawing_area();
            render(&root, fig, Layer::Data(i)).map_err(|e| fail(&png, e))?;
            root.present().map_err(|e| fail(&png, e.to_string()))?;
        }
        composite(&mut pixels, &layer, WIDTH, panel.plot);
    }
    let img = image::RgbImage::from_raw(WIDTH, h, pixels).expect("buffer is w·h·3");
    write_atomic_with(&dir.join(&png), |buf| {
        image::DynamicImage::ImageRgb8(img)
            .write_to(&mut std::io::Cursor::new(buf), image::ImageFormat::Png)
            .map_err(std::io::Error::other)
    })?;
    let mut frame = String::new();
    {
        let root = SVGBackend::with_string(&mut frame, (WIDTH, h)).into_drawing_area();
        render(&root, fig, Layer::Frame).map_err(|e| fail(&svg, e))?;
        root.present().map_err(|e| fail(&svg, e.to_string()))?;
    }
    let mut clipped = String::new();
    for (i, panel) in drawn.panels.iter().enumerate() {
        let mut text = String::new();
        {
            let root = SVGBackend::with_string(&mut text, (WIDTH, h)).into_drawing_area();
            render(&root, fig, Layer::Data(i)).map_err(|e| fail(&svg, e))?;
            root.present().map_err(|e| fail(&svg, e.to_string()))?;
        }
        let [x0, y0, x1, y1] = panel.plot;
        let _ = write!(
            clipped,
            "<clipPath id=\"plot{i}\"><rect x=\"{x0}\" y=\"{y0}\" width=\"{}\" height=\"{}\"/></clipPath><g clip-path=\"url(#plot{i})\">{}</g>\n",
            x1 - x0,
            y1 - y0,
            svg_body(&text)
        );
    }
    let svg_text = match frame.rfind("</svg>") {
        Some(end) => format!("{}{clipped}{}", &frame[..end], &frame[end..]),
        None => frame,
    };
    write_atomic(&dir.join(&svg), svg_text.as_bytes())?;
    Ok(FigureInfo {
        png,
        svg,
        title: fig.title.clone(),
        size: (WIDTH, h),
        axes: drawn.axes,
        panels: drawn.panels,
    })
}

/// The elements of an SVG document, without its `<svg>` element.
fn svg_body(text: &str) -> &str {
    let open = text
        .find("<svg")
        .and_then(|s| text[s..].find('>').map(|e| s + e + 1))
        .unwrap_or(0);
    let close = text.rfind("</svg>").unwrap_or(text.len());
    &text[open.min(close)..close]
}

/// Copies the drawn (non-white) pixels of `layer` inside `rect` onto `pixels`: the data layer
/// is white where nothing was drawn, and no series is white.
fn composite(pixels: &mut [u8], layer: &[u8], width: u32, rect: PixelRect) {
    let w = width as i32;
    let h = (pixels.len() / 3) as i32 / w;
    let [x0, y0, x1, y1] = rect;
    for y in y0.max(0)..y1.min(h) {
        for x in x0.max(0)..x1.min(w) {
            let k = ((y * w + x) * 3) as usize;
            if layer[k..k + 3] != [255, 255, 255] {
                pixels[k..k + 3].copy_from_slice(&layer[k..k + 3]);
            }
        }
    }
}

/// Writes `figures.json`: every figure's files, tick labels and layout.
pub fn write_manifest(dir: &Path, figures: &[FigureInfo]) -> Result<(), WriteError> {
    let text = serde_json::to_string_pretty(figures).expect("serializes") + "\n";
    write_atomic(&dir.join("figures.json"), text.as_bytes())
}

/// What one layer of a figure drew.
struct Drawn {
    axes: Vec<AxisLabels>,
    panels: Vec<PanelLayout>,
}

fn render<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    fig: &Figure,
    layer: Layer,
) -> Result<Drawn, String> {
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    let frame = layer == Layer::Frame;
    if frame {
        root.fill(&WHITE).map_err(err)?;
    }
    let plan = layout(root, fig);
    let line_height = plan.title_size as i32 * 5 / 4;
    let title_height = 16 + line_height * plan.title_lines.len() as i32 + 8;
    if frame {
        let style = ("sans-serif", plan.title_size)
            .into_font()
            .color(&BLACK)
            .pos(Pos::new(HPos::Center, VPos::Top));
        for (k, line) in plan.title_lines.iter().enumerate() {
            root.draw(&Text::new(
                line.clone(),
                (WIDTH as i32 / 2, 16 + line_height * k as i32),
                style.clone(),
            ))
            .map_err(err)?;
        }
    }
    let (_, body) = root.split_vertically(title_height);
    let body = body.margin(0, 0, 0, 24);
    let (charts, _) = body.split_horizontally(WIDTH as i32 - 24 - plan.key_width);
    let xr = x_range(fig);
    let x_ticks = x_ticks(fig, xr);
    let areas = charts.split_evenly((fig.panels.len().max(1), 1));
    let mut drawn = Drawn {
        axes: Vec::new(),
        panels: Vec::new(),
    };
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
        let part = match layer {
            Layer::Frame => Part::Frame,
            Layer::Data(k) if k == i => Part::Data,
            Layer::Data(_) => Part::Nothing,
        };
        let context = PanelContext {
            x_title,
            y_title: &y_title,
            bottom,
            y_label_width: plan.y_label_width,
            key_width: plan.key_width,
            part,
        };
        drawn
            .panels
            .push(draw_panel(root, area, panel, x, y, &context)?);
        if bottom {
            drawn.axes.push(AxisLabels {
                panel: i,
                axis: "x",
                title: fig.x_label.clone(),
                labels: x_ticks.labels.clone(),
            });
        }
        drawn.axes.push(AxisLabels {
            panel: i,
            axis: "y",
            title: y_title,
            labels: y_ticks.labels,
        });
    }
    Ok(drawn)
}

/// What [`draw_panel`] draws of its panel.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Part {
    Frame,
    Data,
    Nothing,
}

struct PanelContext<'t> {
    x_title: &'t str,
    y_title: &'t str,
    bottom: bool,
    y_label_width: u32,
    key_width: i32,
    part: Part,
}

/// Splits a pixel polyline where it turns back sharply (an inner angle under 60°): plotters
/// joins thick lines with miters, and at a near reversal the inner miter point lies far away,
/// a spike out of the data. Under 60° the join stays within a line width.
fn smooth_runs(points: &[(i32, i32)]) -> Vec<Vec<(i32, i32)>> {
    let mut runs: Vec<Vec<(i32, i32)>> = Vec::new();
    let mut run: Vec<(i32, i32)> = Vec::new();
    for &p in points {
        if run.last() == Some(&p) {
            continue;
        }
        if run.len() >= 2 {
            let (a, b) = (run[run.len() - 2], run[run.len() - 1]);
            let u = (f64::from(a.0 - b.0), f64::from(a.1 - b.1));
            let v = (f64::from(p.0 - b.0), f64::from(p.1 - b.1));
            let cos = (u.0 * v.0 + u.1 * v.1) / ((u.0.hypot(u.1)) * (v.0.hypot(v.1)));
            if cos > 0.5 {
                runs.push(std::mem::replace(&mut run, vec![b]));
            }
        }
        run.push(p);
    }
    if run.len() >= 2 {
        runs.push(run);
    }
    runs
}

/// The "on" pieces of `run` under a dash pattern (the whole run when solid).
fn dashes(run: &[(i32, i32)], dash: Dash) -> Vec<Vec<(i32, i32)>> {
    let pattern = dash.pattern();
    if pattern.is_empty() {
        return vec![run.to_vec()];
    }
    let mut out = Vec::new();
    let (mut k, mut left, mut on) = (0usize, pattern[0], true);
    let mut piece: Vec<(i32, i32)> = vec![run[0]];
    for w in run.windows(2) {
        let (a, b) = (
            (f64::from(w[0].0), f64::from(w[0].1)),
            (f64::from(w[1].0), f64::from(w[1].1)),
        );
        let length = (b.0 - a.0).hypot(b.1 - a.1);
        let mut at = 0.0;
        while length - at > left {
            at += left;
            let p = (
                (a.0 + (b.0 - a.0) * at / length).round() as i32,
                (a.1 + (b.1 - a.1) * at / length).round() as i32,
            );
            if on {
                piece.push(p);
                out.push(std::mem::take(&mut piece));
            } else {
                piece = vec![p];
            }
            on = !on;
            k = (k + 1) % pattern.len();
            left = pattern[k];
        }
        left -= length - at;
        if on {
            piece.push(w[1]);
        }
    }
    if on && piece.len() >= 2 {
        out.push(piece);
    }
    out
}

/// Draws `points` (pixels) as a line in `stroke`, broken into smooth runs and dashes.
fn stroke_path<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    points: &[(i32, i32)],
    stroke: Stroke,
) -> Result<(), String> {
    for run in smooth_runs(points) {
        for piece in dashes(&run, stroke.dash) {
            root.draw(&PathElement::new(piece, stroke.style()))
                .map_err(|e| e.to_string())?;
        }
    }
    Ok(())
}

fn draw_panel<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    area: &DrawingArea<DB, Shift>,
    panel: &Panel,
    x: Axis,
    y: Axis,
    c: &PanelContext,
) -> Result<PanelLayout, String> {
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    let (x_ticks, y_ticks) = (x.ticks.clone(), y.ticks.clone());
    let area = match &panel.title {
        Some(t) => {
            let (head, rest) = area.split_vertically(44);
            if c.part == Part::Frame {
                let (w, _) = head.dim_in_pixel();
                head.draw(&Text::new(
                    t.clone(),
                    (w as i32 / 2, 12),
                    ("sans-serif", 28)
                        .into_font()
                        .color(&BLACK)
                        .pos(Pos::new(HPos::Center, VPos::Top)),
                ))
                .map_err(err)?;
            }
            rest
        }
        None => area.clone(),
    };
    let mut builder = ChartBuilder::on(&area);
    builder
        .margin(20)
        .x_label_area_size(if c.bottom { 80 } else { 36 })
        .y_label_area_size(c.y_label_width);
    let mut chart = builder
        .build_cartesian_2d(x, y)
        .map_err(|e| e.to_string())?;
    if c.part == Part::Frame {
        let bottom = c.bottom;
        chart
            .configure_mesh()
            .x_desc(c.x_title)
            .y_desc(c.y_title)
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
    }
    let (px, py) = chart.plotting_area().get_pixel_range();
    let plot: PixelRect = [px.start, py.start, px.end, py.end];
    let visible = |v: f64| v.is_finite() && (!panel.log_y || v > 0.0);
    let at = |u: f64, v: f64| chart.backend_coord(&(u, v));
    if c.part == Part::Data {
        for s in &panel.series {
            match s.mark {
                Mark::Line => {
                    // A missing value breaks the line: a gap is not a straight segment.
                    let mut run: Vec<(i32, i32)> = Vec::new();
                    for (&u, &v) in s.x.iter().zip(&s.y) {
                        if u.is_finite() && visible(v) {
                            run.push(at(u, v));
                        } else {
                            stroke_path(root, &run, s.stroke)?;
                            run.clear();
                        }
                    }
                    stroke_path(root, &run, s.stroke)?;
                }
                Mark::Dots => {
                    for (&u, &v) in s.x.iter().zip(&s.y) {
                        if u.is_finite() && visible(v) {
                            root.draw(&Circle::new(at(u, v), 6, s.stroke.color.filled()))
                                .map_err(err)?;
                        }
                    }
                }
            }
            if let Some(spread) = &s.spread {
                let style = s.stroke.color.stroke_width(2);
                for ((&u, &v), &d) in s.x.iter().zip(&s.y).zip(spread) {
                    let (lo, hi) = (v - d.abs(), v + d.abs());
                    if !(u.is_finite() && visible(lo) && visible(hi)) || d == 0.0 {
                        continue;
                    }
                    let (a, b) = (at(u, lo), at(u, hi));
                    root.draw(&PathElement::new(vec![a, b], style))
                        .map_err(err)?;
                    for end in [a, b] {
                        root.draw(&PathElement::new(
                            vec![(end.0 - 8, end.1), (end.0 + 8, end.1)],
                            style,
                        ))
                        .map_err(err)?;
                    }
                }
            }
        }
    }
    // Reference lines last: on top of the data, never hidden by it.
    let mut marks = Vec::new();
    for (value, label, stroke) in references(panel) {
        if !visible(value) {
            continue;
        }
        let row = at(plot_x_lo(&chart), value).1;
        if row < plot[1] || row >= plot[3] {
            continue;
        }
        if c.part == Part::Data {
            stroke_path(root, &[(plot[0], row), (plot[2], row)], stroke)?;
        }
        let RGBColor(r, g, b) = stroke.color;
        marks.push(ReferenceMark {
            label,
            value,
            row,
            color: [r, g, b],
            dash: stroke.dash,
        });
    }
    let key = if c.key_width > 0 {
        draw_key(root, panel, plot, c, &marks)?
    } else {
        None
    };
    Ok(PanelLayout {
        plot,
        key,
        references: marks,
    })
}

fn plot_x_lo<DB: DrawingBackend>(chart: &ChartContext<DB, Cartesian2d<Axis, Axis>>) -> f64 {
    chart.x_range().start
}

/// The legend (from the plot area's top) and the reference labels (at their line's row), in
/// the column right of the plot area; legend rows skip the rows the reference labels take.
/// Returns the box they fill.
fn draw_key<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    panel: &Panel,
    plot: PixelRect,
    c: &PanelContext,
    marks: &[ReferenceMark],
) -> Result<Option<PixelRect>, String> {
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    let left = plot[2] + 16;
    let right = left + c.key_width - 20;
    let font = ("sans-serif", KEY_FONT)
        .into_font()
        .color(&BLACK)
        .pos(Pos::new(HPos::Left, VPos::Center));
    let frame = c.part == Part::Frame;
    // Reference labels first: at their row, moved apart when two would overlap.
    let mut taken: Vec<i32> = Vec::new();
    let mut rows = Vec::new();
    let mut seen: Vec<&str> = Vec::new();
    for m in marks {
        let mut row = m.row;
        while taken.iter().any(|t| (t - row).abs() < KEY_ROW) {
            row += KEY_ROW;
        }
        taken.push(row);
        // The second line of a ±pair is labelled with its value only.
        let text = if seen.contains(&m.label.as_str()) {
            crate::report::ticks::linear(m.value, m.value + 1.0, 2).label(m.value)
        } else {
            seen.push(&m.label);
            m.label.clone()
        };
        let stroke = Stroke {
            color: RGBColor(m.color[0], m.color[1], m.color[2]),
            dash: m.dash,
            width: 2,
        };
        rows.push((row, text, stroke, Mark::Line));
    }
    let mut row = plot[1] + KEY_ROW / 2 + 6;
    let legend_top = row - KEY_ROW / 2;
    let mut legend_bottom = None;
    for (label, stroke, mark) in legend_rows(panel) {
        while taken.iter().any(|t| (t - row).abs() < KEY_ROW) {
            row += KEY_ROW;
        }
        rows.push((row, label.to_string(), stroke, mark));
        legend_bottom = Some(row + KEY_ROW / 2);
        row += KEY_ROW;
    }
    if rows.is_empty() {
        return Ok(None);
    }
    if frame {
        if let Some(bottom) = legend_bottom {
            root.draw(&Rectangle::new(
                [(left - 8, legend_top), (right, bottom)],
                BLACK.mix(0.3).stroke_width(1),
            ))
            .map_err(err)?;
        }
        for (row, text, stroke, mark) in &rows {
            match mark {
                Mark::Line => {
                    stroke_path(root, &[(left, *row), (left + SWATCH - 4, *row)], *stroke)?
                }
                Mark::Dots => root
                    .draw(&Circle::new(
                        (left + SWATCH / 2, *row),
                        6,
                        stroke.color.filled(),
                    ))
                    .map_err(err)?,
            }
            let room = (right - left - SWATCH - 8).max(0) as u32;
            let text = fit(root, text, room);
            root.draw(&Text::new(text, (left + SWATCH + 4, *row), font.clone()))
                .map_err(err)?;
        }
    }
    let top = rows.iter().map(|r| r.0).min().unwrap_or(row) - KEY_ROW / 2;
    let bottom = rows.iter().map(|r| r.0).max().unwrap_or(row) + KEY_ROW / 2;
    Ok(Some([left - 8, top.min(legend_top), right + 1, bottom + 1]))
}

/// `text` cut with an ellipsis to fit `room` pixels.
fn fit<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, text: &str, room: u32) -> String {
    let font = TextStyle::from(("sans-serif", KEY_FONT).into_font());
    let width = |t: &str| root.estimate_text_size(t, &font).map_or(0, |(w, _)| w);
    if width(text) <= room {
        return text.to_string();
    }
    let mut chars: Vec<char> = text.chars().collect();
    while !chars.is_empty() {
        chars.pop();
        let t: String = chars.iter().collect::<String>() + "…";
        if width(&t) <= room {
            return t;
        }
    }
    String::new()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_reversal_splits_the_line_and_a_gentle_turn_does_not() {
        let runs = smooth_runs(&[(0, 0), (10, 0), (20, 5), (20, 100), (21, 0)]);
        assert_eq!(runs.len(), 2, "{runs:?}");
        assert_eq!(runs[0], vec![(0, 0), (10, 0), (20, 5), (20, 100)]);
        assert_eq!(runs[1], vec![(20, 100), (21, 0)]);
    }

    #[test]
    fn dashes_follow_the_pattern_along_the_path() {
        let d = dashes(&[(0, 0), (48, 0)], Dash::Dashed);
        assert_eq!(d, vec![vec![(0, 0), (16, 0)], vec![(24, 0), (40, 0)]]);
    }

    #[test]
    fn reference_strokes_differ_from_every_data_stroke() {
        for i in 0..REFERENCES.len() {
            let r = Stroke::reference(i);
            assert!(!PALETTE.contains(&r.color));
            assert!(matches!(r.dash, Dash::DashDot | Dash::DashDotDot));
            for j in 0..i {
                let s = Stroke::reference(j);
                assert!(s.color != r.color && (s.dash != r.dash || s.width != r.width));
            }
        }
    }
}
