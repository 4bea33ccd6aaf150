//! CommandSource: what turns a control tick's observation into the commanded posture — floatsim's
//! own stack ([`Controller`]) or a user's controller ([`crate::control::user::UserController`]).

use image::RgbImage;

use crate::control::context::Observation;
use crate::control::controller::Controller;
use crate::control::error::ControlError;
use crate::control::qp::{QpStatus, SolvePath};
use crate::robot::configuration::Configuration;
use crate::robot::parts::Robot;
use crate::vision::pixel::PixelPoint;

/// The last camera frame the controller may look at.
#[derive(Debug, Clone, Copy)]
pub struct Frame<'a> {
    /// When it was rendered [s].
    pub time: f64,
    /// The image, RGB, row-major from the top row (as `floatsim features` reads it).
    pub image: &'a RgbImage,
}

/// What a command source sees at one control tick.
#[derive(Debug, Clone, Copy)]
pub struct TickInput<'a> {
    /// Simulated time [s].
    pub t: f64,
    /// Joint encoders: the hinges' positions [rad], in hinge order (n).
    pub q: &'a [f64],
    /// The hinges' velocities [rad/s] (n).
    pub qdot: &'a [f64],
    /// The four features that reached the controller [px] (None while they are lost).
    pub features_px: Option<[PixelPoint; 4]>,
    /// The desired features `s_d` [px].
    pub desired_px: &'a [PixelPoint; 4],
    /// The last camera frame, if one was rendered.
    pub frame: Option<Frame<'a>>,
    /// What floatsim's own stack reads: the features normalized with their depths, and a
    /// guide's inputs.
    pub observation: &'a Observation,
}

/// What a source reports about its last tick, for `timeseries.csv` and the summary.
#[derive(Debug, Clone)]
pub struct TickRecord {
    /// How each level was solved (`fast`, `clarabel`, …; `external` for a user's controller).
    pub status: Vec<&'static str>,
    /// Each level's task error at the command (NaN when not known).
    pub task_error: Vec<f64>,
    /// ‖A q̇‖ of the command on the controller's model.
    pub commanded_momentum: f64,
    /// ‖A q̇ − h₀‖ of the command on the controller's model (the CMC residual).
    pub momentum_residual: f64,
}

/// A controller in the loop: at every control tick it commands a motion, which it integrates
/// into its commanded configuration `q` (on the controller's model); the servos track `q`'s
/// joints, and the ground truth compares `q` with MuJoCo.
pub trait CommandSource {
    /// What the summary and the report call it: the stack expression, or the user's controller.
    fn name(&self) -> String;
    /// How many status and task-error columns it reports (the stack's levels).
    fn levels(&self) -> usize;
    /// The commanded configuration.
    fn configuration(&self) -> &Configuration;
    /// The robot in the controller's model.
    fn robot(&self) -> &Robot;
    /// h₀, the momentum the source keeps (linear, angular about the CoM): the measured state
    /// at t = 0 through the controller's own `A(q₀)`.
    fn initial_momentum(&self) -> [f64; 6];
    /// One tick: command, integrate, and fill `record`. A [`ControlError::Qp`] holds the
    /// commanded posture for this tick; any other error ends the run.
    fn tick(&mut self, input: &TickInput<'_>, record: &mut TickRecord) -> Result<(), ControlError>;
    /// Called once when the run ends (a client process is told so and waited for).
    fn finish(&mut self) {}
    /// Files it leaves in the run directory when the run ends: (name, contents) — a
    /// supervisor's record.
    fn files(&self) -> Vec<(&'static str, String)> {
        Vec::new()
    }
    /// How the controller's parts read their inputs where that differs from their parameters
    /// alone (the summary's `controller_notes`).
    fn notes(&self) -> Vec<String> {
        Vec::new()
    }
    /// Wall times of the round trips to an external controller [µs], if it has any.
    fn round_trips(&self) -> Option<crate::timing::TickStats> {
        None
    }
    /// Whether it reads the camera's frames ([`TickInput::frame`]), not only the features: a
    /// disturbed frame is then made whole at every camera frame, for it.
    fn reads_frames(&self) -> bool {
        false
    }
}

/// How a level's last solve is named in `timeseries.csv`.
fn status_word(path: SolvePath, status: QpStatus) -> &'static str {
    match (path, status) {
        (SolvePath::FastPath, _) => "fast",
        (SolvePath::ActiveSet, _) => "active-set",
        (SolvePath::Clarabel, QpStatus::Solved) => "clarabel",
        (SolvePath::Clarabel, QpStatus::AlmostSolved) => "clarabel-almost",
    }
}

impl CommandSource for Controller {
    fn name(&self) -> String {
        self.stack().to_string()
    }

    fn levels(&self) -> usize {
        self.stack().levels.len()
    }

    fn configuration(&self) -> &Configuration {
        Controller::configuration(self)
    }

    fn robot(&self) -> &Robot {
        Controller::robot(self)
    }

    fn initial_momentum(&self) -> [f64; 6] {
        Controller::initial_momentum(self)
    }

    fn notes(&self) -> Vec<String> {
        Controller::notes(self)
    }

    fn files(&self) -> Vec<(&'static str, String)> {
        self.supervisor().map_or_else(Vec::new, |s| s.files())
    }

    fn tick(&mut self, input: &TickInput<'_>, record: &mut TickRecord) -> Result<(), ControlError> {
        self.supervise(input.t, input.observation)?;
        let cmd = self.step(input.observation)?;
        for (word, report) in record.status.iter_mut().zip(&cmd.levels) {
            *word = report
                .as_ref()
                .map_or("-", |r| status_word(r.path, r.status));
        }
        record.task_error.copy_from_slice(&cmd.task_error);
        record.commanded_momentum = cmd.momentum.norm();
        record.momentum_residual = cmd.momentum_residual;
        Ok(())
    }
}
