//! The contexts tasks and constraints receive: once when the stack is built, then every tick.

use std::sync::Arc;

use nalgebra::DMatrix;

use crate::control::controller::ControllerSettings;
use crate::control::tasks::visual_servo::FeatureMeasurement;
use crate::mujoco::Model;
use crate::robot::coman::Coman;
use crate::robot::configuration::Configuration;

/// What the controller sees at a tick: the latest camera features (None when lost: VS sits out).
#[derive(Debug, Clone, Copy, Default)]
pub struct Observation {
    /// The matched features, if the camera sees all four dots.
    pub features: Option<FeatureMeasurement>,
}

/// Everything a task or constraint reads at one control tick.
pub struct TickContext<'a> {
    /// The controller's own configuration `q` (kinematics and CoM quantities current).
    pub cfg: &'a mut Configuration,
    /// `A(q)` (6 × nv, paper eq. 6), computed once per tick for every user.
    pub centroidal_matrix: &'a DMatrix<f64>,
    /// What the camera measured.
    pub observation: &'a Observation,
    /// Control period [s].
    pub dt: f64,
}

/// What a task or constraint is built from, once, when the stack is resolved.
pub struct BuildContext<'a> {
    /// The controller's model.
    pub model: &'a Arc<Model>,
    /// The robot's parts in that model.
    pub robot: &'a Coman,
    /// The controller's parameters.
    pub settings: &'a ControllerSettings,
}
