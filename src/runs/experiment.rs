//! Experiment: one run end to end — set up, simulate, and leave complete files in its directory.

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use crate::config::scenario::Scenario;
use crate::config::setup::{Setup, SetupError};
use crate::control::command_source::CommandSource;
use crate::engine::camera::EXTERNAL_VIEW;
use crate::engine::cosim::{Cosim, Observer, RunError, RunResult};
use crate::engine::recorder::Recorder;
use crate::report::animation::write_gif;
use crate::report::caption::captioned;
use crate::report::figures::{run_figures, JointGroup};
use crate::report::image_io::write_png;
use crate::report::outcome::{Outcome, SnapshotFile};
use crate::report::plots::{write_manifest, FigureInfo};
use crate::report::record::COLUMNS_DOC;
use crate::report::run_dir::{RunDir, RunDirError};
use crate::report::summary::Summary;
use crate::timing::Timing;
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
    /// Starting a `controller_exec` process.
    #[error(transparent)]
    Controller(#[from] crate::lockstep::LockstepError),
}

/// The controller the scenario names in its stack's place: the `controller_exec` process,
/// started and past its handshake (None: the setup's own stack).
pub fn external_controller(
    setup: &Setup,
) -> Result<Option<Box<dyn CommandSource>>, ExperimentError> {
    let Some(command) = &setup.scenario.controller_exec else {
        return Ok(None);
    };
    let deadline = setup
        .scenario
        .controller_deadline
        .unwrap_or(crate::config::scenario::DEFAULT_CONTROLLER_DEADLINE_S);
    let hello = crate::lockstep::Hello::of(setup);
    let client = crate::lockstep::LockstepClient::start(command, &hello, deadline)?;
    Ok(Some(Box::new(setup.user_controller(client)?)))
}

/// The checked setup of `scenario` and the controller it names in its stack's place.
type Checked = (Setup, Option<Box<dyn CommandSource>>);

fn checked(scenario: Scenario) -> Result<Checked, ExperimentError> {
    let setup = Setup::new(scenario)?;
    let source = external_controller(&setup)?;
    Ok((setup, source))
}

/// A run ready to go: its setup checked, its controller started and its directory made, in
/// that order, so that bad input (a stack, a model, a client that cannot start) leaves nothing
/// behind, which would also block that `out` next time.
pub struct PreparedRun {
    /// The checked setup.
    pub setup: Setup,
    /// A `controller_exec` client (None: the setup's own stack).
    pub source: Option<Box<dyn CommandSource>>,
    /// The new run directory: `out`, else `runs/<stack>-NNN` (`runs/external-NNN`).
    pub dir: RunDir,
}

impl PreparedRun {
    /// Prepares `scenario` for a run into `out` (new or empty; None: the next free name).
    pub fn new(scenario: Scenario, out: Option<&std::path::Path>) -> Result<Self, ExperimentError> {
        let (setup, source) = checked(scenario)?;
        let name = match source {
            Some(_) => "external".to_string(),
            None => crate::report::run_dir::slug(&setup.scenario.stack),
        };
        let dir = match out {
            Some(p) => RunDir::create(p)?,
            None => RunDir::next_free(std::path::Path::new("runs"), &name)?,
        };
        Ok(PreparedRun { setup, source, dir })
    }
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
    fn checkpoint(&mut self, summary: &Summary) {
        // Replaces the previous checkpoint atomically: a kill leaves a complete file.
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
    match checked(scenario) {
        Ok((setup, source)) => run_setup_with(setup, source, dir, interrupt, progress),
        Err(e) => {
            dir.release();
            Err(e)
        }
    }
}

/// Runs a checked `setup` into the new directory `dir` (build the setup before creating the
/// directory, so that bad input leaves nothing behind); `progress` as for [`run_experiment`].
/// The directory's claim is given up when its files are complete and synced, also after an
/// error (not when the sync itself fails).
pub fn run_setup(
    setup: Setup,
    dir: &RunDir,
    interrupt: &AtomicBool,
    progress: impl FnMut(f64),
) -> Result<Outcome, ExperimentError> {
    run_setup_with(setup, None, dir, interrupt, progress)
}

/// [`run_setup`] with `source` in control instead of the setup's own stack (None: the stack):
/// a user's controller, whose commands the report compares with MuJoCo.
pub fn run_setup_with(
    setup: Setup,
    source: Option<Box<dyn CommandSource>>,
    dir: &RunDir,
    interrupt: &AtomicBool,
    progress: impl FnMut(f64),
) -> Result<Outcome, ExperimentError> {
    // The run's files are synced together once it is over, before its claim goes; a claim let
    // go says they are safe on disk, so it stays when their sync failed.
    let (outcome, synced) =
        crate::report::atomic::deferred(|| run_claimed(setup, source, dir, interrupt, progress));
    if synced.is_ok() {
        dir.release();
    }
    let outcome = outcome?;
    synced?;
    Ok(outcome)
}

fn run_claimed(
    mut setup: Setup,
    source: Option<Box<dyn CommandSource>>,
    dir: &RunDir,
    interrupt: &AtomicBool,
    progress: impl FnMut(f64),
) -> Result<Outcome, ExperimentError> {
    let plan = RunPlan::of(&setup, source.as_deref());
    plan.begin(dir)?;
    let recorder = Recorder::to_file(&dir.file("timeseries.csv"), &plan.layout)?;
    // A reorientation's cyclic motions: a supervisor of the stack's tasks (unless the caller
    // made it, with loops it had searched already).
    if let (Some(settings), None) = (plan.scenario.reorient, setup.controller.supervisor()) {
        let guide = crate::reorient::guide::Guide::new(&setup, settings)
            .map_err(crate::config::setup::SetupError::from)?;
        setup.controller.set_supervisor(Box::new(guide));
    }
    let start = Instant::now();
    let mut observer = Checkpoints { dir, progress };
    let mut cosim = Cosim::with_source(setup, source, recorder)?;
    while cosim.advance(interrupt.load(Ordering::Relaxed), &mut observer)? {}
    let files = cosim.source().files();
    let result = cosim.finish()?;
    for (name, contents) in files {
        dir.write(name, contents.as_bytes())?;
    }
    plan.complete(dir, result, start.elapsed().as_secs_f64())
}

/// What a run's files need from its setup, taken before the loop consumes it: a run stepped by
/// a caller (Python) writes its directory through the same two halves as `floatsim run`.
pub struct RunPlan {
    /// The run's parameters (its `config.toml`).
    pub scenario: Scenario,
    /// The time series' columns.
    pub layout: crate::report::record::Layout,
    /// What the report calls the controller.
    pub stack: String,
    desired_px: [PixelPoint; 4],
    groups: Vec<JointGroup>,
    reported: Option<crate::robot::parts::Hinge>,
    torso_limit: f64,
}

impl RunPlan {
    /// The plan of `setup` with `source` in control (None: its own stack).
    pub fn of(setup: &Setup, source: Option<&dyn CommandSource>) -> Self {
        let hinges: Vec<String> = setup.robot.hinges.iter().map(|h| h.name.clone()).collect();
        let groups: Vec<JointGroup> = setup
            .robot
            .limbs()
            .into_iter()
            .map(|l| JointGroup::new(&l.root, &hinges, l.hinges))
            .collect();
        let mut layout = crate::report::record::Layout::of(setup);
        if let Some(s) = source {
            layout.levels = s.levels();
        }
        let reported = setup.robot.reported_joint().cloned();
        let torso_limit = reported
            .as_ref()
            .filter(|h| h.is_limited())
            .map_or(f64::NAN, |h| h.limit());
        RunPlan {
            scenario: setup.scenario.clone(),
            layout,
            stack: source.map_or_else(|| setup.stack.to_string(), |s| s.name()),
            desired_px: setup.goal.desired_px,
            groups,
            reported,
            torso_limit,
        }
    }

    /// The files written before the first tick: `config.toml` and `timeseries.md`.
    pub fn begin(&self, dir: &RunDir) -> Result<(), ExperimentError> {
        dir.write("config.toml", self.scenario.to_toml().as_bytes())?;
        dir.write("timeseries.md", COLUMNS_DOC.as_bytes())?;
        Ok(())
    }

    /// The files written after the loop (summary, timing, plots, frames, report), from its
    /// `result` and its `wall` time [s].
    pub fn complete(
        self,
        dir: &RunDir,
        result: RunResult,
        wall: f64,
    ) -> Result<Outcome, ExperimentError> {
        let RunPlan {
            scenario,
            stack,
            desired_px,
            groups,
            reported,
            torso_limit,
            ..
        } = self;
        let timing = Timing {
            wall_time_s: wall,
            realtime_factor: result.summary.sim_time_s / wall.max(1e-9),
            control_tick_us: result.control_ticks.stats(),
            max_control_tick_after_1s_us: result.slowest_tick_after_1s_us,
            breakdown: result.stages.breakdown(wall, result.summary.sim_time_s),
            controller_round_trip_us: result.round_trips.clone(),
        };
        let (figures, snapshots) = write_results(
            dir,
            &result,
            &desired_px,
            &stack,
            reported.as_ref().map(|h| h.name.as_str()),
            torso_limit,
            &groups,
            scenario.images,
            scenario.attitude_target_rotation(),
        )?;
        dir.write(
            "timing.json",
            (serde_json::to_string_pretty(&timing).expect("serializes") + "\n").as_bytes(),
        )?;
        let outcome = Outcome {
            summary: result.summary,
            timing,
            trace: result.trace,
            reported_joint: reported.map(|h| h.name),
            torso_limit,
            safety_distance_mm: scenario.sca_safety_distance * 1000.0,
            figures,
            snapshots,
            scenario,
        };
        let entries = [crate::report::page::Entry {
            name: &outcome.summary.stack,
            dir: "",
            outcome: Ok(&outcome),
        }];
        crate::report::page::write(
            dir.path(),
            &crate::report::page::Page {
                title: &format!("floatsim run: {}", outcome.summary.stack),
                entries: &entries,
                comparison: &[],
                notes: &[],
                provenance: &crate::report::provenance::Provenance::here(),
            },
        )?;
        Ok(outcome)
    }
}

#[allow(clippy::too_many_arguments)]
fn write_results(
    dir: &RunDir,
    r: &RunResult,
    desired: &[PixelPoint; 4],
    stack: &str,
    reported: Option<&str>,
    torso_limit: f64,
    groups: &[JointGroup],
    images: bool,
    attitude_target: Option<nalgebra::UnitQuaternion<f64>>,
) -> Result<(Vec<FigureInfo>, Vec<SnapshotFile>), ExperimentError> {
    dir.write("summary.json", summary_json(&r.summary).as_bytes())?;
    let figures = run_figures(
        dir.path(),
        &r.trace,
        stack,
        reported,
        torso_limit,
        groups,
        attitude_target,
    )?;
    write_manifest(dir.path(), &figures)?;
    let mut snapshots = Vec::new();
    if images {
        let mut snapshot = |file: String, caption: String, img: &image::RgbImage| {
            write_png(&dir.file(&file), &captioned(img, &caption))?;
            snapshots.push(SnapshotFile { file, caption });
            Ok::<_, ExperimentError>(())
        };
        for (name, snap) in [
            ("camera_start", &r.frames.first),
            ("camera_end", &r.frames.last),
        ] {
            if let Some(s) = snap {
                snapshot(
                    format!("{name}.png"),
                    format!(
                        "t = {:.2} s · on-board camera · green: detected, red: desired",
                        s.time
                    ),
                    &draw_features(&s.image, desired, s.detected.as_ref()),
                )?;
                // As rendered, for `floatsim features` and for re-rendering checks.
                write_png(&dir.file(&format!("{name}_raw.png")), &s.image)?;
            }
        }
        for (i, (t, img)) in r.frames.external.iter().enumerate() {
            snapshot(
                format!("external_{i}.png"),
                format!("t = {t:.2} s · {}", EXTERNAL_VIEW.describe()),
                img,
            )?;
        }
        write_gif(&dir.file("camera.gif"), &r.frames.animation, 5.0)?;
    }
    Ok((figures, snapshots))
}
