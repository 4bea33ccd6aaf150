//! ControlStage: one controller tick on what the camera saw, a hold on a QP failure, and the
//! commanded joint positions sent to the position servos.

use crate::control::context::Observation;
use crate::control::controller::Controller;
use crate::control::error::ControlError;
use crate::control::qp::{QpStatus, SolvePath};
use crate::mujoco::Data;
use crate::report::summary::SummaryBuilder;
use crate::robot::parts::Hinge;
use crate::sim::timing::DurationHistogram;

/// How a level's last solve is named in `timeseries.csv`.
fn status_word(path: SolvePath, status: QpStatus) -> &'static str {
    match (path, status) {
        (SolvePath::FastPath, _) => "fast",
        (SolvePath::ActiveSet, _) => "active-set",
        (SolvePath::Clarabel, QpStatus::Solved) => "clarabel",
        (SolvePath::Clarabel, QpStatus::AlmostSolved) => "clarabel-almost",
    }
}

/// The control stage of the loop.
pub struct ControlStage {
    controller: Controller,
    hinges: Vec<Hinge>,
    status: Vec<&'static str>,
    task_error: Vec<f64>,
    failing: bool,
    commanded_momentum: f64,
    momentum_residual: f64,
    ticks: DurationHistogram,
    slowest_after_1s_us: f64,
}

impl ControlStage {
    /// Drives the servos of `hinges` (the physics model's) with `controller`'s commanded posture.
    pub fn new(controller: Controller, hinges: Vec<Hinge>) -> Self {
        let levels = controller.stack().levels.len();
        ControlStage {
            controller,
            hinges,
            status: vec!["-"; levels],
            task_error: vec![f64::NAN; levels],
            failing: false,
            commanded_momentum: 0.0,
            momentum_residual: 0.0,
            ticks: DurationHistogram::default(),
            slowest_after_1s_us: 0.0,
        }
    }

    /// The controller (its commanded configuration).
    pub fn controller(&self) -> &Controller {
        &self.controller
    }

    /// How each level was solved at the last tick.
    pub fn status(&self) -> &[&'static str] {
        &self.status
    }

    /// Each level's task error at the last command (NaN for an empty level and after a hold).
    pub fn task_error(&self) -> &[f64] {
        &self.task_error
    }

    /// ‖A q̇*‖ of the last command (0 after a hold).
    pub fn commanded_momentum(&self) -> f64 {
        self.commanded_momentum
    }

    /// ‖A q̇* − h₀‖ of the last command (‖h₀‖ after a hold: holding still drops h₀).
    pub fn momentum_residual(&self) -> f64 {
        self.momentum_residual
    }

    /// One tick at time `t`: solve and integrate, or hold on a QP failure (the commanded
    /// posture stays); then the commanded joint positions go to the servos' `ctrl`.
    /// Any other controller error ends the run: it is returned.
    pub fn tick(
        &mut self,
        t: f64,
        observation: &Observation,
        physics: &mut Data,
        builder: &mut SummaryBuilder,
    ) -> Result<(), ControlError> {
        builder.summary.control_ticks += 1;
        let started = std::time::Instant::now();
        let stepped = self.controller.step(observation);
        // Wall-clock only: it goes to timing.json, never into the repeatable outputs.
        let us = started.elapsed().as_secs_f64() * 1e6;
        self.ticks.add(us);
        if t >= 1.0 {
            self.slowest_after_1s_us = self.slowest_after_1s_us.max(us);
        }
        match stepped {
            Ok(cmd) => {
                for (word, report) in self.status.iter_mut().zip(&cmd.levels) {
                    *word = report
                        .as_ref()
                        .map_or("-", |r| status_word(r.path, r.status));
                }
                self.task_error.copy_from_slice(&cmd.task_error);
                if self.failing {
                    builder.event(t, "QP solved again: control resumes".into());
                    self.failing = false;
                }
                self.commanded_momentum = cmd.momentum.norm();
                self.momentum_residual = cmd.momentum_residual;
                SummaryBuilder::max(
                    &mut builder.summary.max_commanded_momentum,
                    self.commanded_momentum,
                );
                SummaryBuilder::max(
                    &mut builder.summary.max_commanded_momentum_residual,
                    self.momentum_residual,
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
                self.status.fill("hold");
                self.task_error.fill(f64::NAN);
                self.commanded_momentum = 0.0;
                self.momentum_residual = self.controller.initial_momentum_norm();
            }
            Err(other) => return Err(other),
        }
        let q = self.controller.configuration().qpos();
        let ctrl = physics.ctrl_mut();
        for h in &self.hinges {
            ctrl[h.actuator] = q[h.qpos];
        }
        Ok(())
    }

    /// The wall times of the ticks [µs], and the slowest after the first simulated second.
    pub fn into_ticks(self) -> (DurationHistogram, f64) {
        (self.ticks, self.slowest_after_1s_us)
    }
}
