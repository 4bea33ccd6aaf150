//! PostureTask `P`: `J = I`, `v_r = q̇_d + λ (q_d ⊖ q)` with per-dof weights (paper Sect. III-A).

use nalgebra::DVector;

use crate::control::context::{BuildContext, TickContext};
use crate::control::error::ControlError;
use crate::control::parameter::{check_gain, check_weights, ParameterError};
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

/// `P` as the stack language builds it: the posture target, gain and weights of the settings.
pub fn build(ctx: &BuildContext) -> Result<Box<dyn Task>, ControlError> {
    let s = ctx.settings;
    Ok(Box::new(PostureTask::new(
        s.posture_target.clone(),
        s.posture_gain,
        s.posture_weights.clone(),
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
        let reference = &ctx.observation.posture_reference;
        if reference.len() == self.target.len() {
            self.fill_toward(ctx.cfg, reference, term);
        } else {
            self.fill(ctx.cfg, term);
        }
        Ok(true)
    }
}
