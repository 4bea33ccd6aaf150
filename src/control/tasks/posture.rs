//! PostureTask `P`: `J = I`, `v_r = q̇_d + λ (q_d ⊖ q)` with per-dof weights (paper Sect. III-A).

use nalgebra::{DMatrix, DVector};

use crate::control::task::{check_gain, check_weights, ParameterError, TaskTerm};
use crate::robot::configuration::Configuration;

/// Tracks a desired posture `q_d`; the base dofs may carry zero weight.
#[derive(Debug, Clone)]
pub struct PostureTask {
    target: Vec<f64>,
    gain: f64,
    weights: DVector<f64>,
    identity: DMatrix<f64>,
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
            identity: DMatrix::identity(nv, nv),
        })
    }

    /// The desired posture `q_d` (nq).
    pub fn target(&self) -> &[f64] {
        &self.target
    }

    /// `J = I` (nv × nv), `v_r = λ (q_d ⊖ q)` (the desired posture is constant, `q̇_d = 0`).
    pub fn terms(&self, cfg: &Configuration) -> TaskTerm {
        let error = cfg
            .difference(&self.target, cfg.qpos())
            .expect("target and q have the model's sizes (checked in new)");
        TaskTerm {
            jacobian: self.identity.clone(),
            reference: error * self.gain,
            weight: self.weights.clone(),
        }
    }
}
