//! Drawing one panel of a figure: its title, axes, series, reference lines and legend.

use super::*;

/// What [`draw_panel`] draws of its panel.
#[derive(Clone, Copy, PartialEq, Eq)]
pub(super) enum Part {
    Frame,
    Data,
    Nothing,
}

pub(super) struct PanelContext<'t> {
    pub(super) x_title: &'t str,
    pub(super) y_title: &'t str,
    pub(super) bottom: bool,
    pub(super) y_label_width: u32,
    pub(super) key_width: i32,
    pub(super) part: Part,
}

pub(super) fn draw_panel<DB: DrawingBackend>(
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
            draw_series(root, s, &visible, &at)?;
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

/// Draws one series of a panel: its line (broken at missing values) or dots, then its error
/// bars; `at` maps data to pixels and `visible` says which values the axis can show.
fn draw_series<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    s: &Series,
    visible: &impl Fn(f64) -> bool,
    at: &impl Fn(f64, f64) -> (i32, i32),
) -> Result<(), String> {
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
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
    Ok(())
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
            crate::report::axis_ticks::linear(m.value, m.value + 1.0, 2).label(m.value)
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
