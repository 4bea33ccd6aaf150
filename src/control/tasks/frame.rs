//! FrameTask: the pose of a named robot frame, `v_r = λ (p_d − p)` with the orientation error `log(R_d Rᵀ)`.

use nalgebra::{DVector, Isometry3};

use crate::control::context::TickContext;
use crate::control::error::ControlError;
use crate::control::parameter::{check_gain, check_weights, ParameterError};
use crate::control::task::{Task, TaskTerm};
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

impl Task for FrameTask {
    fn rows(&self) -> usize {
        6
    }

    fn compute(
        &mut self,
        ctx: &mut TickContext,
        term: &mut TaskTerm,
    ) -> Result<bool, ControlError> {
        *term = self.terms(ctx.cfg)?;
        Ok(true)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::cascade::Ihqp;
    use crate::mujoco::Model;
    use std::sync::Arc;

    const ARM: &str = r#"<mujoco><compiler angle="radian"/><worldbody>
      <body name="l1"><joint name="j1" axis="0 0 1"/><inertial pos="0.1 0 0" mass="1" diaginertia="0.01 0.01 0.01"/>
        <body name="l2" pos="0.3 0 0"><joint name="j2" axis="0 1 0"/><inertial pos="0.1 0 0" mass="1" diaginertia="0.01 0.01 0.01"/>
          <body name="l3" pos="0.3 0 0"><joint name="j3" axis="1 0 0"/><inertial pos="0.1 0 0" mass="1" diaginertia="0.01 0.01 0.01"/>
            <site name="tip" pos="0.2 0 0"/></body></body></body></worldbody></mujoco>"#;

    #[test]
    fn rejects_a_negative_gain_and_weights_of_the_wrong_sign() {
        let model = Model::from_xml_string(ARM).unwrap();
        let frame = FrameRef::Site(model.site("tip").unwrap());
        assert!(FrameTask::new(frame, Isometry3::identity(), -1.0, [1.0; 6]).is_err());
        assert!(FrameTask::new(
            frame,
            Isometry3::identity(),
            1.0,
            [1.0, 1.0, -1.0, 1.0, 1.0, 1.0]
        )
        .is_err());
    }

    #[test]
    fn the_frame_converges_to_a_reachable_target_pose() {
        let model = Arc::new(Model::from_xml_string(ARM).unwrap());
        let frame = FrameRef::Site(model.site("tip").unwrap());
        // A target made by the arm itself, so it is reachable exactly.
        let q_goal = [0.4, -0.3, 0.2];
        let target = Configuration::new(model.clone(), &q_goal)
            .unwrap()
            .pose(frame);
        let task = FrameTask::new(frame, target, 5.0, [1.0; 6]).unwrap();
        let mut cfg = Configuration::new(model.clone(), &[0.0, 0.0, 0.0]).unwrap();
        let solver = Ihqp::new(1e-6);
        for _ in 0..400 {
            let term = task.terms(&mut cfg).unwrap();
            let qdot = solver.solve(3, &[vec![term]], &[]).unwrap().qdot;
            cfg.integrate(qdot.as_slice(), 0.01).unwrap();
        }
        let pose = cfg.pose(frame);
        assert!((pose.translation.vector - target.translation.vector).norm() < 1e-6);
        assert!(pose.rotation.angle_to(&target.rotation) < 1e-6);
    }
}
