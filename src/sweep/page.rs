//! `sweep.html`: what was swept, the sweep's figures and every run's row, built from
//! [`report::html`](crate::report::html)'s blocks; the figures' numbers are written as the
//! metrics table writes them.

use std::fmt::Write as _;
use std::path::Path;

use serde_json::Value;

use crate::report::atomic::{write_atomic, WriteError};
use crate::report::html;
use crate::report::metrics;
use crate::report::plots::FigureInfo;
use crate::sweep::engine::Plan;
use crate::sweep::merge::{csv_field, Row};
use crate::sweep::spec::Mode;

/// What the sweep's page adds to the pages' shared style: a table as wide as its columns,
/// scrolling inside the page, so that the page stays within 1300 px.
const STYLE: &str = "body{max-width:1200px}table{border-collapse:collapse;font-size:85%}\
td,th{padding:2px 6px}.wide{overflow-x:auto;max-width:100%}";

/// One cell of the runs table.
fn cell(row: &Row, key: &str, v: &Value) -> String {
    if let ("run", Value::String(name)) = (key, v) {
        let name = html::text(name);
        return format!("<a href=\"runs/{name}/report.html\">{name}</a>");
    }
    // A figure of the metrics table, as the report writes it ("never" for a time to
    // converge that never came).
    if let (Some(m), Some(s)) = (metrics::by_key(key), &row.summary) {
        return html::text(&m.text(s));
    }
    html::text(&csv_field(v))
}

/// Writes `dir/sweep.html`.
pub(crate) fn write(
    dir: &Path,
    plan: &Plan,
    rows: &[Row],
    figures: &[FigureInfo],
) -> Result<(), WriteError> {
    let done = rows.iter().filter(|r| r.is_done()).count();
    let mut h = html::head("floatsim sweep", STYLE);
    let _ = writeln!(
        h,
        "<p>{} runs over {} ({}): {done} done. Every row in sweep.csv and sweep.json; each run's files in runs/.</p>",
        plan.runs.len(),
        html::text(&plan.axes.join(", ")),
        if plan.sampling == Mode::Random {
            "points drawn at random: each run a dot"
        } else {
            "a grid: means across seeds, n per point in each caption"
        }
    );
    for f in figures {
        h.push_str(&html::figure("", f));
    }
    h.push_str("<h2>Runs</h2><div class=\"wide\"><table id=\"runs\"><tr>");
    for (k, _) in rows.first().map_or(&[][..], |r| r.cells.as_slice()) {
        // The column is the CSV's; what it measures, in the metrics table's words, on hover.
        match metrics::by_key(k) {
            Some(m) => {
                let _ = write!(
                    h,
                    "<th title=\"{}\">{}</th>",
                    html::text(&m.heading()),
                    html::text(k)
                );
            }
            None => {
                let _ = write!(h, "<th>{}</th>", html::text(k));
            }
        }
    }
    h.push_str("</tr>\n");
    for r in rows {
        h.push_str("<tr>");
        for (k, v) in &r.cells {
            let _ = write!(h, "<td>{}</td>", cell(r, k, v));
        }
        h.push_str("</tr>\n");
    }
    h.push_str("</table></div></body></html>\n");
    write_atomic(&dir.join("sweep.html"), h.as_bytes())
}
