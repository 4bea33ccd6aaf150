//! The merged results of a sweep: `sweep.csv` and `sweep.json` (one row per run: its index,
//! name, status, swept values and every summary figure of the metrics table — a tidy table
//! pandas reads as it is), and `sweep.html` with the sweep's figures (see
//! [`figures`](crate::sweep::figures) and [`page`](crate::sweep::page)). Built from the run
//! directories alone, so the files are the same whatever engine, worker count or order made
//! them.

use std::fmt::Write as _;
use std::path::Path;

use serde_json::Value;

use crate::report::atomic::{write_atomic, write_atomic_with};
use crate::report::metrics::METRICS;
use crate::report::summary::Summary;
use crate::sweep::engine::{run_state, Plan, RunState, Status, SweepError};

/// A merged row: the cells of the tidy table, and the run's summary where it has one.
#[derive(Debug, Clone)]
pub(crate) struct Row {
    /// (column, value), in the table's column order.
    pub(crate) cells: Vec<(String, Value)>,
    /// The run's summary (a complete run, done or failed).
    pub(crate) summary: Option<Box<Summary>>,
    /// The run's effective `config.toml`.
    pub(crate) config: String,
}

impl Row {
    /// The value of `key`.
    pub(crate) fn get(&self, key: &str) -> Option<&Value> {
        self.cells.iter().find(|(k, _)| k == key).map(|(_, v)| v)
    }

    /// Whether the run is done (complete and successful).
    pub(crate) fn is_done(&self) -> bool {
        self.get("status") == Some(&Value::from("done"))
    }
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
            Ok(Row {
                cells,
                summary,
                config: e.config.clone(),
            })
        })
        .collect()
}

/// A value as a CSV field (and as plain text): strings unquoted, nothing for `null`.
pub(crate) fn csv_field(v: &Value) -> String {
    match v {
        Value::Null => String::new(),
        Value::String(s) => s.clone(),
        other => other.to_string(),
    }
}

/// The table's column names.
fn header(rows: &[Row]) -> Vec<&str> {
    rows.first()
        .map(|r| r.cells.iter().map(|(k, _)| k.as_str()).collect())
        .unwrap_or_default()
}

/// Writes `sweep.csv`, `sweep.json` and `sweep.html` (with its figures) into `dir`.
pub fn merge(dir: &Path) -> Result<Status, SweepError> {
    let plan = Plan::read(dir)?;
    let rows = rows(dir, &plan)?;
    let header = header(&rows);
    write_atomic_with(&dir.join("sweep.csv"), |buf| {
        let mut w = csv::Writer::from_writer(buf);
        w.write_record(&header).map_err(std::io::Error::other)?;
        for r in &rows {
            w.write_record(r.cells.iter().map(|(_, v)| csv_field(v)))
                .map_err(std::io::Error::other)?;
        }
        w.flush()
    })?;
    write_atomic(&dir.join("sweep.json"), json(&rows).as_bytes())?;
    let figures = crate::sweep::figures::draw(dir, &plan, &rows)?;
    crate::sweep::page::write(dir, &plan, &rows, &figures)?;
    // Counted from the rows: reading every run's files a second time would double a merge.
    let mut status = Status {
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

/// `sweep.json`: hand-written so the keys keep the table's column order.
fn json(rows: &[Row]) -> String {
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
    json
}
