//! VisualServoTask `VS`: `J_s = L · ᶜV_h · ʰJ_h` and `ṡ_r = ṡ_d + λ (s_d − s)` (paper eq. 5).

use nalgebra::{DMatrix, DVector, Isometry3, Matrix6};

use crate::control::context::{BuildContext, TickContext};
use crate::control::error::ControlError;
use crate::control::parameter::{check_gain, ParameterError};
use crate::control::task::{Task, TaskTerm};
use crate::mujoco::{BodyId, MujocoError};
use crate::robot::configuration::{Axes, Configuration, FrameRef};
use crate::robot::frames::twist_transform;
use crate::vision::camera::ImagePoint;
use crate::vision::interaction::{interaction_matrix, DepthChoice};

/// What the camera measured: four normalized points (matched to the desired ones) and their depths Z [m].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FeatureMeasurement {
    /// `s`: normalized points (x, y) in the optical frame.
    pub points: [ImagePoint; 4],
    /// Depth of each point along the optical axis [m].
    pub depths: [f64; 4],
}

impl FeatureMeasurement {
    /// `s` as a vector (x₀, y₀, …, x₃, y₃).
    pub fn vector(&self) -> DVector<f64> {
        DVector::from_iterator(8, self.points.iter().flat_map(|p| [p.x, p.y]))
    }
}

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

/// `VS` as the stack language builds it: the task configured in the controller's settings.
pub fn build(ctx: &BuildContext) -> Result<Box<dyn Task>, ControlError> {
    match &ctx.settings.visual_servo {
        Some(vs) => Ok(Box::new(vs.clone())),
        None => Err(ParameterError::Invalid {
            task: "VS",
            message: "the stack uses VS but no visual-servo task was configured".into(),
        }
        .into()),
    }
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
        if ctx.observation.visual_inactive {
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
