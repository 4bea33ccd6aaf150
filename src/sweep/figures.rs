//! The sweep's figures, drawn by [`report::plots`](crate::report::plots): each plotted figure
//! of the metrics table against each swept axis (mean and standard deviation across seeds as
//! error bars on a grid, a dot per run when the points were drawn at random), and a heat map
//! of it where a grid sweeps two axes. Every title says what it measures: the figure, the
//! model, which runs it aggregates and how many.

use std::collections::{BTreeMap, HashMap, HashSet};
use std::fmt::Write as _;
use std::path::Path;

use serde_json::Value;

use crate::report::atomic::WriteError;
use crate::report::metrics::{self, Metric};
use crate::report::plots::{self, Figure, FigureInfo, HeatMap, Series, Stroke};
use crate::sweep::engine::Plan;
use crate::sweep::merge::Row;
use crate::sweep::spec::Mode;

/// The figures plotted against each axis.
const PLOTTED: &[Metric] = &[
    metrics::FINAL_VISUAL_ERROR,
    metrics::CONVERGED_AT,
    metrics::MAX_BASE_YAW_ERROR,
    metrics::SELF_CONTACT_TICKS,
    metrics::MAX_TORSO_YAW_RATIO,
];

fn number(v: &Value) -> Option<f64> {
    v.as_f64().or_else(|| v.as_u64().map(|n| n as f64))
}

fn label(v: &Value) -> String {
    match v {
        Value::String(s) => s.clone(),
        other => other.to_string(),
    }
}

/// An axis's values in order of first appearance, as labels and as positions on a plot.
fn levels(rows: &[&Row], key: &str) -> Vec<Value> {
    // A set beside the list: random points give every run its own value, and a scan of the
    // list per row would make a merge quadratic in the runs.
    let mut seen = HashSet::new();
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
fn level_index(levels: &[Value]) -> HashMap<String, usize> {
    levels
        .iter()
        .enumerate()
        .map(|(i, v)| (v.to_string(), i))
        .collect()
}

/// The rows at each (level of `x`, level of `by`), in row order: one pass over the rows.
fn buckets<'r>(
    rows: &[&'r Row],
    (x, xs): (&str, &[Value]),
    by: Option<(&str, &[Value])>,
) -> HashMap<(usize, usize), Vec<&'r Row>> {
    let xi = level_index(xs);
    let gi = by.map(|(_, g)| level_index(g));
    let mut out: HashMap<(usize, usize), Vec<&Row>> = HashMap::new();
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

/// Mean and sample standard deviation of the values that have one, with how many had one
/// (`n`) and how many had none (`missing`: no value or not finite, e.g. never converged).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Aggregate {
    mean: f64,
    sd: f64,
    n: usize,
    missing: usize,
}

/// The [`Aggregate`] of `metric` over `rows` (no value or non-finite: counted as missing).
fn aggregate(rows: &[&Row], metric: &Metric) -> Aggregate {
    let v: Vec<f64> = rows
        .iter()
        .filter_map(|r| r.get(metric.key).and_then(number))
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
        missing: rows.len() - n,
    }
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

/// Which model a run's config simulates, in words.
fn model_of(config: &str) -> String {
    let s = crate::config::scenario::Scenario::from_toml(config).unwrap_or_default();
    let physics = s.model().describe();
    match s.controller_model() {
        Some(c) => format!(
            "{physics}, the controller's model {}",
            c.path()
                .map_or_else(|| c.describe(), |p| p.display().to_string())
        ),
        None => physics,
    }
}

/// What every figure aggregates: how many of the sweep's runs (the done ones) and of which
/// model, e.g. "from all 8 runs, model: the built-in COMAN".
fn scope(rows: &[Row], done: &[&Row]) -> String {
    let runs = if done.len() == rows.len() {
        format!("from all {} runs", rows.len())
    } else {
        format!(
            "from the {} done runs of {} (failed and missing ones left out)",
            done.len(),
            rows.len()
        )
    };
    let mut models: Vec<String> = Vec::new();
    for r in done {
        let m = model_of(&r.config);
        if !models.contains(&m) {
            models.push(m);
        }
    }
    let which = if models.len() == 1 { "model" } else { "models" };
    format!("{runs}, {which}: {}", models.join("; "))
}

/// What a figure is of and where its numbers come from: the metric, the done runs, the
/// sweep's scope sentence and whether seeds were repeated; and where it is drawn.
struct Subject<'a> {
    /// Where the figures go.
    dir: &'a Path,
    metric: &'a Metric,
    done: &'a [&'a Row],
    scope: &'a str,
    seeded: bool,
}

impl Subject<'_> {
    /// The end of every caption: what was left out (or nothing), then the scope.
    fn close(&self, caption: &mut String, missing: usize) {
        if missing > 0 {
            let total = self.done.len();
            let _ = if self.metric.key == metrics::CONVERGED_AT.key {
                write!(
                    caption,
                    "; not converged in {missing} of {total} runs (left out)"
                )
            } else {
                write!(
                    caption,
                    "; no finite value in {missing} of {total} runs (left out)"
                )
            };
        }
        let _ = write!(caption, "; {}", self.scope);
    }

    /// "seeds" or "runs": what a mean is taken across.
    fn across(&self) -> &'static str {
        if self.seeded {
            "seeds"
        } else {
            "runs"
        }
    }
}

/// Where a level sits on the x axis: its value, or its index on a categorical axis.
fn position(v: &Value, i: usize, categorical: bool) -> f64 {
    if categorical {
        i as f64
    } else {
        number(v).unwrap_or(i as f64)
    }
}

/// Whether an axis's levels are names rather than numbers.
fn is_categorical(levels: &[Value]) -> bool {
    levels.iter().any(|v| number(v).is_none())
}

/// Draws `fig`, its x axis the levels `xs` (named where they are not numbers).
fn draw_against(
    dir: &Path,
    stem: &str,
    mut fig: Figure,
    xs: &[Value],
) -> Result<FigureInfo, WriteError> {
    if is_categorical(xs) {
        fig.x_categories = xs.iter().map(label).collect();
    }
    plots::draw(dir, stem, &fig)
}

/// One figure of a grid sweep: the metric against `axis`, mean ± sd over the rows at each
/// level, a line per level of the next axis; the remaining axes are pooled (and named).
fn grid_figure(
    subject: &Subject,
    stem: &str,
    axes: &[&str],
    axis: &str,
) -> Result<FigureInfo, WriteError> {
    let done = subject.done;
    let what = subject.metric.heading();
    let xs = levels(done, axis);
    let categorical = is_categorical(&xs);
    // An axis with one value splits nothing and pools nothing.
    let varied: Vec<&str> = axes
        .iter()
        .copied()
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
    let stats: Vec<Vec<Aggregate>> = (0..groups.len())
        .map(|gi| {
            (0..xs.len())
                .map(|xi| {
                    let mine = cells.get(&(xi, gi)).map_or(&[][..], |v| v.as_slice());
                    aggregate(mine, subject.metric)
                })
                .collect()
        })
        .collect();
    let counts: Vec<usize> = stats.iter().flatten().map(|a| a.n).collect();
    let mut caption = format!(
        "{what} against {axis}: mean ± standard deviation across {} ({})",
        subject.across(),
        per_point(&counts, "point")
    );
    if !pooled.is_empty() {
        let _ = write!(caption, ", pooled over {}", pooled.join(", "));
    }
    subject.close(
        &mut caption,
        stats.iter().flatten().map(|a| a.missing).sum(),
    );
    let series: Vec<Series> = groups
        .iter()
        .zip(&stats)
        .enumerate()
        .map(|(i, ((name, _), points))| {
            Series::line(
                name.clone(),
                &positions,
                points.iter().map(|a| a.mean).collect(),
                Stroke::nth(i),
            )
            .with_spread(points.iter().map(|a| a.sd).collect())
        })
        .collect();
    let fig = Figure::single(caption, axis, what, series, vec![], false);
    draw_against(subject.dir, stem, fig, &xs)
}

/// One figure of a random sweep: the metric of every run as a dot at its value of `axis`
/// (the other axes vary at random, so no mean over them is drawn).
fn random_figure(
    subject: &Subject,
    stem: &str,
    axes: &[&str],
    axis: &str,
) -> Result<FigureInfo, WriteError> {
    let done = subject.done;
    let what = subject.metric.heading();
    let xs = levels(done, axis);
    let xi = level_index(&xs);
    let categorical = is_categorical(&xs);
    let (mut x, mut y) = (Vec::new(), Vec::new());
    for (j, r) in done.iter().enumerate() {
        let (Some(xv), Some(v)) = (r.get(axis), r.get(subject.metric.key).and_then(number)) else {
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
    let others: Vec<&str> = axes.iter().copied().filter(|a| *a != axis).collect();
    let mut caption = format!("{what} against {axis}: each dot one run (n = {n} runs)");
    if !others.is_empty() {
        let _ = write!(caption, "; {} drawn at random too", others.join(", "));
    }
    subject.close(&mut caption, done.len() - n);
    let dots = vec![Series::dots("one run", &x, y, Stroke::nth(0))];
    let fig = Figure::single(caption, axis, what, dots, vec![], false);
    draw_against(subject.dir, stem, fig, &xs)
}

/// The heat map of a grid over two axes: the metric's mean at each pair of levels (`None`
/// when no cell has a value).
fn heat_map(
    subject: &Subject,
    stem: &str,
    (xk, yk): (&str, &str),
) -> Result<Option<FigureInfo>, WriteError> {
    let done = subject.done;
    let (xs, ys) = (levels(done, xk), levels(done, yk));
    let at = buckets(done, (xk, &xs), Some((yk, &ys)));
    let mut cells = BTreeMap::new();
    let (mut counts, mut missing) = (Vec::new(), 0);
    for i in 0..xs.len() {
        for j in 0..ys.len() {
            let mine = at.get(&(i, j)).map_or(&[][..], |v| v.as_slice());
            let a = aggregate(mine, subject.metric);
            counts.push(a.n);
            missing += a.missing;
            if a.n > 0 {
                cells.insert((i, j), a.mean);
            }
        }
    }
    if cells.is_empty() {
        return Ok(None);
    }
    let what = subject.metric.heading();
    let mut caption = format!(
        "{what} over {xk} × {yk}: mean across {} ({})",
        subject.across(),
        per_point(&counts, "cell")
    );
    subject.close(&mut caption, missing);
    let map = HeatMap {
        title: caption,
        x_label: xk.to_string(),
        x_categories: xs.iter().map(label).collect(),
        y_label: yk.to_string(),
        y_categories: ys.iter().map(label).collect(),
        value_label: format!("mean {what}"),
        cells,
    };
    plots::draw_heat_map(subject.dir, stem, &map).map(Some)
}

/// Draws the sweep's figures into `dir`, lists them in `figures.json` and returns them in
/// the page's order.
pub(crate) fn draw(dir: &Path, plan: &Plan, rows: &[Row]) -> Result<Vec<FigureInfo>, WriteError> {
    let axes: Vec<&str> = plan
        .axes
        .iter()
        .map(String::as_str)
        .filter(|a| *a != "seed")
        .collect();
    let done: Vec<&Row> = rows.iter().filter(|r| r.is_done()).collect();
    let mut out = Vec::new();
    if done.is_empty() {
        return Ok(out);
    }
    let random = plan.sampling == Mode::Random;
    let scope = scope(rows, &done);
    for (fi, metric) in PLOTTED.iter().enumerate() {
        let subject = Subject {
            dir,
            metric,
            done: &done,
            scope: &scope,
            seeded: plan.axes.iter().any(|a| a == "seed"),
        };
        for (ai, axis) in axes.iter().enumerate() {
            let stem = format!("sweep_{fi}_{ai}");
            out.push(if random {
                random_figure(&subject, &stem, &axes, axis)?
            } else {
                grid_figure(&subject, &stem, &axes, axis)?
            });
        }
        if let (false, [xk, yk]) = (random, axes.as_slice()) {
            let stem = format!("sweep_{fi}_heat");
            out.extend(heat_map(&subject, &stem, (xk, yk))?);
        }
    }
    plots::write_manifest(dir, &out)?;
    Ok(out)
}
