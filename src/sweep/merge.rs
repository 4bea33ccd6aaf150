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
use crate::report::metrics::{self, Metric, METRICS};
use crate::report::plots::{self, Figure, FigureInfo, Stroke};
use crate::sweep::engine::{run_state, Plan, RunState, SweepError};
use crate::sweep::spec::Mode;

/// The figures plotted against each axis.
const PLOTTED: &[Metric] = &[
    metrics::FINAL_VISUAL_ERROR,
    metrics::CONVERGED_AT,
    metrics::MAX_BASE_YAW_ERROR,
    metrics::SELF_CONTACT_TICKS,
    metrics::MAX_TORSO_YAW_RATIO,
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
fn rows(dir: &Path, plan: &Plan) -> Result<Vec<Row>, SweepError> {
    plan.runs
        .iter()
        .map(|e| {
            let mut cells = vec![
                ("index".to_string(), Value::from(e.index)),
                ("run".to_string(), Value::from(e.name.clone())),
            ];
            let state = run_state(dir, e)?;
            let status = state.word();
            let (summary, why) = match state {
                RunState::Done(s) => (Some(s), None),
                RunState::FailedComplete(s, why) => (Some(s), Some(why)),
                RunState::Failed(why) => (None, Some(why)),
                RunState::Missing => (None, None),
            };
            cells.push(("status".into(), Value::from(status)));
            for a in &plan.axes {
                cells.push((a.clone(), e.params.get(a).cloned().unwrap_or(Value::Null)));
            }
            for m in METRICS {
                let v = summary.as_ref().map_or(Value::Null, |s| m.of(s).json());
                cells.push((m.key.to_string(), v));
            }
            cells.push(("error".into(), why.map(Value::from).unwrap_or(Value::Null)));
            Ok(Row { cells })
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
    let rows = rows(dir, &plan)?;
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
    // Counted from the rows: reading every run's files a second time would double a merge.
    let mut status = crate::sweep::engine::Status {
        total: rows.len(),
        ..Default::default()
    };
    for r in &rows {
        match r.get("status").and_then(Value::as_str) {
            Some("done") => status.done += 1,
            Some("failed") => status.failed += 1,
            _ => status.missing += 1,
        }
    }
    Ok(status)
}

/// An axis's values in order of first appearance, as labels and as positions on a plot.
fn levels(rows: &[Row], key: &str) -> Vec<Value> {
    // A set beside the list: random points give every run its own value, and a scan of the
    // list per row would make a merge quadratic in the runs.
    let mut seen = std::collections::HashSet::new();
    let mut out: Vec<Value> = Vec::new();
    for r in rows {
        if let Some(v) = r.get(key) {
            if seen.insert(v.to_string()) {
                out.push(v.clone());
            }
        }
    }
    out
}

/// Where each of `levels` is in the list, by its JSON text.
fn level_index(levels: &[Value]) -> std::collections::HashMap<String, usize> {
    levels
        .iter()
        .enumerate()
        .map(|(i, v)| (v.to_string(), i))
        .collect()
}

/// The rows at each (level of `x`, level of `by`), in row order: one pass over the rows.
fn buckets<'r>(
    rows: &'r [Row],
    (x, xs): (&str, &[Value]),
    by: Option<(&str, &[Value])>,
) -> std::collections::HashMap<(usize, usize), Vec<&'r Row>> {
    let xi = level_index(xs);
    let gi = by.map(|(_, g)| level_index(g));
    let mut out: std::collections::HashMap<(usize, usize), Vec<&Row>> = Default::default();
    for r in rows {
        let Some(i) = r.get(x).and_then(|v| xi.get(&v.to_string())) else {
            continue;
        };
        let j = match (by, &gi) {
            (Some((key, _)), Some(gi)) => match r.get(key).and_then(|v| gi.get(&v.to_string())) {
                Some(j) => *j,
                None => continue,
            },
            _ => 0,
        };
        out.entry((*i, j)).or_default().push(r);
    }
    out
}

fn label(v: &Value) -> String {
    match v {
        Value::String(s) => s.clone(),
        other => other.to_string(),
    }
}

/// Mean and sample standard deviation of the values that have one, with how many had one
/// (`n`) and how many had none (`missing`: no value or not finite, e.g. never converged).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Aggregate {
    mean: f64,
    sd: f64,
    n: usize,
    missing: usize,
}

/// The [`Aggregate`] of `values` (`None` or non-finite: counted as missing, left out).
fn aggregate(values: &[Option<f64>]) -> Aggregate {
    let v: Vec<f64> = values
        .iter()
        .flatten()
        .copied()
        .filter(|x| x.is_finite())
        .collect();
    let n = v.len();
    let mean = if n > 0 {
        v.iter().sum::<f64>() / n as f64
    } else {
        f64::NAN
    };
    let sd = if n > 1 {
        (v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1) as f64).sqrt()
    } else {
        0.0
    };
    Aggregate {
        mean,
        sd,
        n,
        missing: values.len() - n,
    }
}

/// `figure` of each row, `None` where it has no number.
fn values_of(rows: &[&Row], figure: &str) -> Vec<Option<f64>> {
    rows.iter()
        .map(|r| r.get(figure).and_then(number))
        .collect()
}

/// "n = 2 per point" (or "n = 1–2 per point") for the points' counts.
fn per_point(counts: &[usize], what: &str) -> String {
    let lo = counts.iter().copied().min().unwrap_or(0);
    let hi = counts.iter().copied().max().unwrap_or(0);
    if lo == hi {
        format!("n = {lo} per {what}")
    } else {
        format!("n = {lo}–{hi} per {what}")
    }
}

/// What the aggregates left out: "not converged in 2 of 8 runs, left out" (or nothing).
fn left_out(figure: &str, missing: usize, total: usize) -> Option<String> {
    (missing > 0).then(|| {
        if figure == "converged_at_s" {
            format!("not converged in {missing} of {total} runs (left out)")
        } else {
            format!("no finite value in {missing} of {total} runs (left out)")
        }
    })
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

/// Where a level sits on the x axis: its value, or its index on a categorical axis.
fn position(v: &Value, i: usize, categorical: bool) -> f64 {
    if categorical {
        i as f64
    } else {
        number(v).unwrap_or(i as f64)
    }
}

/// One figure of a grid sweep: `figure` against `axis`, mean ± sd over the rows at each level,
/// a line per level of the next axis; the remaining axes are pooled (and named).
fn grid_figure(
    dir: &Path,
    stem: &str,
    done: &[Row],
    axes: &[&String],
    (figure, what): (&str, &str),
    axis: &str,
    seeded: bool,
) -> Result<(FigureInfo, String), WriteError> {
    let xs = levels(done, axis);
    let categorical = xs.iter().any(|v| number(v).is_none());
    // An axis with one value splits nothing and pools nothing.
    let varied: Vec<&str> = axes
        .iter()
        .map(|a| a.as_str())
        .filter(|a| *a != axis && levels(done, a).len() > 1)
        .collect();
    let by = varied.first().copied();
    let pooled = varied.get(1..).unwrap_or_default();
    let groups: Vec<(String, Option<Value>)> = match by {
        Some(key) => levels(done, key)
            .into_iter()
            .map(|v| (format!("{key} = {}", label(&v)), Some(v)))
            .collect(),
        None => vec![("mean ± sd".to_string(), None)],
    };
    let positions: Vec<f64> = xs
        .iter()
        .enumerate()
        .map(|(i, v)| position(v, i, categorical))
        .collect();
    let group_levels: Vec<Value> = groups.iter().filter_map(|(_, g)| g.clone()).collect();
    let cells = buckets(
        done,
        (axis, &xs),
        by.map(|key| (key, group_levels.as_slice())),
    );
    let mut stats: Vec<Vec<Aggregate>> = Vec::new();
    for gi in 0..groups.len() {
        stats.push(
            (0..xs.len())
                .map(|xi| {
                    let mine = cells.get(&(xi, gi)).map_or(&[][..], |v| v.as_slice());
                    aggregate(&values_of(mine, figure))
                })
                .collect(),
        );
    }
    let counts: Vec<usize> = stats.iter().flatten().map(|a| a.n).collect();
    let missing: usize = stats.iter().flatten().map(|a| a.missing).sum();
    let over = if seeded { "seeds" } else { "runs" };
    let mut caption = format!(
        "{what} against {axis}: mean ± standard deviation across {over} ({})",
        per_point(&counts, "point")
    );
    if !pooled.is_empty() {
        let _ = write!(caption, ", pooled over {}", pooled.join(", "));
    }
    if let Some(text) = left_out(figure, missing, done.len()) {
        let _ = write!(caption, "; {text}");
    }
    let series: Vec<plots::Series> = groups
        .iter()
        .zip(&stats)
        .enumerate()
        .map(|(i, ((name, _), points))| {
            plots::Series::line(
                name.clone(),
                &positions,
                points.iter().map(|a| a.mean).collect(),
                Stroke::nth(i),
            )
            .with_spread(points.iter().map(|a| a.sd).collect())
        })
        .collect();
    let mut fig = Figure::single(caption.clone(), axis, what, series, vec![], false);
    if categorical {
        fig.x_categories = xs.iter().map(label).collect();
    }
    Ok((plots::draw(dir, stem, &fig)?, caption))
}

/// One figure of a random sweep: `figure` of every run as a dot at its value of `axis` (the
/// other axes vary at random, so no mean over them is drawn).
fn random_figure(
    dir: &Path,
    stem: &str,
    done: &[Row],
    axes: &[&String],
    (figure, what): (&str, &str),
    axis: &str,
) -> Result<(FigureInfo, String), WriteError> {
    let xs = levels(done, axis);
    let xi = level_index(&xs);
    let categorical = xs.iter().any(|v| number(v).is_none());
    let mut x = Vec::new();
    let mut y = Vec::new();
    for (j, r) in done.iter().enumerate() {
        let (Some(xv), Some(v)) = (r.get(axis), r.get(figure).and_then(number)) else {
            continue;
        };
        if !v.is_finite() {
            continue;
        }
        let i = xi.get(&xv.to_string()).copied().unwrap_or(0);
        // Runs at one category are spread a little sideways so that each dot shows.
        let jitter = if categorical {
            ((j % 7) as f64 - 3.0) * 0.04
        } else {
            0.0
        };
        x.push(position(xv, i, categorical) + jitter);
        y.push(v);
    }
    let n = x.len();
    let others: Vec<&str> = axes
        .iter()
        .map(|a| a.as_str())
        .filter(|a| *a != axis)
        .collect();
    let mut caption = format!("{what} against {axis}: each dot one run (n = {n} runs)");
    if !others.is_empty() {
        let _ = write!(caption, "; {} drawn at random too", others.join(", "));
    }
    if let Some(text) = left_out(figure, done.len() - n, done.len()) {
        let _ = write!(caption, "; {text}");
    }
    let mut fig = Figure::single(
        caption.clone(),
        axis,
        what,
        vec![plots::Series::dots("one run", &x, y, Stroke::nth(0))],
        vec![],
        false,
    );
    if categorical {
        fig.x_categories = xs.iter().map(label).collect();
    }
    Ok((plots::draw(dir, stem, &fig)?, caption))
}

/// The plots of the sweep: their file names and captions.
fn plots(dir: &Path, plan: &Plan, rows: &[Row]) -> Result<Vec<(String, String)>, WriteError> {
    let axes: Vec<&String> = plan.axes.iter().filter(|a| *a != "seed").collect();
    let done: Vec<Row> = rows
        .iter()
        .filter(|r| r.get("status") == Some(&Value::from("done")))
        .cloned()
        .collect();
    let mut out = Vec::new();
    let mut infos = Vec::new();
    if done.is_empty() {
        return Ok(out);
    }
    let random = plan.sampling == Mode::Random;
    let seeded = plan.axes.iter().any(|a| a == "seed");
    for (fi, metric) in PLOTTED.iter().enumerate() {
        let heading = metric.heading();
        let plotted = &(metric.key, heading.as_str());
        let (figure, what) = *plotted;
        for (ai, axis) in axes.iter().enumerate() {
            let stem = format!("sweep_{fi}_{ai}");
            let (info, caption) = if random {
                random_figure(dir, &stem, &done, &axes, *plotted, axis)?
            } else {
                grid_figure(dir, &stem, &done, &axes, *plotted, axis, seeded)?
            };
            out.push((info.png.clone(), caption));
            infos.push(info);
        }
        if axes.len() == 2 && !random {
            let (xk, yk) = (axes[0].as_str(), axes[1].as_str());
            let (xs, ys) = (levels(&done, xk), levels(&done, yk));
            let mut cells = BTreeMap::new();
            let (mut counts, mut missing) = (Vec::new(), 0);
            let at = buckets(&done, (xk, &xs), Some((yk, &ys)));
            for i in 0..xs.len() {
                for j in 0..ys.len() {
                    let mine = at.get(&(i, j)).map_or(&[][..], |v| v.as_slice());
                    let a = aggregate(&values_of(mine, figure));
                    counts.push(a.n);
                    missing += a.missing;
                    if a.n > 0 {
                        cells.insert((i, j), a.mean);
                    }
                }
            }
            if !cells.is_empty() {
                let (xl, yl): (Vec<String>, Vec<String>) = (
                    xs.iter().map(label).collect(),
                    ys.iter().map(label).collect(),
                );
                let mut caption = format!(
                    "{what} over {xk} × {yk}: mean over seeds ({})",
                    per_point(&counts, "cell")
                );
                if let Some(text) = left_out(figure, missing, done.len()) {
                    let _ = write!(caption, "; {text}");
                }
                let title = format!("{what} ({})", per_point(&counts, "cell"));
                let stem = format!("sweep_{fi}_heat");
                let file = both(
                    dir,
                    &stem,
                    |root| draw_heatmap(root, &title, (xk, &xl), (yk, &yl), &cells),
                    |root| draw_heatmap(root, &title, (xk, &xl), (yk, &yl), &cells),
                )?;
                out.push((file, caption));
            }
        }
    }
    plots::write_manifest(dir, &infos)?;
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
         figure{margin:1em 0}figure img{width:1000px;max-width:100%;border:1px solid #ddd}\
         body{max-width:1200px;margin:2em auto;padding:0 1em}.wide{overflow-x:auto;max-width:100%}</style></head><body>\n",
    );
    let _ = writeln!(
        h,
        "<h1>floatsim sweep</h1><p>{} runs over {} ({}): {done} done. Every row in sweep.csv and sweep.json; each run's files in runs/.</p>",
        plan.runs.len(),
        escape(&plan.axes.join(", ")),
        if plan.sampling == Mode::Random {
            "points drawn at random: each run a dot"
        } else {
            "a grid: means across seeds, n per point in each caption"
        }
    );
    for (file, caption) in figures {
        let svg = file.replace(".png", ".svg");
        let _ = writeln!(
            h,
            "<figure><a href=\"{file}\"><img src=\"{file}\" alt=\"{c}\"></a><figcaption>{c} · <a href=\"{svg}\">SVG</a></figcaption></figure>",
            c = escape(caption)
        );
    }
    // The table is as wide as its columns: it scrolls inside the page, the page stays 1300 px.
    h.push_str("<h2>Runs</h2><div class=\"wide\"><table id=\"runs\"><tr>");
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
    h.push_str("</table></div></body></html>\n");
    h
}
