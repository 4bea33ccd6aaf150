//! The merged results of a sweep: `sweep.csv` and `sweep.json` (one row per run: its index,
//! name, status, swept values and every summary figure — a tidy table pandas reads as it is),
//! and `sweep.html` with plots of the main figures against each swept axis (mean and standard
//! deviation across seeds as error bars; a heat map where two axes are swept). Built from the
//! run directories alone, so the files are the same whatever engine, worker count or order
//! made them.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;

use plotters::prelude::*;
use serde_json::Value;

use crate::report::atomic::{write_atomic, write_atomic_with, WriteError};
use crate::sweep::engine::{run_state, Plan, RunState, SweepError};

/// The summary figures of a row: column name and where it is in `summary.json`.
pub const FIGURES: &[(&str, &str)] = &[
    ("initial_visual_error_px", "/initial_visual_error_px"),
    ("final_visual_error_px", "/final_visual_error_px"),
    ("converged_at_s", "/converged_at_s"),
    (
        "final_base_yaw_commanded_deg",
        "/final_base_yaw_commanded_deg",
    ),
    (
        "final_base_yaw_measured_deg",
        "/final_base_yaw_measured_deg",
    ),
    ("max_base_yaw_error_deg", "/max_base_yaw_error_deg"),
    (
        "max_base_orientation_error_deg",
        "/max_base_orientation_error_deg",
    ),
    (
        "final_camera_yaw_measured_deg",
        "/final_camera_yaw_measured_deg",
    ),
    (
        "camera_goal_position_mm",
        "/final_camera_goal_error/position_mm",
    ),
    (
        "camera_goal_orientation_deg",
        "/final_camera_goal_error/orientation_deg",
    ),
    ("com_drift_mm", "/com_drift_mm"),
    ("commanded_com_drift_mm", "/commanded_com_drift_mm"),
    ("max_linear_momentum", "/max_linear_momentum"),
    ("max_angular_momentum", "/max_angular_momentum"),
    ("max_commanded_momentum", "/max_commanded_momentum"),
    ("max_torso_yaw_ratio", "/max_torso_yaw_ratio"),
    ("max_torso_yaw_rad", "/max_torso_yaw_rad"),
    ("max_joint_limit_excess_rad", "/max_joint_limit_excess_rad"),
    ("self_contact_ticks", "/self_collisions/ticks"),
    ("max_penetration_mm", "/self_collisions/max_penetration_mm"),
    ("min_self_distance_mm", "/min_self_distance_mm/measured"),
    (
        "commanded_min_self_distance_mm",
        "/min_self_distance_mm/commanded",
    ),
    ("control_ticks", "/control_ticks"),
    ("qp_failures", "/qp_failures"),
    ("features_lost_ticks", "/features_lost_ticks"),
    ("camera_frames_dropped", "/camera_frames_dropped"),
    ("feet_drift_mm", "/feet_drift_mm"),
    ("sim_time_s", "/sim_time_s"),
];

/// The figures plotted against each axis.
const PLOTTED: &[(&str, &str)] = &[
    ("final_visual_error_px", "final visual error [px]"),
    ("converged_at_s", "time to converge (< 2 px) [s]"),
    (
        "max_base_yaw_error_deg",
        "max |commanded − measured| base yaw [deg]",
    ),
    ("self_contact_ticks", "self-contact ticks"),
    ("max_torso_yaw_ratio", "max |torso yaw| / limit"),
];

/// A merged row.
#[derive(Debug, Clone)]
struct Row {
    cells: Vec<(String, Value)>,
}

impl Row {
    fn get(&self, key: &str) -> Option<&Value> {
        self.cells.iter().find(|(k, _)| k == key).map(|(_, v)| v)
    }
}

fn number(v: &Value) -> Option<f64> {
    v.as_f64().or_else(|| v.as_u64().map(|n| n as f64))
}

/// The rows of the sweep in `dir`, in index order.
fn rows(dir: &Path, plan: &Plan) -> Vec<Row> {
    plan.runs
        .iter()
        .map(|e| {
            let mut cells = vec![
                ("index".to_string(), Value::from(e.index)),
                ("run".to_string(), Value::from(e.name.clone())),
            ];
            let state = run_state(dir, e);
            let status = state.word();
            let (summary, why) = match state {
                RunState::Done(s) => (Some(s), None),
                RunState::FailedComplete(s, why) => (Some(s), Some(why)),
                RunState::Failed(why) => (None, Some(why)),
                RunState::Missing => (None, None),
            };
            let complete = summary.is_some();
            let summary: Option<Value> =
                summary.map(|s| serde_json::to_value(&*s).expect("a summary serializes"));
            cells.push(("status".into(), Value::from(status)));
            for a in &plan.axes {
                cells.push((a.clone(), e.params.get(a).cloned().unwrap_or(Value::Null)));
            }
            let summary = summary.unwrap_or(Value::Null);
            for (column, pointer) in FIGURES {
                let v = summary.pointer(pointer).cloned().unwrap_or(
                    if complete && *column == "camera_frames_dropped" {
                        Value::from(0)
                    } else {
                        Value::Null
                    },
                );
                cells.push((column.to_string(), v));
            }
            cells.push(("error".into(), why.map(Value::from).unwrap_or(Value::Null)));
            Row { cells }
        })
        .collect()
}

fn csv_field(v: &Value) -> String {
    match v {
        Value::Null => String::new(),
        Value::String(s) => s.clone(),
        other => other.to_string(),
    }
}

/// Writes `sweep.csv`, `sweep.json` and `sweep.html` (with its plots) into `dir`.
pub fn merge(dir: &Path) -> Result<crate::sweep::engine::Status, SweepError> {
    let plan = Plan::read(dir)?;
    let rows = rows(dir, &plan);
    let header: Vec<&str> = rows
        .first()
        .map(|r| r.cells.iter().map(|(k, _)| k.as_str()).collect())
        .unwrap_or_default();
    write_atomic_with(&dir.join("sweep.csv"), |buf| {
        let mut w = csv::Writer::from_writer(buf);
        w.write_record(&header).map_err(std::io::Error::other)?;
        for r in &rows {
            w.write_record(r.cells.iter().map(|(_, v)| csv_field(v)))
                .map_err(std::io::Error::other)?;
        }
        w.flush()
    })?;
    // Hand-written so the keys keep the table's column order.
    let mut json = String::from("[\n");
    for (i, r) in rows.iter().enumerate() {
        json.push_str("  {");
        for (j, (k, v)) in r.cells.iter().enumerate() {
            let _ = write!(
                json,
                "{}{}: {}",
                if j > 0 { ", " } else { "" },
                Value::from(k.clone()),
                v
            );
        }
        json.push_str(if i + 1 < rows.len() { "},\n" } else { "}\n" });
    }
    json.push_str("]\n");
    write_atomic(&dir.join("sweep.json"), json.as_bytes())?;
    let figures = plots(dir, &plan, &rows)?;
    write_atomic(
        &dir.join("sweep.html"),
        page(&plan, &rows, &header, &figures).as_bytes(),
    )?;
    crate::sweep::engine::status(dir)
}

/// An axis's values in order of first appearance, as labels and as positions on a plot.
fn levels(rows: &[Row], key: &str) -> Vec<Value> {
    let mut out: Vec<Value> = Vec::new();
    for r in rows {
        if let Some(v) = r.get(key) {
            if !out.contains(v) {
                out.push(v.clone());
            }
        }
    }
    out
}

fn label(v: &Value) -> String {
    match v {
        Value::String(s) => s.clone(),
        other => other.to_string(),
    }
}

/// Mean and standard deviation (0 for one value) of the finite numbers.
fn mean_sd(values: &[f64]) -> Option<(f64, f64)> {
    let v: Vec<f64> = values.iter().copied().filter(|x| x.is_finite()).collect();
    if v.is_empty() {
        return None;
    }
    let m = v.iter().sum::<f64>() / v.len() as f64;
    let sd = if v.len() > 1 {
        (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (v.len() - 1) as f64).sqrt()
    } else {
        0.0
    };
    Some((m, sd))
}

const WIDTH: u32 = 1200;
const HEIGHT: u32 = 700;

fn fail(path: &Path, e: impl ToString) -> WriteError {
    WriteError {
        path: path.to_path_buf(),
        source: std::io::Error::other(e.to_string()),
    }
}

/// Draws the same picture (`png` and `svg`, one generic function) into `dir/<stem>.png` and `.svg`.
fn both(
    dir: &Path,
    stem: &str,
    png_draw: impl Fn(&DrawingArea<BitMapBackend, plotters::coord::Shift>) -> Result<(), String>,
    svg_draw: impl Fn(&DrawingArea<SVGBackend, plotters::coord::Shift>) -> Result<(), String>,
) -> Result<String, WriteError> {
    crate::report::plots::register_font();
    let png = dir.join(format!("{stem}.png"));
    let mut pixels = vec![255u8; (WIDTH * HEIGHT * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut pixels, (WIDTH, HEIGHT)).into_drawing_area();
        png_draw(&root).map_err(|e| fail(&png, e))?;
        root.present().map_err(|e| fail(&png, e))?;
    }
    let img = image::RgbImage::from_raw(WIDTH, HEIGHT, pixels).expect("w·h·3");
    write_atomic_with(&png, |buf| {
        image::DynamicImage::ImageRgb8(img)
            .write_to(&mut std::io::Cursor::new(buf), image::ImageFormat::Png)
            .map_err(std::io::Error::other)
    })?;
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (WIDTH, HEIGHT)).into_drawing_area();
        svg_draw(&root).map_err(|e| fail(&png, e))?;
        root.present().map_err(|e| fail(&png, e))?;
    }
    write_atomic(&dir.join(format!("{stem}.svg")), svg.as_bytes())?;
    Ok(format!("{stem}.png"))
}

type Series = (String, Vec<(f64, f64, f64)>);

/// Mean ± sd of `figure` at each level of `x`, one series per level of `by` (or one).
fn against(
    rows: &[Row],
    x: &str,
    xs: &[Value],
    by: Option<(&str, &[Value])>,
    figure: &str,
) -> Vec<Series> {
    let groups: Vec<(String, Option<&Value>)> = match by {
        Some((key, values)) => values
            .iter()
            .map(|v| (format!("{key} = {}", label(v)), Some(v)))
            .collect(),
        None => vec![(String::new(), None)],
    };
    groups
        .into_iter()
        .map(|(name, g)| {
            let points = xs
                .iter()
                .enumerate()
                .filter_map(|(i, xv)| {
                    let values: Vec<f64> = rows
                        .iter()
                        .filter(|r| r.get(x) == Some(xv))
                        .filter(|r| match (by, g) {
                            (Some((key, _)), Some(gv)) => r.get(key) == Some(gv),
                            _ => true,
                        })
                        .filter_map(|r| r.get(figure).and_then(number))
                        .collect();
                    let pos = number(xv).unwrap_or(i as f64);
                    mean_sd(&values).map(|(m, sd)| (pos, m, sd))
                })
                .collect();
            (name, points)
        })
        .collect()
}

fn draw_errorbars<DB: DrawingBackend>(
    root: &DrawingArea<DB, plotters::coord::Shift>,
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[Series],
    categories: Option<&[String]>,
) -> Result<(), String> {
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let pts: Vec<&(f64, f64, f64)> = series.iter().flat_map(|(_, p)| p).collect();
    let (x0, x1) = pts
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
            (a.min(p.0), b.max(p.0))
        });
    let (y0, y1) = pts
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
            (a.min(p.1 - p.2), b.max(p.1 + p.2))
        });
    if !x0.is_finite() {
        return Ok(());
    }
    let xpad = ((x1 - x0) * 0.08).max(0.5 * (x1 - x0).max(1e-9)).max(1e-9);
    let xpad = if x1 > x0 {
        (x1 - x0) * 0.08
    } else {
        xpad.max(0.5)
    };
    let ypad = if y1 > y0 {
        (y1 - y0) * 0.1
    } else {
        y0.abs().max(1.0) * 0.1
    };
    let mut chart = ChartBuilder::on(root)
        .caption(title, ("sans-serif", 26))
        .margin(20)
        .x_label_area_size(60)
        .y_label_area_size(90)
        .build_cartesian_2d((x0 - xpad)..(x1 + xpad), (y0 - ypad)..(y1 + ypad))
        .map_err(|e| e.to_string())?;
    let cats = categories.map(|c| c.to_vec());
    let fmt = move |v: &f64| match &cats {
        Some(c) => {
            let i = v.round();
            if (v - i).abs() < 1e-6 && i >= 0.0 && (i as usize) < c.len() {
                c[i as usize].clone()
            } else {
                String::new()
            }
        }
        None => format!("{}", (v * 1e6).round() / 1e6),
    };
    chart
        .configure_mesh()
        .x_desc(x_label)
        .y_desc(y_label)
        .x_label_formatter(&fmt)
        .label_style(("sans-serif", 18))
        .axis_desc_style(("sans-serif", 20))
        .draw()
        .map_err(|e| e.to_string())?;
    for (i, (name, points)) in series.iter().enumerate() {
        let colour = Palette99::pick(i).to_rgba().stroke_width(3);
        chart
            .draw_series(LineSeries::new(points.iter().map(|p| (p.0, p.1)), colour))
            .map_err(|e| e.to_string())?
            .label(name.clone())
            .legend(move |(x, y)| {
                PathElement::new(
                    vec![(x, y), (x + 20, y)],
                    Palette99::pick(i).stroke_width(3),
                )
            });
        chart
            .draw_series(points.iter().map(|p| {
                ErrorBar::new_vertical(
                    p.0,
                    p.1 - p.2,
                    p.1,
                    p.1 + p.2,
                    Palette99::pick(i).stroke_width(2),
                    10,
                )
            }))
            .map_err(|e| e.to_string())?;
    }
    if series.len() > 1 {
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .label_font(("sans-serif", 18))
            .draw()
            .map_err(|e| e.to_string())?;
    }
    Ok(())
}

fn draw_heatmap<DB: DrawingBackend>(
    root: &DrawingArea<DB, plotters::coord::Shift>,
    title: &str,
    (xk, xs): (&str, &[String]),
    (yk, ys): (&str, &[String]),
    cells: &BTreeMap<(usize, usize), f64>,
) -> Result<(), String> {
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let (lo, hi) = cells
        .values()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(*v), b.max(*v))
        });
    let mut chart = ChartBuilder::on(root)
        .caption(
            format!("{title} (mean over seeds; {lo:.3} dark … {hi:.3} light)"),
            ("sans-serif", 24),
        )
        .margin(20)
        .x_label_area_size(60)
        .y_label_area_size(140)
        .build_cartesian_2d(0..xs.len(), 0..ys.len())
        .map_err(|e| e.to_string())?;
    let (xl, yl) = (xs.to_vec(), ys.to_vec());
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc(xk)
        .y_desc(yk)
        .x_labels(xs.len() + 1)
        .y_labels(ys.len() + 1)
        .x_label_formatter(&|i: &usize| xl.get(*i).cloned().unwrap_or_default())
        .y_label_formatter(&|i: &usize| yl.get(*i).cloned().unwrap_or_default())
        .label_style(("sans-serif", 18))
        .axis_desc_style(("sans-serif", 20))
        .draw()
        .map_err(|e| e.to_string())?;
    let span = if hi > lo { hi - lo } else { 1.0 };
    chart
        .draw_series(cells.iter().map(|(&(i, j), &v)| {
            // Dark blue to yellow, monotone in lightness.
            let t = ((v - lo) / span).clamp(0.0, 1.0);
            let c = RGBColor(
                (40.0 + 215.0 * t) as u8,
                (30.0 + 200.0 * t) as u8,
                (110.0 - 80.0 * t) as u8,
            );
            Rectangle::new([(i, j), (i + 1, j + 1)], c.filled())
        }))
        .map_err(|e| e.to_string())?;
    Ok(())
}

/// The plots of the sweep; their file names.
fn plots(dir: &Path, plan: &Plan, rows: &[Row]) -> Result<Vec<(String, String)>, WriteError> {
    let axes: Vec<&String> = plan.axes.iter().filter(|a| *a != "seed").collect();
    let done: Vec<Row> = rows
        .iter()
        .filter(|r| r.get("status") == Some(&Value::from("done")))
        .cloned()
        .collect();
    let mut out = Vec::new();
    if done.is_empty() {
        return Ok(out);
    }
    for (fi, (figure, what)) in PLOTTED.iter().enumerate() {
        for (ai, axis) in axes.iter().enumerate() {
            let xs = levels(&done, axis);
            let categorical = xs.iter().any(|v| number(v).is_none());
            let cats: Vec<String> = xs.iter().map(label).collect();
            let other = axes
                .iter()
                .find(|a| *a != axis)
                .map(|k| (k.as_str(), levels(&done, k)));
            let series = against(
                &done,
                axis,
                &xs,
                other.as_ref().map(|(k, v)| (*k, v.as_slice())),
                figure,
            );
            let title = format!("{what} against {axis}");
            let stem = format!("sweep_{fi}_{ai}");
            let c = categorical.then_some(cats.as_slice());
            let file = both(
                dir,
                &stem,
                |root| draw_errorbars(root, &title, axis, what, &series, c),
                |root| draw_errorbars(root, &title, axis, what, &series, c),
            )?;
            out.push((
                file,
                format!("{title}: mean ± standard deviation across seeds"),
            ));
        }
        if axes.len() == 2 {
            let (xk, yk) = (axes[0].as_str(), axes[1].as_str());
            let (xs, ys) = (levels(&done, xk), levels(&done, yk));
            let mut cells = BTreeMap::new();
            for (i, xv) in xs.iter().enumerate() {
                for (j, yv) in ys.iter().enumerate() {
                    let values: Vec<f64> = done
                        .iter()
                        .filter(|r| r.get(xk) == Some(xv) && r.get(yk) == Some(yv))
                        .filter_map(|r| r.get(figure).and_then(number))
                        .collect();
                    if let Some((m, _)) = mean_sd(&values) {
                        cells.insert((i, j), m);
                    }
                }
            }
            if !cells.is_empty() {
                let (xl, yl): (Vec<String>, Vec<String>) = (
                    xs.iter().map(label).collect(),
                    ys.iter().map(label).collect(),
                );
                let title = format!("{what}");
                let stem = format!("sweep_{fi}_heat");
                let file = both(
                    dir,
                    &stem,
                    |root| draw_heatmap(root, &title, (xk, &xl), (yk, &yl), &cells),
                    |root| draw_heatmap(root, &title, (xk, &xl), (yk, &yl), &cells),
                )?;
                out.push((file, format!("{what} over {xk} × {yk}")));
            }
        }
    }
    Ok(out)
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

fn page(plan: &Plan, rows: &[Row], header: &[&str], figures: &[(String, String)]) -> String {
    let done = rows
        .iter()
        .filter(|r| r.get("status") == Some(&Value::from("done")))
        .count();
    let mut h = String::from(
        "<!doctype html><html><head><meta charset=\"utf-8\"><title>floatsim sweep</title><style>body{font-family:sans-serif;margin:2em;color:#222}\
         table{border-collapse:collapse;font-size:85%}td,th{border:1px solid #ccc;padding:2px 6px}th{background:#f3f3f3}\
         figure{margin:1em 0}figure img{width:1000px;max-width:100%;border:1px solid #ddd}</style></head><body>\n",
    );
    let _ = writeln!(
        h,
        "<h1>floatsim sweep</h1><p>{} runs over {}: {done} done. Every row in sweep.csv and sweep.json; each run's files in runs/.</p>",
        plan.runs.len(),
        escape(&plan.axes.join(", "))
    );
    for (file, caption) in figures {
        let svg = file.replace(".png", ".svg");
        let _ = writeln!(
            h,
            "<figure><a href=\"{file}\"><img src=\"{file}\" alt=\"{c}\"></a><figcaption>{c} · <a href=\"{svg}\">SVG</a></figcaption></figure>",
            c = escape(caption)
        );
    }
    h.push_str("<h2>Runs</h2><table id=\"runs\"><tr>");
    for k in header {
        let _ = write!(h, "<th>{}</th>", escape(k));
    }
    h.push_str("</tr>\n");
    for r in rows {
        h.push_str("<tr>");
        for (k, v) in &r.cells {
            let text = match (k.as_str(), v) {
                ("run", Value::String(name)) => {
                    format!("<a href=\"runs/{0}/report.html\">{0}</a>", escape(name))
                }
                (_, Value::Number(n)) => {
                    let x = n.as_f64().unwrap_or(f64::NAN);
                    if x.fract() == 0.0 && x.abs() < 1e15 {
                        format!("{x}")
                    } else {
                        format!("{x:.4}")
                    }
                }
                _ => escape(&csv_field(v)),
            };
            let _ = write!(h, "<td>{text}</td>");
        }
        h.push_str("</tr>\n");
    }
    h.push_str("</table></body></html>\n");
    h
}
