//! The report page (`report.html` and `report.md`): what made the results, every run's
//! parameters and figures side by side, the stacks on shared axes, and each run's figures and
//! snapshots at a legible size.

use std::fmt::Write as _;
use std::path::Path;

use crate::report::atomic::{write_atomic, WriteError};
use crate::report::html::{self, md_cell, text as html_text};
use crate::report::metrics::*;
use crate::report::outcome::Outcome;
use crate::report::plots::FigureInfo;
use crate::report::provenance::Provenance;
use crate::report::summary::Summary;
use crate::report::verdict::Verdict;

/// One run on the page.
pub struct Entry<'a> {
    /// Its name (the paper's for a reproduction).
    pub name: &'a str,
    /// Where its files are, relative to the page ("" when the page is in the run's directory).
    pub dir: &'a str,
    /// What it gave, or why it failed.
    pub outcome: Result<&'a Outcome, &'a str>,
}

/// The page.
pub struct Page<'a> {
    /// Title.
    pub title: &'a str,
    /// The runs, one column each.
    pub entries: &'a [Entry<'a>],
    /// Figures that put the runs on shared axes (files beside the page).
    pub comparison: &'a [FigureInfo],
    /// Sentences under the title (plain text).
    pub notes: &'a [String],
    /// What made it.
    pub provenance: &'a Provenance,
}

/// What the report adds to the pages' shared style.
const STYLE: &str = "body{max-width:1040px}\
table{border-collapse:collapse;margin:1em 0;font-size:90%;table-layout:fixed;width:100%}table#results th:first-child,table#parameters th:first-child{width:20%}td{overflow-wrap:anywhere}\
td.diff{background:#fff6d5}.snaps{display:grid;grid-template-columns:1fr 1fr;gap:10px}.snaps img{width:100%}\
dl.meta{display:grid;grid-template-columns:max-content auto;gap:2px 12px}dl.meta dt{font-weight:bold}dl.meta dd{margin:0}";

fn fmt(v: f64, digits: usize) -> String {
    if v.is_finite() {
        format!("{v:.digits$}").replace('-', "−")
    } else {
        "–".into()
    }
}

/// A value of the results table: plain text, or text with a warning flag.
struct Cell {
    text: String,
    warn: bool,
}

impl From<String> for Cell {
    fn from(text: String) -> Self {
        Cell { text, warn: false }
    }
}

/// The self-collision mode, and a visible flag when links went through each other.
fn self_collision_cell(s: &Summary) -> Cell {
    let c = &s.self_collisions;
    if c.ticks == 0 {
        return format!("{}: no self-contact", c.mode).into();
    }
    let pushed = c.mode == "physical";
    Cell {
        text: format!(
            "{}: {} for {} ticks, up to {} mm ({})",
            c.mode,
            if pushed {
                "links touched and pushed"
            } else {
                "⚠ links interpenetrate"
            },
            c.ticks,
            fmt(c.max_penetration_mm, 1),
            c.pairs.join(", ")
        ),
        warn: !pushed || c.max_penetration_mm > 5.0,
    }
}

/// A metric's number of `s` as the page writes it (a true minus sign).
fn num(m: &Metric, s: &Summary) -> String {
    m.text(s).replace('-', "−")
}

fn result_rows(o: &Outcome) -> Vec<(&'static str, Cell)> {
    let s = &o.summary;
    let target = if o.scenario.goal_camera_pose.is_some() {
        "the goal pose".to_string()
    } else {
        format!("target {}°", fmt(o.scenario.yaw_target.to_degrees(), 1))
    };
    let verdict = Verdict::of(o);
    vec![
        (
            "verdict",
            Cell {
                warn: !verdict.is_clean(),
                text: verdict.to_string(),
            },
        ),
        ("stack", s.stack.clone().into()),
        (
            "visual error, initial → final [px]",
            format!(
                "{} → {}",
                num(&INITIAL_VISUAL_ERROR, s),
                num(&FINAL_VISUAL_ERROR, s)
            )
            .into(),
        ),
        ("converged (< 2 px) at [s]", num(&CONVERGED_AT, s).into()),
        (
            "base yaw at the end, commanded / ground truth [deg]",
            format!(
                "{} / {}",
                num(&FINAL_BASE_YAW_COMMANDED, s),
                num(&FINAL_BASE_YAW_MEASURED, s)
            )
            .into(),
        ),
        (
            "base yaw, max |commanded − ground truth| [deg]",
            num(&MAX_BASE_YAW_ERROR, s).into(),
        ),
        (
            "camera yaw at the end, ground truth [deg]",
            format!("{} ({target})", num(&FINAL_CAMERA_YAW, s)).into(),
        ),
        (
            "camera from its goal pose at the end [mm, deg]",
            format!(
                "{} mm, {}°",
                num(&CAMERA_GOAL_POSITION, s),
                num(&CAMERA_GOAL_ORIENTATION, s)
            )
            .into(),
        ),
        (
            "CoM drift, ground truth / controller model [mm]",
            format!("{} / {}", num(&COM_DRIFT, s), num(&COMMANDED_COM_DRIFT, s)).into(),
        ),
        (
            "max ‖p‖ [kg·m/s], ‖L‖ [kg·m²/s], ground truth",
            format!(
                "{}, {}",
                num(&MAX_LINEAR_MOMENTUM, s),
                num(&MAX_ANGULAR_MOMENTUM, s)
            )
            .into(),
        ),
        (
            "max ‖A q̇*‖, commanded",
            num(&MAX_COMMANDED_MOMENTUM, s).into(),
        ),
        (
            "max |torso yaw| / limit",
            num(&MAX_TORSO_YAW_RATIO, s).into(),
        ),
        ("self-collisions", self_collision_cell(s)),
        (
            "nearest links, ground truth / controller model [mm]",
            format!(
                "{} / {}",
                num(&MIN_SELF_DISTANCE, s),
                num(&COMMANDED_MIN_SELF_DISTANCE, s)
            )
            .into(),
        ),
        (
            "QP failures; ticks without features",
            format!("{}; {}", num(&QP_FAILURES, s), num(&FEATURES_LOST_TICKS, s)).into(),
        ),
        ("feet drift [mm]", num(&FEET_DRIFT, s).into()),
        (
            "simulated [s]; speed",
            format!(
                "{}; {:.1}× real time",
                num(&SIM_TIME, s),
                o.timing.realtime_factor
            )
            .into(),
        ),
        (
            "complete",
            Cell {
                text: if s.interrupted {
                    "no: interrupted".into()
                } else if let Some(why) = &s.stopped_early {
                    format!("no: {why}")
                } else {
                    "yes".into()
                },
                warn: s.interrupted || s.stopped_early.is_some(),
            },
        ),
    ]
}

/// The parameters of a run as `key → value` (from its `config.toml`), nested tables flattened.
fn parameters(o: &Outcome) -> Vec<(String, String)> {
    fn flatten(prefix: &str, t: &toml::Table, out: &mut Vec<(String, String)>) {
        for (k, v) in t {
            let key = if prefix.is_empty() {
                k.clone()
            } else {
                format!("{prefix}.{k}")
            };
            match v {
                toml::Value::Table(inner) => flatten(&key, inner, out),
                toml::Value::String(s) => out.push((key, s.clone())),
                other => out.push((key, other.to_string())),
            }
        }
    }
    let mut out = Vec::new();
    if let Ok(t) = o.scenario.to_toml().parse::<toml::Table>() {
        flatten("", &t, &mut out);
    }
    out
}

/// What "ground truth" and "commanded" mean on this page.
const READING: &str = "<b>Ground truth</b> is what MuJoCo's physics says happened: the floating base's pose from the free joint of the simulated robot, \
the camera's pose from MuJoCo's camera frame, the linear and angular momentum about the CoM from MuJoCo's subtree momenta, \
and self-contacts from MuJoCo's collision detection. <b>Commanded</b> is what the controller computed on its own model: \
the configuration it integrates from its solution q̇*, its A q̇*, its own link distances. The controller sees the physics only \
through the joint encoders and the camera image; where the two columns of a row differ, the physics did not do what the \
controller believed.";

/// Why the camera's yaw at the end is not the target's, in the paper's terms.
const CAMERA_YAW: &str = "The visual task zeroes the error <em>in the image</em>, not the camera's pose error. The four dots are about 2 m away, \
so moving the camera sideways shifts them in the image almost as a yaw does; the QP takes whichever is cheaper. \
With CMC the CoM cannot move, so the camera can barely translate and must turn: its yaw ends within a few degrees of the \
target, the rest made up by a small shift. Without CMC (S_VS) the commanded base rotation never happens in the physics, \
the camera turns only as far as the joints reach it, and the error is not zeroed.";

/// A table's opening and header row: `corner`, then a column per entry.
fn table_head(html: &mut String, md: &mut String, id: &str, corner: &str, entries: &[Entry]) {
    let _ = write!(
        html,
        "<table id=\"{id}\"><tr><th>{}</th>",
        html_text(corner)
    );
    let _ = write!(md, "| {} |", md_cell(corner));
    for e in entries {
        let _ = write!(html, "<th>{}</th>", html_text(e.name));
        let _ = write!(md, " {} |", md_cell(e.name));
    }
    html.push_str("</tr>\n");
    md.push('\n');
    md.push_str(&"|---".repeat(entries.len() + 1));
    md.push_str("|\n");
}

fn write_results_table(html: &mut String, md: &mut String, entries: &[Entry]) {
    table_head(html, md, "results", "", entries);
    let columns: Vec<Option<Vec<(&str, Cell)>>> = entries
        .iter()
        .map(|e| e.outcome.ok().map(result_rows))
        .collect();
    let Some(labels) = columns.iter().flatten().next() else {
        html.push_str("</table>\n");
        return;
    };
    let labels: Vec<&str> = labels.iter().map(|(l, _)| *l).collect();
    for (r, label) in labels.iter().enumerate() {
        let _ = write!(html, "<tr><th>{}</th>", html_text(label));
        let _ = write!(md, "| {} |", md_cell(label));
        for (e, col) in entries.iter().zip(&columns) {
            match (col, e.outcome) {
                (Some(rows), _) => {
                    let c = &rows[r].1;
                    let class = if c.warn { " class=\"warn\"" } else { "" };
                    let _ = write!(html, "<td{class}>{}</td>", html_text(&c.text));
                    let _ = write!(md, " {} |", md_cell(&c.text));
                }
                (None, Err(why)) if r == 0 => {
                    let _ = write!(html, "<td class=\"warn\">failed: {}</td>", html_text(why));
                    let _ = write!(md, " failed: {} |", md_cell(why));
                }
                _ => {
                    html.push_str("<td>–</td>");
                    md.push_str(" – |");
                }
            }
        }
        html.push_str("</tr>\n");
        md.push('\n');
    }
    html.push_str("</table>\n");
    md.push('\n');
}

fn write_parameters_table(html: &mut String, md: &mut String, entries: &[Entry]) {
    let columns: Vec<Vec<(String, String)>> = entries
        .iter()
        .map(|e| e.outcome.ok().map(parameters).unwrap_or_default())
        .collect();
    let mut keys: Vec<String> = Vec::new();
    for (k, _) in columns.iter().flatten() {
        if !keys.contains(k) {
            keys.push(k.clone());
        }
    }
    table_head(html, md, "parameters", "key of config.toml", entries);
    for k in &keys {
        let values: Vec<String> = columns
            .iter()
            .map(|c| {
                c.iter()
                    .find(|(key, _)| key == k)
                    .map_or("–".into(), |(_, v)| v.clone())
            })
            .collect();
        // Where the runs differ is what a reader looks for.
        let differs = values.iter().any(|v| v != &values[0]);
        let _ = write!(html, "<tr><th><code>{}</code></th>", html_text(k));
        let _ = write!(md, "| {} |", md_cell(k));
        for v in &values {
            let class = if differs { " class=\"diff\"" } else { "" };
            let _ = write!(html, "<td{class}>{}</td>", html_text(v));
            let _ = write!(md, " {} |", md_cell(v));
        }
        html.push_str("</tr>\n");
        md.push('\n');
    }
    html.push_str("</table>\n");
    md.push('\n');
}

fn write_figure(html: &mut String, md: &mut String, dir: &str, f: &FigureInfo) {
    html.push_str(&html::figure(dir, f));
    md.push_str(&html::figure_md(dir, f));
}

/// Writes `report.html` and `report.md` in `dir`.
pub fn write(dir: &Path, page: &Page) -> Result<(), WriteError> {
    let mut html = html::head(page.title, STYLE);
    let mut md = format!("# {}\n\n", page.title);
    html.push_str("<p>What the controller <em>commanded</em> against what MuJoCo <em>says happened</em> (ground truth).</p>\n");
    for n in page.notes {
        let _ = writeln!(html, "<p>{}</p>", html_text(n));
        let _ = writeln!(md, "{n}\n");
    }
    let p = page.provenance;
    let _ = writeln!(
        html,
        "<dl class=\"meta\"><dt>floatsim</dt><dd>{} (commit {})</dd><dt>MuJoCo</dt><dd>{}</dd>\
         <dt>machine</dt><dd>{}, {} cores</dd><dt>system</dt><dd>{}</dd></dl>",
        html_text(&p.floatsim),
        html_text(&p.commit),
        html_text(&p.mujoco),
        html_text(&p.cpu),
        p.cores,
        html_text(&p.os)
    );
    let _ = writeln!(
        md,
        "floatsim {} (commit {}), MuJoCo {}, {} with {} cores, {}.\n",
        p.floatsim, p.commit, p.mujoco, p.cpu, p.cores, p.os
    );

    html.push_str("<h2 id=\"reading\">How to read it</h2>\n");
    let _ = writeln!(html, "<p>{READING}</p>\n<p>{CAMERA_YAW}</p>");
    md.push_str("## Results\n\n");
    html.push_str("<h2>Results</h2>\n");
    write_results_table(&mut html, &mut md, page.entries);
    html.push_str("<h2>Parameters</h2>\n<p>Every key of each run's config.toml; highlighted where the runs differ. Repeat a run with <code>floatsim run --config DIR/config.toml</code>.</p>\n");
    md.push_str("## Parameters\n\n");
    write_parameters_table(&mut html, &mut md, page.entries);

    if !page.comparison.is_empty() {
        html.push_str("<h2 id=\"comparison\">The runs on shared axes</h2>\n");
        md.push_str("## The runs on shared axes\n\n");
        for f in page.comparison {
            write_figure(&mut html, &mut md, "", f);
        }
    }
    for e in page.entries {
        let _ = writeln!(html, "<h2 id=\"{0}\">{0}</h2>", html_text(e.name));
        let _ = writeln!(md, "## {}\n", e.name);
        let o = match e.outcome {
            Err(why) => {
                let _ = writeln!(html, "<p class=\"warn\">failed: {}</p>", html_text(why));
                let _ = writeln!(md, "**failed:** {why}\n");
                continue;
            }
            Ok(o) => o,
        };
        let files = if e.dir.is_empty() {
            "this directory".to_string()
        } else {
            format!("<a href=\"{0}\">{0}</a>", e.dir)
        };
        let _ = writeln!(
            html,
            "<p><code>{}</code> · files in {files}: timeseries.csv (columns in timeseries.md), summary.json, config.toml, timing.json.</p>",
            html_text(&o.summary.stack)
        );
        if !o.snapshots.is_empty() {
            html.push_str("<div class=\"snaps\">");
            for s in &o.snapshots {
                let _ = write!(
                    html,
                    "<figure><a href=\"{d}{f}\"><img src=\"{d}{f}\" alt=\"{c}\"></a><figcaption>{c}</figcaption></figure>",
                    d = e.dir,
                    f = s.file,
                    c = html_text(&s.caption)
                );
                let _ = writeln!(md, "![{}]({}{})", md_cell(&s.caption), e.dir, s.file);
            }
            html.push_str("</div>\n");
            md.push('\n');
        }
        for f in &o.figures {
            write_figure(&mut html, &mut md, e.dir, f);
        }
    }
    html.push_str("</body></html>\n");
    write_atomic(&dir.join("report.html"), html.as_bytes())?;
    write_atomic(&dir.join("report.md"), md.as_bytes())
}
