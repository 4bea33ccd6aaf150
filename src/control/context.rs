//! The contexts tasks and constraints receive: once when the stack is built, then every tick.

use std::sync::Arc;

use nalgebra::DMatrix;

pub use crate::control::observation::Observation;
use crate::control::settings::ControllerSettings;
use crate::control::supervisor::Supervision;
use crate::mujoco::Model;
use crate::robot::configuration::Configuration;
use crate::robot::parts::Robot;

/// Everything a task or constraint reads at one control tick.
pub struct TickContext<'a> {
    /// The controller's own configuration `q` (kinematics and CoM quantities current).
    pub cfg: &'a mut Configuration,
    /// `A(q)` (6 × nv, paper eq. 6), computed once per tick for every user.
    pub centroidal_matrix: &'a DMatrix<f64>,
    /// What the camera measured.
    pub observation: &'a Observation,
    /// Which tasks act this tick and what references they are fed (a supervisor's).
    pub supervision: &'a Supervision,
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
