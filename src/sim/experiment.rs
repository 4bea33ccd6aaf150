//! Experiment: one run end to end — set up, simulate, and leave complete files in its directory.

use std::sync::atomic::AtomicBool;
use std::time::Instant;

use crate::report::animation::write_gif;
use crate::report::image_io::write_png;
use crate::report::plots::run_figures;
use crate::report::record::COLUMNS_DOC;
use crate::report::run_dir::{RunDir, RunDirError};
use crate::report::summary::Summary;
use crate::report::table::Table;
use crate::robot::coman;
use crate::sim::cosim::{run, Observer, RunError, RunResult};
use crate::sim::scenario::Scenario;
use crate::sim::setup::{Setup, SetupError};
use crate::vision::overlay::draw_features;
use crate::vision::pixel::PixelPoint;

/// Everything that can stop an experiment.
#[derive(Debug, thiserror::Error)]
pub enum ExperimentError {
    /// Before the first step.
    #[error(transparent)]
    Setup(#[from] SetupError),
    /// During the run.
    #[error(transparent)]
    Run(#[from] RunError),
    /// Writing the results.
    #[error(transparent)]
    Output(#[from] RunDirError),
    /// Writing one file.
    #[error(transparent)]
    Write(#[from] crate::report::atomic::WriteError),
}

/// Wall-clock figures (kept out of summary.json so that it is repeatable).
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct Timing {
    /// Wall time of the simulation loop [s].
    pub wall_time_s: f64,
    /// Simulated seconds per wall second.
    pub realtime_factor: f64,
    /// Wall time of the controller's ticks in this run [µs]: median, p90, p99, max.
    pub control_tick_us: TickStats,
}

/// Percentiles of the control ticks of a run [µs].
#[derive(Debug, Clone, Default, serde::Serialize, serde::Deserialize)]
pub struct TickStats {
    /// Median.
    pub median: f64,
    /// 90th percentile.
    pub p90: f64,
    /// 99th percentile.
    pub p99: f64,
    /// Slowest tick.
    pub max: f64,
}

impl TickStats {
    /// From the per-tick times.
    pub fn new(mut t: Vec<f64>) -> Self {
        if t.is_empty() {
            return TickStats::default();
        }
        t.sort_by(f64::total_cmp);
        let q = |p: f64| t[((t.len() as f64 - 1.0) * p).round() as usize];
        TickStats {
            median: q(0.5),
            p90: q(0.9),
            p99: q(0.99),
            max: t[t.len() - 1],
        }
    }
}

/// The outcome of an experiment: its summary and timing.
#[derive(Debug, Clone)]
pub struct Outcome {
    /// The figures.
    pub summary: Summary,
    /// Wall-clock figures.
    pub timing: Timing,
}

/// Writes the periodic checkpoints (complete files) while the run goes.
struct Checkpoints<'a, P: FnMut(f64)> {
    dir: &'a RunDir,
    progress: P,
}

impl<P: FnMut(f64)> Observer for Checkpoints<'_, P> {
    fn progress(&mut self, t: f64) {
        (self.progress)(t);
    }
    fn checkpoint(&mut self, csv: &str, summary: &Summary) {
        // Each file replaces the previous checkpoint atomically: a kill leaves complete files.
        let _ = self.dir.write("timeseries.csv", csv.as_bytes());
        let _ = self
            .dir
            .write("summary.json", summary_json(summary).as_bytes());
    }
}

/// The summary as pretty JSON.
pub fn summary_json(s: &Summary) -> String {
    serde_json::to_string_pretty(s).expect("a Summary always serializes") + "\n"
}

/// Runs `scenario` into the new directory `dir`; `progress` gets the simulated time every second.
pub fn run_experiment(
    scenario: Scenario,
    dir: &RunDir,
    interrupt: &AtomicBool,
    progress: impl FnMut(f64),
) -> Result<Outcome, ExperimentError> {
    run_setup(Setup::new(scenario)?, dir, interrupt, progress)
}

/// Runs a checked `setup` into the new directory `dir` (build the setup before creating the
/// directory, so that bad input leaves nothing behind); `progress` as for [`run_experiment`].
pub fn run_setup(
    setup: Setup,
    dir: &RunDir,
    interrupt: &AtomicBool,
    progress: impl FnMut(f64),
) -> Result<Outcome, ExperimentError> {
    let scenario = setup.scenario.clone();
    dir.write("config.toml", scenario.to_toml().as_bytes())?;
    let desired_px = setup.goal.desired_px;
    let torso_limit = setup
        .robot
        .hinge(coman::TORSO_YAW)
        .map(|h| h.range.1)
        .unwrap_or(0.78);
    let stack = setup.stack.to_string();
    let duration = scenario.duration;
    let start = Instant::now();
    let result = run(setup, interrupt, &mut Checkpoints { dir, progress })?;
    let wall = start.elapsed().as_secs_f64();
    let timing = Timing {
        wall_time_s: wall,
        realtime_factor: result.summary.sim_time_s / wall.max(1e-9),
        control_tick_us: TickStats::new(result.control_tick_us.clone()),
    };
    write_results(
        dir,
        &result,
        &desired_px,
        &stack,
        torso_limit,
        scenario.images,
    )?;
    dir.write(
        "timing.json",
        (serde_json::to_string_pretty(&timing).expect("serializes") + "\n").as_bytes(),
    )?;
    let _ = duration;
    Ok(Outcome {
        summary: result.summary,
        timing,
    })
}

fn write_results(
    dir: &RunDir,
    r: &RunResult,
    desired: &[PixelPoint; 4],
    stack: &str,
    torso_limit: f64,
    images: bool,
) -> Result<(), ExperimentError> {
    dir.write("timeseries.csv", r.csv.as_bytes())?;
    dir.write("timeseries.md", COLUMNS_DOC.as_bytes())?;
    dir.write("summary.json", summary_json(&r.summary).as_bytes())?;
    let table = Table::parse(&r.csv);
    run_figures(dir.path(), &table, &r.hinges, stack, torso_limit)?;
    if images {
        for (name, snap) in [
            ("camera_start.png", &r.first_frame),
            ("camera_end.png", &r.last_frame),
        ] {
            if let Some(s) = snap {
                write_png(
                    &dir.file(name),
                    &draw_features(&s.image, desired, s.detected.as_ref()),
                )?;
            }
        }
        for (i, (_, img)) in r.external.iter().enumerate() {
            write_png(&dir.file(&format!("external_{i}.png")), img)?;
        }
        write_gif(&dir.file("camera.gif"), &r.animation, 5.0)?;
    }
    Ok(())
}
