//! SteppedRun: a run whose control ticks are stepped by a caller (Python's `Simulation`), one
//! command at a time, and whose directory is written at the end as `floatsim run` writes it.
//!
//! The loop is the same [`Cosim`] as `floatsim run`'s, cut at each control tick: the caller
//! looks at the tick's input, hands in a command, and the loop runs to the next control tick.
//! The time series streams into a staging directory, moved into the run directory at the end
//! (the directory is named only then).

use std::path::Path;
use std::time::Instant;

use crate::config::setup::Setup;
use crate::control::command_source::{CommandSource, TickInput};
use crate::engine::cosim::{Cosim, Observer, RunError};
use crate::engine::recorder::Recorder;
use crate::report::outcome::Outcome;
use crate::report::run_dir::RunDir;
use crate::runs::caller::{CallerSource, Handed, Slot};
use crate::runs::experiment::{ExperimentError, RunPlan};

/// A run that watches nothing between ticks: the caller sees every control tick anyway.
struct Unobserved;

impl Observer for Unobserved {}

/// A run in progress, stopped at a control tick (or over).
pub struct SteppedRun {
    cosim: Cosim,
    plan: RunPlan,
    slot: Slot,
    staging: tempfile::TempDir,
    started: Instant,
    over: bool,
}

impl SteppedRun {
    /// The run of `setup` with the caller in control, reported as `name` with `levels` status
    /// columns; stopped at its first control tick (t = 0).
    pub fn new(setup: Setup, name: String, levels: usize) -> Result<Self, ExperimentError> {
        let (source, slot) = CallerSource::new(&setup, name, levels)?;
        let plan = RunPlan::of(&setup, Some(&source as &dyn CommandSource));
        let staging = tempfile::Builder::new()
            .prefix("floatsim-stepped-")
            .tempdir()
            .map_err(|source| crate::report::atomic::WriteError {
                path: std::env::temp_dir(),
                source,
            })?;
        let recorder = Recorder::to_file(&staging.path().join("timeseries.csv"), &plan.layout)?;
        let mut cosim = Cosim::with_source(setup, Some(Box::new(source)), recorder)?;
        let started = Instant::now();
        let over = !cosim.sense(false, &mut Unobserved)?;
        Ok(SteppedRun {
            cosim,
            plan,
            slot,
            staging,
            started,
            over,
        })
    }

    /// What the controller sees at this control tick.
    pub fn input(&self) -> TickInput<'_> {
        self.cosim.input()
    }

    /// The loop itself (physics state, commanded configuration, summary so far).
    pub fn cosim(&self) -> &Cosim {
        &self.cosim
    }

    /// Whether the run is over: its duration ran out, or the physics or the controller stopped
    /// it (the reason is in the summary's `stopped_early`).
    pub fn is_over(&self) -> bool {
        self.over
    }

    /// What the run is reported as and its columns.
    pub fn plan(&self) -> &RunPlan {
        &self.plan
    }

    /// Hands `command` to this control tick and runs to the next one (or to the end).
    pub fn step(&mut self, command: Handed) -> Result<(), RunError> {
        if self.over {
            return Ok(());
        }
        *self.slot.borrow_mut() = Some(command);
        let mut going = self.cosim.act(&mut Unobserved)?;
        while going {
            going = self.cosim.sense(false, &mut Unobserved)?;
            if !going || self.cosim.at_control_tick() {
                break;
            }
            going = self.cosim.act(&mut Unobserved)?;
        }
        self.over = !going;
        Ok(())
    }

    /// The directory a run named `name` writes: `out` (new or empty), or the next free
    /// `runs/<name>-NNN`, claimed (made before [`SteppedRun::finish`], so that a bad `out`
    /// leaves the run going).
    pub fn directory(&self, out: Option<&Path>) -> Result<RunDir, ExperimentError> {
        Ok(match out {
            Some(p) => RunDir::create(p)?,
            None => RunDir::next_free(
                Path::new("runs"),
                &crate::report::run_dir::slug(&self.plan.stack),
            )?,
        })
    }

    /// Ends the run and writes `dir` (from [`SteppedRun::directory`]): the same files as
    /// `floatsim run`. A run ended before its duration is marked `"interrupted": true`, as a
    /// run stopped by a signal.
    pub fn finish(self, dir: &RunDir) -> Result<Outcome, ExperimentError> {
        let written = self.write(dir);
        dir.release();
        written
    }

    fn write(self, dir: &RunDir) -> Result<Outcome, ExperimentError> {
        let SteppedRun {
            mut cosim,
            plan,
            staging,
            started,
            over,
            ..
        } = self;
        if !over {
            // The last row, as at a signal.
            cosim.sense(true, &mut Unobserved)?;
        }
        let result = cosim.finish()?;
        let staged = staging.path().join("timeseries.csv");
        let target = dir.file("timeseries.csv");
        if std::fs::rename(&staged, &target).is_err() {
            // Another file system: copy through a temporary name, so the file appears whole.
            let bytes =
                std::fs::read(&staged).map_err(|source| crate::report::atomic::WriteError {
                    path: staged.clone(),
                    source,
                })?;
            crate::report::atomic::write_atomic(&target, &bytes)?;
        }
        plan.begin(dir)?;
        plan.complete(dir, result, started.elapsed().as_secs_f64())
    }
}
