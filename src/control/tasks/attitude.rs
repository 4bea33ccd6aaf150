//! AttitudeTask `ATT`: the base's orientation toward a target attitude, `ω_r = λ log(R_d Rᵀ)`
//! (world frame), with the base's rotational Jacobian. Under CMC the base cannot be steered
//! directly (the angular part of CMC is nonholonomic), so `ATT` alone turns the robot only as
//! far as its joints reach; `floatsim reorient` turns it with cyclic motions first.

use nalgebra::{DVector, UnitQuaternion};

use crate::control::context::{BuildContext, TickContext};
use crate::control::error::ControlError;
use crate::control::parameter::{check_gain, ParameterError};
use crate::control::task::{Task, TaskTerm};
use crate::robot::configuration::{Axes, Configuration, FrameRef};

/// Drives the base's orientation to a target; 3 rows (world rx ry rz).
#[derive(Debug, Clone)]
pub struct AttitudeTask {
    frame: FrameRef,
    target: UnitQuaternion<f64>,
    gain: f64,
    weight: f64,
}

/// `ATT`'s parameters: `[task.ATT]`, or the run config's `attitude_target` and `attitude_gain`.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct AttitudeParameters {
    /// The base attitude to reach (w x y z, world frame).
    pub target: Option<[f64; 4]>,
    /// λ_ATT [1/s].
    pub gain: f64,
}

impl Default for AttitudeParameters {
    fn default() -> Self {
        AttitudeParameters {
            target: None,
            gain: 0.5,
        }
    }
}

impl crate::control::settings::TaskParameters for AttitudeParameters {
    const NAME: &'static str = "ATT";
}

/// `ATT` as the stack language builds it: the base toward its parameters' target.
pub fn build(ctx: &BuildContext) -> Result<Box<dyn Task>, ControlError> {
    let p: AttitudeParameters = ctx.settings.tasks.parameters()?;
    let Some(q) = p.target.map(|q| crate::robot::frames::quat_wxyz(&q)) else {
        return Err(ParameterError::Invalid {
            task: "ATT",
            message: "no attitude target: ATT needs one (floatsim reorient sets it)".into(),
        }
        .into());
    };
    Ok(Box::new(AttitudeTask::new(
        FrameRef::Body(ctx.robot.base),
        q,
        p.gain,
        1.0,
    )?))
}

impl AttitudeTask {
    /// The orientation of `frame` toward `target` with gain λ [1/s] and weight `weight`.
    pub fn new(
        frame: FrameRef,
        target: UnitQuaternion<f64>,
        gain: f64,
        weight: f64,
    ) -> Result<Self, ParameterError> {
        if !(weight.is_finite() && weight >= 0.0) {
            return Err(ParameterError::Invalid {
                task: "ATT",
                message: format!("weight {weight} must be ≥ 0"),
            });
        }
        Ok(AttitudeTask {
            frame,
            target,
            gain: check_gain("ATT", gain)?,
            weight,
        })
    }

    /// The remaining rotation `log(R_d Rᵀ)` (world frame, axis × angle [rad]).
    pub fn error(&self, cfg: &Configuration) -> nalgebra::Vector3<f64> {
        (self.target * cfg.pose(self.frame).rotation.inverse()).scaled_axis()
    }

    /// `J` = the frame's rotational world Jacobian (3 × nv), `v_r = λ log(R_d Rᵀ)`.
    pub fn terms(&self, cfg: &mut Configuration) -> Result<TaskTerm, ControlError> {
        self.terms_toward(cfg, &self.target)
    }

    /// [`AttitudeTask::terms`] toward `target` instead of its own.
    fn terms_toward(
        &self,
        cfg: &mut Configuration,
        target: &UnitQuaternion<f64>,
    ) -> Result<TaskTerm, ControlError> {
        let e = (target * cfg.pose(self.frame).rotation.inverse()).scaled_axis() * self.gain;
        let j = cfg.jacobian(self.frame, Axes::World)?;
        Ok(TaskTerm {
            jacobian: j.rows(3, 3).into_owned(),
            reference: DVector::from_row_slice(&[e.x, e.y, e.z]),
            weight: DVector::from_element(3, self.weight),
        })
    }
}

impl Task for AttitudeTask {
    fn rows(&self) -> usize {
        3
    }

    fn compute(
        &mut self,
        ctx: &mut TickContext,
        term: &mut TaskTerm,
    ) -> Result<bool, ControlError> {
        if !ctx.supervision.is_active("ATT") {
            return Ok(false);
        }
        // A supervisor may feed the target (w x y z): a reorientation corrects it by what the
        // controller's model has drifted from the measured attitude.
        *term = match ctx.supervision.reference("ATT") {
            Some(q) if q.len() == 4 => {
                self.terms_toward(ctx.cfg, &crate::robot::frames::quat_wxyz(q))?
            }
            _ => self.terms(ctx.cfg)?,
        };
        Ok(true)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::robot::parts::Robot;

    #[test]
    fn the_jacobian_matches_finite_differences_of_the_base_orientation() {
        let model = crate::scene::SceneSource::Cabin.load().unwrap();
        let robot = Robot::coman(model.clone()).unwrap();
        let mut q = robot.initial_qpos();
        // A turned, tilted base and bent joints.
        let tilt = UnitQuaternion::from_euler_angles(0.3, -0.2, 0.9);
        q[3..7].copy_from_slice(&[tilt.w, tilt.i, tilt.j, tilt.k]);
        for h in &robot.hinges {
            q[h.qpos] = 0.5 * (h.span().0 + h.span().1) + 0.1;
        }
        let mut cfg = Configuration::new(model.clone(), &q).unwrap();
        let task = AttitudeTask::new(
            FrameRef::Body(robot.base),
            UnitQuaternion::identity(),
            1.0,
            1.0,
        )
        .unwrap();
        let j = task.terms(&mut cfg).unwrap().jacobian;
        let r0 = cfg.pose(FrameRef::Body(robot.base)).rotation;
        let h = 1e-7;
        for k in 0..model.nv() {
            let mut v = vec![0.0; model.nv()];
            v[k] = 1.0;
            let mut moved = Configuration::new(model.clone(), &q).unwrap();
            moved.integrate(&v, h).unwrap();
            let r1 = moved.pose(FrameRef::Body(robot.base)).rotation;
            // World angular velocity: log(R1 R0ᵀ) / h.
            let w = (r1 * r0.inverse()).scaled_axis() / h;
            for i in 0..3 {
                assert!(
                    (j[(i, k)] - w[i]).abs() < 1e-5,
                    "dof {k} row {i}: {} vs {}",
                    j[(i, k)],
                    w[i]
                );
            }
        }
        // The reference points from the attitude toward the target.
        let e = task.error(&cfg);
        assert!((e.norm() - r0.angle_to(&UnitQuaternion::identity())).abs() < 1e-9);
    }
}
