//! Plots (plotters): every figure as a PNG for the page and an SVG beside it for papers, with
//! ticks from [`axis_ticks`](crate::report::axis_ticks), distinct strokes (colour × dash) for
//! many lines, reference lines in strokes of their own labelled at the line, small multiples
//! for figures with many lines, and two guarantees whatever the data: every series stays inside
//! its plot area, and the legend is beside the plot area, never over the data. A heat map
//! ([`HeatMap`]) is drawn with the same title, sizes and files.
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
use crate::report::axis_ticks::{self, Ticks};
use crate::report::caption::wrap;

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

mod axes;
mod draw;
mod heat_map;
mod lines;
mod panel;

use axes::{legend_rows, references, x_range, x_ticks, y_axis, Axis};
pub use draw::{draw, write_manifest};
pub use heat_map::{draw_heat_map, HeatMap};
use lines::stroke_path;
use panel::{draw_panel, PanelContext, Part};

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

#[cfg(test)]
mod tests {
    use super::*;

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
