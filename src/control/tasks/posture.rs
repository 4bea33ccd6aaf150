//! PostureTask `P`: `J = I`, `v_r = q̇_d + λ (q_d ⊖ q)` with per-dof weights (paper Sect. III-A).

use nalgebra::DVector;
use serde::{Deserialize, Serialize};

use crate::control::context::{BuildContext, TickContext};
use crate::control::error::ControlError;
use crate::control::parameter::{check_gain, check_weights, ParameterError};
use crate::control::settings::TaskParameters;
use crate::control::task::{Task, TaskTerm};
use crate::robot::configuration::Configuration;

/// Tracks a desired posture `q_d`; the base dofs may carry zero weight.
#[derive(Debug, Clone)]
pub struct PostureTask {
    target: Vec<f64>,
    gain: f64,
    weights: DVector<f64>,
    nv: usize,
}

/// `P`'s parameters: `[task.P]`, or the run config's `posture_gain` and `posture_weight_*`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PostureParameters {
    /// λ_P [1/s].
    pub gain: f64,
    /// The weight of the six base dofs.
    pub weight_base: f64,
    /// The weight of the reported joint (COMAN: the torso yaw).
    pub weight_torso_yaw: f64,
    /// The weight of every other joint.
    pub weight_joints: f64,
}

impl Default for PostureParameters {
    /// The reference implementation's (see the calibration notes).
    fn default() -> Self {
        PostureParameters {
            gain: 0.1,
            weight_base: 0.0,
            weight_torso_yaw: 100.0,
            weight_joints: 1.0,
        }
    }
}

impl TaskParameters for PostureParameters {
    const NAME: &'static str = "P";
}

/// `P` as the stack language builds it: toward the initial posture, with its gain and its
/// weights per dof.
pub fn build(ctx: &BuildContext) -> Result<Box<dyn Task>, ControlError> {
    let p: PostureParameters = ctx.settings.tasks.parameters()?;
    let robot = ctx.robot;
    let mut weights = vec![p.weight_joints; ctx.model.nv()];
    for w in &mut weights[robot.base_dof..robot.base_dof + 6] {
        *w = p.weight_base;
    }
    // The torso yaw's weight goes to the reported joint (COMAN: the torso yaw).
    if let Some(h) = robot.reported_joint() {
        weights[h.dof] = p.weight_torso_yaw;
    }
    Ok(Box::new(PostureTask::new(
        ctx.settings.scene.initial_posture.clone(),
        p.gain,
        weights,
        ctx.model.nq(),
        ctx.model.nv(),
    )?))
}

impl PostureTask {
    /// `target` (nq), gain λ [1/s] ≥ 0, `weights` (nv) ≥ 0.
    pub fn new(
        target: Vec<f64>,
        gain: f64,
        weights: Vec<f64>,
        nq: usize,
        nv: usize,
    ) -> Result<Self, ParameterError> {
        if target.len() != nq {
            return Err(ParameterError::Size {
                task: "P",
                what: "target posture",
                got: target.len(),
                expected: nq,
            });
        }
        if let Some(i) = target.iter().position(|v| !v.is_finite()) {
            return Err(ParameterError::Invalid {
                task: "P",
                message: format!("target posture entry {i} is not finite"),
            });
        }
        check_weights("P", &weights, nv)?;
        Ok(PostureTask {
            target,
            gain: check_gain("P", gain)?,
            weights: DVector::from_vec(weights),
            nv,
        })
    }

    /// The desired posture `q_d` (nq).
    pub fn target(&self) -> &[f64] {
        &self.target
    }

    /// `J = I` (nv × nv), `v_r = λ (q_d ⊖ q)` (the desired posture is constant, `q̇_d = 0`).
    pub fn terms(&self, cfg: &Configuration) -> TaskTerm {
        let mut term = self.allocate(self.nv);
        self.fill(cfg, &mut term);
        term
    }

    fn fill(&self, cfg: &Configuration, term: &mut TaskTerm) {
        self.fill_toward(cfg, &self.target, term);
    }

    fn fill_toward(&self, cfg: &Configuration, target: &[f64], term: &mut TaskTerm) {
        cfg.model()
            .differentiate_pos(term.reference.as_mut_slice(), 1.0, cfg.qpos(), target)
            .expect("target and q have the model's sizes (checked in new)");
        term.reference *= self.gain;
        term.weight.copy_from(&self.weights);
    }
}

impl Task for PostureTask {
    fn rows(&self) -> usize {
        self.nv
    }

    fn allocate(&self, nv: usize) -> TaskTerm {
        let mut term = TaskTerm::zeros(self.nv, nv);
        term.jacobian.fill_with_identity();
        term
    }

    fn compute(
        &mut self,
        ctx: &mut TickContext,
        term: &mut TaskTerm,
    ) -> Result<bool, ControlError> {
        match ctx.supervision.reference("P") {
            Some(r) if r.len() == self.target.len() => self.fill_toward(ctx.cfg, r, term),
            _ => self.fill(ctx.cfg, term),
        }
        Ok(true)
    }
}
