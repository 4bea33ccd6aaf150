//! The axes of a panel: the ranges and ticks of x and y, and the rows its legend and
//! reference labels take.

use super::*;

/// An axis whose tick positions are exactly [`Ticks`]'s, linear or logarithmic.
pub(super) struct Axis {
    pub(super) lo: f64,
    pub(super) hi: f64,
    pub(super) log: bool,
    pub(super) ticks: Ticks,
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
pub(super) fn x_range(fig: &Figure) -> (f64, f64) {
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
pub(super) fn x_ticks(fig: &Figure, (lo, hi): (f64, f64)) -> Ticks {
    if fig.x_categories.is_empty() {
        return axis_ticks::linear(lo, hi, 8);
    }
    Ticks {
        major: (0..fig.x_categories.len()).map(|i| i as f64).collect(),
        minor: Vec::new(),
        labels: fig.x_categories.clone(),
        scale: None,
    }
}

/// The y range of a panel, padded, and its ticks.
pub(super) fn y_axis(panel: &Panel) -> ((f64, f64), Ticks) {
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
        ((lo, hi), axis_ticks::log(lo, hi))
    } else {
        let (lo, hi) = finite_range(values()).unwrap_or((0.0, 1.0));
        let pad = ((hi - lo) * 0.06)
            .max(hi.abs().max(lo.abs()) * 1e-6)
            .max(1e-12);
        let (lo, hi) = (lo - pad, hi + pad);
        ((lo, hi), axis_ticks::linear(lo, hi, 6))
    }
}

/// The legend rows of a panel: (label, stroke, mark).
pub(super) fn legend_rows<'p>(panel: &'p Panel) -> Vec<(&'p str, Stroke, Mark)> {
    panel
        .series
        .iter()
        .filter(|s| !s.label.is_empty())
        .map(|s| (s.label.as_str(), s.stroke, s.mark))
        .collect()
}

/// The reference lines of a panel with their strokes and labels (a line without a label takes
/// the one before's).
pub(super) fn references(panel: &Panel) -> Vec<(f64, String, Stroke)> {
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
