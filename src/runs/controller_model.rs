//! ControllerModel: the controller's model as a user's controller queries it at any `q` —
//! `A(q)`, body Jacobians, `J_s` and the monitored self-distances — from the same code the
//! stack uses, so that a controller written elsewhere (numpy) sees what `CMC`, `VS` and `SCA` see.

use std::sync::Arc;

use nalgebra::DMatrix;

use crate::control::tasks::visual_servo::{FeatureMeasurement, VisualServoTask};
use crate::mujoco::{Model, MujocoError, ObjectKind};
use crate::robot::centroidal::CentroidalMomentum;
use crate::robot::collision_pairs::CollisionPairs;
use crate::robot::configuration::{Axes, Configuration, FrameRef};
use crate::robot::frames::isometry_from_pos_quat;
use crate::robot::parts::Robot;
use crate::vision::pinhole::{mujoco_camera_from_optical, CameraModel};
use crate::vision::pixel::PixelPoint;

/// A query the model cannot answer, with what would be valid.
#[derive(Debug, thiserror::Error)]
pub enum ModelQueryError {
    /// `q` of the wrong length or not finite.
    #[error("{what} has {got} entries; it takes nq = {nq} (MuJoCo's qpos: base position, base quaternion w x y z, then the joints)")]
    QposLength {
        /// Which argument.
        what: &'static str,
        /// Its length.
        got: usize,
        /// The model's nq.
        nq: usize,
    },
    /// An entry that is not a finite number.
    #[error("{what}'s entry {index} is {value} (every entry must be a finite number)")]
    NotFinite {
        /// Which argument.
        what: &'static str,
        /// The entry.
        index: usize,
        /// Its value.
        value: f64,
    },
    /// Four features in pixels, and their depths, are 8 and 4 numbers.
    #[error("{what} has {got} entries; it takes {expected}")]
    Length {
        /// Which argument.
        what: &'static str,
        /// Its length.
        got: usize,
        /// What it takes.
        expected: &'static str,
    },
    /// An unknown body, or MuJoCo's own error.
    #[error(transparent)]
    Mujoco(#[from] MujocoError),
}

/// The controller's model, with scratch state for queries at any configuration.
pub struct ControllerModel {
    cfg: Configuration,
    robot: Robot,
    cmm: CentroidalMomentum,
    visual_servo: VisualServoTask,
    pairs: CollisionPairs,
    camera: CameraModel,
}

impl ControllerModel {
    /// The model of `setup`'s controller (with `VS` built as the setup's parameters say, also
    /// when the stack does not use it).
    pub fn of(
        setup: &crate::config::setup::Setup,
    ) -> Result<Self, crate::config::setup::SetupError> {
        let controller = &setup.controller;
        let model: Arc<Model> = controller.model().clone();
        let robot = controller.robot().clone();
        let cam = robot.camera;
        let body_from_camera =
            isometry_from_pos_quat(&model.camera_pos(cam), &model.camera_quat(cam));
        let optical_from_body = (body_from_camera * mujoco_camera_from_optical()).inverse();
        let s = &setup.scenario;
        let visual_servo = VisualServoTask::new(
            model.camera_body(cam),
            optical_from_body,
            setup.goal.desired,
            s.vs_gain,
            s.vs_weight,
            s.vs_depth,
        )?;
        Ok(ControllerModel {
            pairs: CollisionPairs::new(&model, robot.base)?,
            cmm: CentroidalMomentum::new(robot.base),
            cfg: Configuration::new(model, controller.configuration().qpos())?,
            robot,
            visual_servo,
            camera: setup.camera,
        })
    }

    /// The model's nq.
    pub fn nq(&self) -> usize {
        self.cfg.model().nq()
    }

    /// The model's nv.
    pub fn nv(&self) -> usize {
        self.cfg.model().nv()
    }

    /// The robot's parts in the controller's model.
    pub fn robot(&self) -> &Robot {
        &self.robot
    }

    /// The on-board camera's intrinsics.
    pub fn camera(&self) -> &CameraModel {
        &self.camera
    }

    /// The names of the bodies, in model order.
    pub fn bodies(&self) -> Vec<String> {
        self.cfg.model().names(ObjectKind::Body)
    }

    fn at(&mut self, qpos: &[f64]) -> Result<(), ModelQueryError> {
        let nq = self.nq();
        if qpos.len() != nq {
            return Err(ModelQueryError::QposLength {
                what: "q",
                got: qpos.len(),
                nq,
            });
        }
        finite("q", qpos)?;
        self.cfg.set_qpos(qpos)?;
        Ok(())
    }

    /// `A(q)` (6 × nv, paper eq. 6): linear rows, then angular rows about the CoM, world axes.
    pub fn centroidal_momentum_matrix(
        &mut self,
        qpos: &[f64],
    ) -> Result<DMatrix<f64>, ModelQueryError> {
        self.at(qpos)?;
        let mut a = DMatrix::zeros(6, self.nv());
        self.cmm.compute_into(&self.cfg, &mut a);
        Ok(a)
    }

    /// The Jacobian of body `name` (6 × nv): the linear velocity of its origin, then its
    /// angular velocity, both in world axes.
    pub fn jacobian(&mut self, name: &str, qpos: &[f64]) -> Result<DMatrix<f64>, ModelQueryError> {
        let body = self.cfg.model().body(name)?;
        self.at(qpos)?;
        Ok(self.cfg.jacobian(FrameRef::Body(body), Axes::World)?)
    }

    /// `J_s = L · ᶜV_h · ʰJ_h` (8 × nv, paper eq. 5) at `features_px` (u₀ v₀ … u₃ v₃) with
    /// their depths [m] (None: the desired ones), in pixels: rows scaled by the focal lengths,
    /// so that `J q̇` is the features' velocity [px/s].
    pub fn feature_jacobian(
        &mut self,
        qpos: &[f64],
        features_px: &[f64],
        depths: Option<&[f64]>,
    ) -> Result<DMatrix<f64>, ModelQueryError> {
        if features_px.len() != 8 {
            return Err(ModelQueryError::Length {
                what: "features",
                got: features_px.len(),
                expected: "8 numbers: u0 v0 u1 v1 u2 v2 u3 v3 [px] (4 × 2)",
            });
        }
        finite("features", features_px)?;
        let depths: [f64; 4] = match depths {
            Some(d) => {
                finite("depths", d)?;
                d.try_into().map_err(|_| ModelQueryError::Length {
                    what: "depths",
                    got: d.len(),
                    expected: "4 depths [m], one per feature",
                })?
            }
            None => self.visual_servo.desired().depths,
        };
        self.at(qpos)?;
        let points = std::array::from_fn(|k| {
            self.camera.normalize(PixelPoint {
                u: features_px[2 * k],
                v: features_px[2 * k + 1],
            })
        });
        let mut j = self
            .visual_servo
            .feature_jacobian(&mut self.cfg, &FeatureMeasurement { points, depths })?;
        for r in 0..8 {
            let f = if r % 2 == 0 {
                self.camera.fx
            } else {
                self.camera.fy
            };
            j.row_mut(r).scale_mut(f);
        }
        Ok(j)
    }

    /// The distance [m] of every pair `SCA` and the ground truth monitor (negative: they
    /// overlap), by pair name, at `q`.
    pub fn self_distances(&mut self, qpos: &[f64]) -> Result<Vec<(String, f64)>, ModelQueryError> {
        self.at(qpos)?;
        Ok((0..self.pairs.len())
            .map(|k| {
                (
                    self.pairs.name(k).to_string(),
                    self.pairs.distance(self.cfg.data(), k).closest.distance,
                )
            })
            .collect())
    }
}

fn finite(what: &'static str, values: &[f64]) -> Result<(), ModelQueryError> {
    match values.iter().position(|v| !v.is_finite()) {
        Some(index) => Err(ModelQueryError::NotFinite {
            what,
            index,
            value: values[index],
        }),
        None => Ok(()),
    }
}
