//! CenterOfMassTask `COM`: `J_com = A_lin(q) / m`, `v_r = λ (c_d − c)`: the robot's CoM toward a
//! point of the world. Floating with `CMC` the CoM cannot move (its linear momentum is kept), so
//! `COM` is for stacks without it, or feet held (`CONT`).

use serde::{Deserialize, Serialize};

use crate::control::context::{BuildContext, TickContext};
use crate::control::error::ControlError;
use crate::control::parameter::{check_gain, ParameterError};
use crate::control::settings::TaskParameters;
use crate::control::task::{Task, TaskTerm};
use crate::mujoco::BodyId;

/// `COM`'s parameters, `[task.COM]` in a run config.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CenterOfMassParameters {
    /// λ_COM [1/s].
    pub gain: f64,
    /// `c_d`, where the CoM goes (world frame) [m].
    pub target: Option<[f64; 3]>,
}

impl Default for CenterOfMassParameters {
    fn default() -> Self {
        CenterOfMassParameters {
            gain: 1.0,
            target: None,
        }
    }
}

impl TaskParameters for CenterOfMassParameters {
    const NAME: &'static str = "COM";
    fn validate(&self) -> Result<(), ParameterError> {
        check_gain("COM", self.gain)?;
        match self.target {
            Some(t) if t.iter().all(|v| v.is_finite()) => Ok(()),
            Some(t) => Err(ParameterError::Invalid {
                task: "COM",
                message: format!("[task.COM]: target {t:?} must be three finite numbers [m]"),
            }),
            None => Err(ParameterError::Invalid {
                task: "COM",
                message: "[task.COM]: target = [x, y, z] (world frame, m) is needed".into(),
            }),
        }
    }
}

/// The CoM of the robot's subtree toward `target`.
#[derive(Debug, Clone)]
pub struct CenterOfMassTask {
    root: BodyId,
    target: [f64; 3],
    gain: f64,
}

/// `COM` as the stack language builds it: the robot's CoM toward its parameters' target.
pub fn build(ctx: &BuildContext) -> Result<Box<dyn Task>, ControlError> {
    let p: CenterOfMassParameters = ctx.settings.tasks.parameters()?;
    Ok(Box::new(CenterOfMassTask {
        root: ctx.robot.base,
        target: p.target.expect("checked by validate"),
        gain: p.gain,
    }))
}

impl Task for CenterOfMassTask {
    fn rows(&self) -> usize {
        3
    }

    fn compute(
        &mut self,
        ctx: &mut TickContext,
        term: &mut TaskTerm,
    ) -> Result<bool, ControlError> {
        // A's linear rows are m · J_com: the tick's A serves, and nothing is allocated.
        let m = ctx.cfg.mass(self.root);
        let c = ctx.cfg.com(self.root);
        for r in 0..3 {
            for k in 0..term.jacobian.ncols() {
                term.jacobian[(r, k)] = ctx.centroidal_matrix[(r, k)] / m;
            }
            term.reference[r] = self.gain * (self.target[r] - c[r]);
            term.weight[r] = 1.0;
        }
        Ok(true)
    }
}
