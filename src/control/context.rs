//! The contexts tasks and constraints receive: once when the stack is built, then every tick.

use std::sync::Arc;

use nalgebra::DMatrix;

use crate::control::controller::ControllerSettings;
use crate::control::tasks::visual_servo::FeatureMeasurement;
use crate::mujoco::Model;
use crate::robot::configuration::Configuration;
use crate::robot::parts::Robot;

/// What the controller sees at a tick: the latest camera features (None when lost: VS sits out).
#[derive(Debug, Clone, Default)]
pub struct Observation {
    /// The matched features, if the camera sees all four dots.
    pub features: Option<FeatureMeasurement>,
    /// A posture reference `P` tracks this tick instead of its fixed target (nq; empty: none):
    /// the cyclic motions of a reorientation.
    pub posture_reference: Vec<f64>,
    /// `ATT` sits out this tick (a reorientation's guide: during its cycles, and once `VS` sees
    /// the pattern).
    pub attitude_inactive: bool,
    /// `VS` sits out this tick (a reorientation's guide: until its cycles are done).
    pub visual_inactive: bool,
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
    pub robot: &'a Robot,
    /// The controller's parameters.
    pub settings: &'a ControllerSettings,
}
