//! FrameTask: the pose of a named robot frame, `v_r = λ (p_d − p)` with the orientation error `log(R_d Rᵀ)`.

use nalgebra::{DVector, Isometry3};

use crate::control::task::{check_gain, check_weights, ParameterError, TaskTerm};
use crate::mujoco::MujocoError;
use crate::robot::configuration::{Axes, Configuration, FrameRef};

/// Drives a frame to a target pose in the world; rows (position [m], orientation [rad]).
#[derive(Debug, Clone)]
pub struct FrameTask {
    frame: FrameRef,
    target: Isometry3<f64>,
    gain: f64,
    weights: DVector<f64>,
}

impl FrameTask {
    /// `weights` has 6 entries (x y z, rx ry rz), gain λ [1/s].
    pub fn new(
        frame: FrameRef,
        target: Isometry3<f64>,
        gain: f64,
        weights: [f64; 6],
    ) -> Result<Self, ParameterError> {
        check_weights("FRAME", &weights, 6)?;
        Ok(FrameTask {
            frame,
            target,
            gain: check_gain("FRAME", gain)?,
            weights: DVector::from_row_slice(&weights),
        })
    }

    /// `J` = the frame's world Jacobian (6 × nv), `v_r = λ (p_d − p, log(R_d Rᵀ))`.
    pub fn terms(&self, cfg: &mut Configuration) -> Result<TaskTerm, MujocoError> {
        let pose = cfg.pose(self.frame);
        let dp = self.target.translation.vector - pose.translation.vector;
        let dr = (self.target.rotation * pose.rotation.inverse()).scaled_axis();
        let reference = DVector::from_row_slice(&[dp.x, dp.y, dp.z, dr.x, dr.y, dr.z]) * self.gain;
        Ok(TaskTerm {
            jacobian: cfg.jacobian(self.frame, Axes::World)?,
            reference,
            weight: self.weights.clone(),
        })
    }
}
