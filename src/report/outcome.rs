//! Outcome: what one experiment leaves for its report and for the comparisons across runs.

use crate::config::scenario::Scenario;
use crate::report::summary::Summary;
use crate::report::trace::Trace;
use crate::timing::Timing;

/// The outcome of an experiment: its summary, timing and the logged rows as typed columns.
#[derive(Debug, Clone)]
pub struct Outcome {
    /// The figures.
    pub summary: Summary,
    /// Wall-clock figures.
    pub timing: Timing,
    /// The time series (bounded in length) for plots that compare runs.
    pub trace: Trace,
    /// The reported joint (COMAN: the torso yaw), for those plots.
    pub reported_joint: Option<String>,
    /// Its limit [rad].
    pub torso_limit: f64,
    /// `SCA`'s safety distance [mm], for those plots.
    pub safety_distance_mm: f64,
    /// The figures drawn, for the page.
    pub figures: Vec<crate::report::plots::FigureInfo>,
    /// The snapshots written, for the page.
    pub snapshots: Vec<SnapshotFile>,
    /// The run's parameters as written to `config.toml`.
    pub scenario: Scenario,
}

/// A snapshot written by a run: its file and what it shows.
#[derive(Debug, Clone)]
pub struct SnapshotFile {
    /// File name in the run's directory.
    pub file: String,
    /// What it shows, with its time stamp and viewpoint (also burnt into the image).
    pub caption: String,
}
