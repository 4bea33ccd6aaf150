//! ControlStage: one tick of the command source on what the camera saw, a hold on a QP failure,
//! and the commanded joint positions sent to the position servos.

use crate::control::command_source::{CommandSource, TickInput, TickRecord};
use crate::control::error::ControlError;
use crate::mujoco::Data;
use crate::report::summary::SummaryBuilder;
use crate::robot::parts::Hinge;
use crate::timing::DurationHistogram;

/// The control stage of the loop.
pub struct ControlStage {
    source: Box<dyn CommandSource>,
    hinges: Vec<Hinge>,
    record: TickRecord,
    failing: bool,
    ticks: DurationHistogram,
    slowest_after_1s_us: f64,
}

impl ControlStage {
    /// Drives the servos of `hinges` (the physics model's) with `source`'s commanded posture.
    pub fn new(source: Box<dyn CommandSource>, hinges: Vec<Hinge>) -> Self {
        let levels = source.levels();
        ControlStage {
            source,
            hinges,
            record: TickRecord {
                status: vec!["-"; levels],
                task_error: vec![f64::NAN; levels],
                commanded_momentum: 0.0,
                momentum_residual: 0.0,
            },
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
        builder.summary.control_ticks += 1;
        let started = std::time::Instant::now();
        let stepped = self.source.tick(input, &mut self.record);
        // Wall-clock only: it goes to timing.json, never into the repeatable outputs.
        let us = started.elapsed().as_secs_f64() * 1e6;
        self.ticks.add(us);
        if input.t >= 1.0 {
            self.slowest_after_1s_us = self.slowest_after_1s_us.max(us);
        }
        match stepped {
            Ok(()) => {
                if self.failing {
                    builder.event(input.t, "QP solved again: control resumes".into());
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
                    builder.event(
                        input.t,
                        format!("QP failed at level {level}: {source}; holding"),
                    );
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

/// The norm of a 6-vector.
fn norm6(h: &[f64; 6]) -> f64 {
    h.iter().map(|x| x * x).sum::<f64>().sqrt()
}
