//! A heat map: one value per cell of two categorical axes, each cell's colour read on a scale
//! beside the plot (ticks from [`axis_ticks`]) and its value written in it; drawn, as every
//! figure, as a PNG and an SVG with the figure's title, and described in `figures.json`.

use std::collections::BTreeMap;

use super::draw::{keep_canvas, white_canvas, write_png, Title};
use super::*;

/// A value per cell of two categorical axes.
pub struct HeatMap {
    /// Title (wrapped or scaled down to fit), as a figure's.
    pub title: String,
    /// x-axis title.
    pub x_label: String,
    /// Names of the columns 0, 1, …
    pub x_categories: Vec<String>,
    /// y-axis title.
    pub y_label: String,
    /// Names of the rows 0, 1, … (bottom first).
    pub y_categories: Vec<String>,
    /// What the colour shows: the colour scale's title.
    pub value_label: String,
    /// The value at each (column, row); a cell without one is left white.
    pub cells: BTreeMap<(usize, usize), f64>,
}

/// Width of the colour scale and its labels [px].
const SCALE_AREA: i32 = 230;
/// Width of the colour bar itself [px].
const BAR: i32 = 36;

/// Dark blue to yellow, monotone in lightness: `t` in [0, 1].
fn colour(t: f64) -> RGBColor {
    let t = t.clamp(0.0, 1.0);
    RGBColor(
        (40.0 + 215.0 * t) as u8,
        (30.0 + 200.0 * t) as u8,
        (110.0 - 80.0 * t) as u8,
    )
}

/// Ticks naming the categories at 0, 1, …
fn categories(names: &[String]) -> Ticks {
    Ticks {
        major: (0..names.len()).map(|i| i as f64).collect(),
        minor: Vec::new(),
        labels: names.to_vec(),
        scale: None,
    }
}

/// The colour scale's range (a single value gets a unit-wide one) and its ticks.
fn scale(map: &HeatMap) -> (f64, f64, Ticks) {
    let (lo, hi) = map
        .cells
        .values()
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(*v), b.max(*v))
        });
    let (lo, hi) = if !lo.is_finite() {
        (0.0, 1.0)
    } else if hi > lo {
        (lo, hi)
    } else {
        (lo - 0.5, hi + 0.5)
    };
    (lo, hi, axis_ticks::linear(lo, hi, 6))
}

/// Draws `map` as `dir/<stem>.png` and `dir/<stem>.svg` (atomically) and returns what it drew.
pub fn draw_heat_map(dir: &Path, stem: &str, map: &HeatMap) -> Result<FigureInfo, WriteError> {
    register_font();
    let (png, svg) = (format!("{stem}.png"), format!("{stem}.svg"));
    let fail = |file: &str, e: String| WriteError {
        path: dir.join(file),
        source: std::io::Error::other(e),
    };
    let mut pixels = white_canvas(0, (WIDTH * HEIGHT * 3) as usize);
    let (axes, panel) = {
        let root = BitMapBackend::with_buffer(&mut pixels, (WIDTH, HEIGHT)).into_drawing_area();
        let drawn = render(&root, map).map_err(|e| fail(&png, e))?;
        root.present().map_err(|e| fail(&png, e.to_string()))?;
        drawn
    };
    write_png(&dir.join(&png), WIDTH, HEIGHT, &pixels)?;
    keep_canvas(0, pixels);
    let mut text = String::new();
    {
        let root = SVGBackend::with_string(&mut text, (WIDTH, HEIGHT)).into_drawing_area();
        render(&root, map).map_err(|e| fail(&svg, e))?;
        root.present().map_err(|e| fail(&svg, e.to_string()))?;
    }
    write_atomic(&dir.join(&svg), text.as_bytes())?;
    Ok(FigureInfo {
        png,
        svg,
        title: map.title.clone(),
        size: (WIDTH, HEIGHT),
        axes,
        panels: vec![panel],
    })
}

/// A cell's value as written in it: three significant digits.
fn cell_text(v: f64) -> String {
    let digits = if v == 0.0 {
        2
    } else {
        (2 - v.abs().log10().floor() as i32).clamp(0, 6) as usize
    };
    format!("{v:.digits$}").replace('-', "−")
}

fn render<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    map: &HeatMap,
) -> Result<(Vec<AxisLabels>, PanelLayout), String> {
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    root.fill(&WHITE).map_err(err)?;
    let title = Title::new(root, &map.title);
    title.draw(root)?;
    let (_, body) = root.split_vertically(title.height());
    let body = body.margin(0, 0, 0, 24);
    let (cells_area, scale_area) = body.split_horizontally(WIDTH as i32 - 24 - SCALE_AREA);
    let (xt, yt) = (categories(&map.x_categories), categories(&map.y_categories));
    let widest = map.y_categories.iter().map(|l| l.chars().count()).max();
    let axis = |ticks: &Ticks| Axis {
        lo: -0.5,
        hi: ticks.major.len() as f64 - 0.5,
        log: false,
        ticks: ticks.clone(),
    };
    let mut chart = ChartBuilder::on(&cells_area)
        .margin(20)
        .x_label_area_size(80)
        .y_label_area_size(widest.unwrap_or(1) as u32 * 15 + 70)
        .build_cartesian_2d(axis(&xt), axis(&yt))
        .map_err(|e| e.to_string())?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc(map.x_label.as_str())
        .y_desc(map.y_label.as_str())
        .x_label_formatter(&|v| xt.label(*v))
        .y_label_formatter(&|v| yt.label(*v))
        .label_style(("sans-serif", 24))
        .axis_desc_style(("sans-serif", 26))
        .draw()
        .map_err(|e| e.to_string())?;
    let (lo, hi, ticks) = scale(map);
    let at = |v: f64| (v - lo) / (hi - lo);
    for (&(i, j), &v) in &map.cells {
        let (x, y) = (i as f64, j as f64);
        chart
            .draw_series(std::iter::once(Rectangle::new(
                [(x - 0.5, y - 0.5), (x + 0.5, y + 0.5)],
                colour(at(v)).filled(),
            )))
            .map_err(|e| e.to_string())?;
        // Dark text on the light end of the scale, light text on the dark end.
        let ink = if at(v) > 0.55 { BLACK } else { WHITE };
        chart
            .draw_series(std::iter::once(Text::new(
                cell_text(v),
                (x, y),
                ("sans-serif", 22)
                    .into_font()
                    .color(&ink)
                    .pos(Pos::new(HPos::Center, VPos::Center)),
            )))
            .map_err(|e| e.to_string())?;
    }
    let (px, py) = chart.plotting_area().get_pixel_range();
    let plot = [px.start, py.start, px.end, py.end];
    let key = draw_scale(&scale_area, map, (lo, hi, &ticks))?;
    let axes = vec![
        AxisLabels {
            panel: 0,
            axis: "x",
            title: map.x_label.clone(),
            labels: xt.labels.clone(),
        },
        AxisLabels {
            panel: 0,
            axis: "y",
            title: map.y_label.clone(),
            labels: yt.labels.clone(),
        },
        AxisLabels {
            panel: 0,
            axis: "colour",
            title: ticks.title(&map.value_label),
            labels: ticks.labels.clone(),
        },
    ];
    let panel = PanelLayout {
        plot,
        key: Some(key),
        references: Vec::new(),
    };
    Ok((axes, panel))
}

/// The colour scale in `area`: a bar from the lowest value (bottom) to the highest, its ticks
/// and the value's title on its left; returns where it was drawn.
fn draw_scale<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    map: &HeatMap,
    (lo, hi, ticks): (f64, f64, &Ticks),
) -> Result<PixelRect, String> {
    let axis = Axis {
        lo,
        hi,
        log: false,
        ticks: ticks.clone(),
    };
    let mut bar = ChartBuilder::on(area)
        .margin_top(20)
        .margin_bottom(100)
        .margin_right(20)
        .y_label_area_size(SCALE_AREA as u32 - BAR as u32 - 20)
        .build_cartesian_2d(0.0..1.0, axis)
        .map_err(|e| e.to_string())?;
    bar.configure_mesh()
        .disable_mesh()
        .disable_x_axis()
        .y_desc(ticks.title(&map.value_label))
        .y_label_formatter(&|v| ticks.label(*v))
        .label_style(("sans-serif", 22))
        .axis_desc_style(("sans-serif", 22))
        .draw()
        .map_err(|e| e.to_string())?;
    const STEPS: usize = 100;
    let step = (hi - lo) / STEPS as f64;
    bar.draw_series((0..STEPS).map(|k| {
        let v = lo + step * k as f64;
        // Each band reaches into the next: rounded to pixels, abutting bands leave white gaps.
        Rectangle::new(
            [(0.0, v), (1.0, (v + 2.0 * step).min(hi))],
            colour((k as f64 + 0.5) / STEPS as f64).filled(),
        )
    }))
    .map_err(|e| e.to_string())?;
    let (px, py) = bar.plotting_area().get_pixel_range();
    let (x0, _) = area.get_base_pixel();
    Ok([x0, py.start, px.end, py.end])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cell_values_keep_three_significant_digits() {
        assert_eq!(cell_text(1234.6), "1235");
        assert_eq!(cell_text(12.345), "12.3");
        assert_eq!(cell_text(0.012345), "0.0123");
        assert_eq!(cell_text(-1.5), "−1.50");
        assert_eq!(cell_text(0.0), "0.00");
    }

    #[test]
    fn the_scale_runs_from_dark_to_light() {
        let lightness = |c: RGBColor| u32::from(c.0) + u32::from(c.1) + u32::from(c.2);
        assert!(lightness(colour(0.0)) < lightness(colour(0.5)));
        assert!(lightness(colour(0.5)) < lightness(colour(1.0)));
    }
}
