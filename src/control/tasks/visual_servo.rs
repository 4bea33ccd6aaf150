//! VisualServoTask `VS`: `J_s = L · ᶜV_h · ʰJ_h` and `ṡ_r = ṡ_d + λ (s_d − s)` (paper eq. 5).

use nalgebra::{DMatrix, Isometry3, Matrix6};
use serde::{Deserialize, Serialize};

use crate::control::context::{BuildContext, TickContext};
use crate::control::error::ControlError;
use crate::control::parameter::{check_gain, ParameterError};
use crate::control::settings::TaskParameters;
use crate::control::task::{Task, TaskTerm};
use crate::mujoco::{BodyId, MujocoError};
use crate::robot::configuration::{Axes, Configuration, FrameRef};
use crate::robot::frames::{isometry_from_pos_quat, twist_transform};
use crate::vision::interaction::{interaction_matrix, DepthChoice};
use crate::vision::pinhole::mujoco_camera_from_optical;

pub use crate::control::observation::FeatureMeasurement;

/// Image-based visual servo of four point features.
#[derive(Debug, Clone)]
pub struct VisualServoTask {
    body: BodyId,
    cam_from_body_twist: Matrix6<f64>,
    desired: FeatureMeasurement,
    gain: f64,
    weight: f64,
    depth: DepthChoice,
    /// `ʰJ_h` (6 × nv), the buffer of every tick.
    body_jacobian: DMatrix<f64>,
}

/// `VS`'s parameters: `[task.VS]`, or the run config's `vs_gain`, `vs_weight` and `vs_depth`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct VisualServoParameters {
    /// λ_VS [1/s].
    pub gain: f64,
    /// The task's weight.
    pub weight: f64,
    /// Which depth the interaction matrix uses.
    pub depth: DepthChoice,
}

impl Default for VisualServoParameters {
    /// The paper's.
    fn default() -> Self {
        VisualServoParameters {
            gain: 0.2,
            weight: 1.0,
            depth: DepthChoice::Current,
        }
    }
}

impl TaskParameters for VisualServoParameters {
    const NAME: &'static str = "VS";
}

/// `VS` as the stack language builds it: its parameters, the controller's camera (by the
/// controller model's id and mounting) and the scene's desired features.
pub fn build(ctx: &BuildContext) -> Result<Box<dyn Task>, ControlError> {
    let p: VisualServoParameters = ctx.settings.tasks.parameters()?;
    let Some(desired) = ctx.settings.scene.desired_features else {
        return Err(ParameterError::Invalid {
            task: "VS",
            message: "the stack uses VS but the scene gives no desired features".into(),
        }
        .into());
    };
    let cam = ctx.robot.camera;
    let body_from_camera =
        isometry_from_pos_quat(&ctx.model.camera_pos(cam), &ctx.model.camera_quat(cam));
    let optical_from_body = (body_from_camera * mujoco_camera_from_optical()).inverse();
    Ok(Box::new(VisualServoTask::new(
        ctx.model.camera_body(cam),
        optical_from_body,
        desired,
        p.gain,
        p.weight,
        p.depth,
    )?))
}

impl VisualServoTask {
    /// `body` is the control frame h the camera is fixed to, `optical_from_body` the constant
    /// pose `c_from_h`, `desired` the features `s_d` with their depths, gain λ [1/s], a scalar weight.
    pub fn new(
        body: BodyId,
        optical_from_body: Isometry3<f64>,
        desired: FeatureMeasurement,
        gain: f64,
        weight: f64,
        depth: DepthChoice,
    ) -> Result<Self, ParameterError> {
        if !(weight.is_finite() && weight >= 0.0) {
            return Err(ParameterError::Weight {
                task: "VS",
                index: 0,
                value: weight,
            });
        }
        if let Some(i) = desired
            .depths
            .iter()
            .position(|z| !(z.is_finite() && *z > 0.0))
        {
            return Err(ParameterError::Invalid {
                task: "VS",
                message: format!("desired depth of point {i} must be > 0 m"),
            });
        }
        Ok(VisualServoTask {
            body,
            cam_from_body_twist: twist_transform(&optical_from_body),
            desired,
            gain: check_gain("VS", gain)?,
            weight,
            depth,
            body_jacobian: DMatrix::zeros(6, 0),
        })
    }

    /// The desired features `s_d`.
    pub fn desired(&self) -> &FeatureMeasurement {
        &self.desired
    }

    /// `L` (8 × 6) at the configured depth choice.
    pub fn interaction(&self, s: &FeatureMeasurement) -> nalgebra::SMatrix<f64, 8, 6> {
        let current = || interaction_matrix(&s.points, &s.depths);
        let desired = || interaction_matrix(&self.desired.points, &self.desired.depths);
        match self.depth {
            DepthChoice::Current => current(),
            DepthChoice::Desired => desired(),
            DepthChoice::Mean => (current() + desired()) * 0.5,
        }
    }

    /// The feature Jacobian `J_s = L · ᶜV_h · ʰJ_h` (8 × nv) on the controller's configuration.
    pub fn feature_jacobian(
        &mut self,
        cfg: &mut Configuration,
        s: &FeatureMeasurement,
    ) -> Result<DMatrix<f64>, MujocoError> {
        let mut out = DMatrix::zeros(8, cfg.model().nv());
        self.feature_jacobian_into(cfg, s, &mut out)?;
        Ok(out)
    }

    fn feature_jacobian_into(
        &mut self,
        cfg: &mut Configuration,
        s: &FeatureMeasurement,
        out: &mut DMatrix<f64>,
    ) -> Result<(), MujocoError> {
        let nv = cfg.model().nv();
        if self.body_jacobian.ncols() != nv {
            self.body_jacobian = DMatrix::zeros(6, nv);
        }
        cfg.jacobian_into(
            FrameRef::Body(self.body),
            Axes::Local,
            &mut self.body_jacobian,
        )?;
        let l_cv = self.interaction(s) * self.cam_from_body_twist;
        // (8 × 6)(6 × nv) by hand: nalgebra's blocked product allocates packing buffers.
        for c in 0..nv {
            for r in 0..8 {
                out[(r, c)] = (0..6)
                    .map(|k| l_cv[(r, k)] * self.body_jacobian[(k, c)])
                    .sum();
            }
        }
        Ok(())
    }

    /// `J = J_s`, `v_r = λ (s_d − s)` (the pattern is fixed, `ṡ_d = 0`), weight on all 8 rows.
    pub fn terms(
        &mut self,
        cfg: &mut Configuration,
        s: &FeatureMeasurement,
    ) -> Result<TaskTerm, MujocoError> {
        let mut term = TaskTerm::zeros(8, cfg.model().nv());
        self.fill(cfg, s, &mut term)?;
        Ok(term)
    }

    fn fill(
        &mut self,
        cfg: &mut Configuration,
        s: &FeatureMeasurement,
        term: &mut TaskTerm,
    ) -> Result<(), MujocoError> {
        self.feature_jacobian_into(cfg, s, &mut term.jacobian)?;
        for (i, (d, p)) in self.desired.points.iter().zip(&s.points).enumerate() {
            term.reference[2 * i] = (d.x - p.x) * self.gain;
            term.reference[2 * i + 1] = (d.y - p.y) * self.gain;
        }
        term.weight.fill(self.weight);
        Ok(())
    }
}

impl Task for VisualServoTask {
    fn rows(&self) -> usize {
        8
    }

    fn compute(
        &mut self,
        ctx: &mut TickContext,
        term: &mut TaskTerm,
    ) -> Result<bool, ControlError> {
        if !ctx.supervision.is_active("VS") {
            return Ok(false);
        }
        match ctx.observation.features {
            Some(s) => {
                self.fill(ctx.cfg, &s, term)?;
                Ok(true)
            }
            // Features lost: VS sits out this tick, the rest of the stack still runs.
            None => Ok(false),
        }
    }
}
