//! ControlStage: one tick of the command source on what the camera saw, a hold on a QP failure,
//! and the commanded joint positions sent to the position servos.

use crate::control::command_source::{CommandSource, TickInput, TickRecord};
use crate::control::error::ControlError;
use crate::engine::ground_truth::Commanded;
use crate::mujoco::Data;
use crate::report::summary::SummaryBuilder;
use crate::robot::parts::Hinge;
use crate::timing::DurationHistogram;

/// The control stage of the loop.
pub struct ControlStage {
    source: Box<dyn CommandSource>,
    hinges: Vec<Hinge>,
    /// What the last applied tick reported, and what the source fills at the next.
    record: TickRecord,
    pending: TickRecord,
    failing: bool,
    ticks: DurationHistogram,
    slowest_after_1s_us: f64,
}

impl ControlStage {
    /// Drives the servos of `hinges` (the physics model's) with `source`'s commanded posture.
    pub fn new(source: Box<dyn CommandSource>, hinges: Vec<Hinge>) -> Self {
        let levels = source.levels();
        let record = TickRecord {
            status: vec!["-"; levels],
            task_error: vec![f64::NAN; levels],
            commanded_momentum: 0.0,
            momentum_residual: 0.0,
        };
        ControlStage {
            source,
            hinges,
            pending: record.clone(),
            record,
            failing: false,
            ticks: DurationHistogram::default(),
            slowest_after_1s_us: 0.0,
        }
    }

    /// The command source (its commanded configuration).
    pub fn source(&self) -> &dyn CommandSource {
        self.source.as_ref()
    }

    /// How each level was solved at the last tick.
    pub fn status(&self) -> &[&'static str] {
        &self.record.status
    }

    /// Each level's task error at the last command (NaN for an empty level and after a hold).
    pub fn task_error(&self) -> &[f64] {
        &self.record.task_error
    }

    /// ‖A q̇*‖ of the last command (0 after a hold).
    pub fn commanded_momentum(&self) -> f64 {
        self.record.commanded_momentum
    }

    /// ‖A q̇* − h₀‖ of the last command (‖h₀‖ after a hold: holding still drops h₀).
    pub fn momentum_residual(&self) -> f64 {
        self.record.momentum_residual
    }

    /// One tick: command and integrate, or hold on a QP failure (the commanded posture stays);
    /// then the commanded joint positions go to the servos' `ctrl`. Any other error of the
    /// source ends the run: it is returned.
    pub fn tick(
        &mut self,
        input: &TickInput<'_>,
        physics: &mut Data,
        builder: &mut SummaryBuilder,
    ) -> Result<(), ControlError> {
        let command = self.command(input);
        self.apply(command, physics, builder)
    }

    /// The source's command for `input`, not yet applied: the source has moved its commanded
    /// configuration, but the servos, the summary and [`ControlStage::status`] still show the
    /// last applied tick (so that a tick computed ahead, while the physics steps, changes
    /// nothing until its own tick comes).
    pub fn command(&mut self, input: &TickInput<'_>) -> TickCommand {
        // A source that fills only part of the record leaves the rest as last applied.
        self.pending.clone_from(&self.record);
        let started = std::time::Instant::now();
        let stepped = self.source.tick(input, &mut self.pending);
        // Wall-clock only: it goes to timing.json, never into the repeatable outputs.
        TickCommand {
            t: input.t,
            stepped,
            us: started.elapsed().as_secs_f64() * 1e6,
        }
    }

    /// Applies `command` (from [`ControlStage::command`]): the summary counts it, a QP failure
    /// holds, and the commanded joint positions go to the servos' `ctrl`.
    pub fn apply(
        &mut self,
        command: TickCommand,
        physics: &mut Data,
        builder: &mut SummaryBuilder,
    ) -> Result<(), ControlError> {
        let TickCommand { t, stepped, us } = command;
        std::mem::swap(&mut self.record, &mut self.pending);
        builder.summary.control_ticks += 1;
        self.ticks.add(us);
        if t >= 1.0 {
            self.slowest_after_1s_us = self.slowest_after_1s_us.max(us);
        }
        match stepped {
            Ok(()) => {
                if self.failing {
                    builder.event(t, "QP solved again: control resumes".into());
                    self.failing = false;
                }
                SummaryBuilder::max(
                    &mut builder.summary.max_commanded_momentum,
                    self.record.commanded_momentum,
                );
                SummaryBuilder::max(
                    &mut builder.summary.max_commanded_momentum_residual,
                    self.record.momentum_residual,
                );
            }
            Err(ControlError::Qp { level, source }) => {
                // Hold: zero velocity this tick (the commanded posture stays), log, go on.
                builder.summary.qp_failures += 1;
                // One event per streak of failures (all of them are counted).
                if !self.failing {
                    builder.event(t, format!("QP failed at level {level}: {source}; holding"));
                }
                self.failing = true;
                self.record.status.fill("hold");
                self.record.task_error.fill(f64::NAN);
                self.record.commanded_momentum = 0.0;
                self.record.momentum_residual = norm6(&self.source.initial_momentum());
            }
            Err(other) => return Err(other),
        }
        let q = self.source.configuration().qpos();
        let ctrl = physics.ctrl_mut();
        for h in &self.hinges {
            ctrl[h.actuator] = q[h.qpos];
        }
        Ok(())
    }

    /// Ends the source (a client process is waited for), and hands over the wall times of the
    /// ticks [µs], the slowest after the first simulated second, and the source's round trips.
    pub fn finish(mut self) -> (DurationHistogram, f64, Option<crate::timing::TickStats>) {
        self.source.finish();
        let trips = self.source.round_trips();
        (self.ticks, self.slowest_after_1s_us, trips)
    }
}

/// A control tick's command computed during the physics step before it, with what the ground
/// truth compares of the commanded configuration before that command moved it.
pub struct Ahead {
    /// The tick it is for.
    pub tick: u64,
    /// What the ground truth compares of the commanded configuration before it.
    pub commanded: Commanded,
    /// The commanded joint positions then (nq), for a last row.
    pub qpos: Vec<f64>,
    /// The command.
    pub command: TickCommand,
    /// MuJoCo's warnings during that command, reported when they would have been.
    pub warnings: Vec<String>,
}

/// A tick's command, computed by [`ControlStage::command`] and not yet applied.
pub struct TickCommand {
    t: f64,
    stepped: Result<(), ControlError>,
    /// The source's wall time [µs].
    us: f64,
}

impl TickCommand {
    /// The source's wall time [s].
    pub fn seconds(&self) -> f64 {
        self.us * 1e-6
    }
}

/// The norm of a 6-vector.
fn norm6(h: &[f64; 6]) -> f64 {
    h.iter().map(|x| x * x).sum::<f64>().sqrt()
}
