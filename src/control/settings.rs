//! Controller settings: the numbers every stack needs, each task's and constraint's own table of
//! parameters (by its stack name), and what the scene gives them to prepare from.

use std::collections::BTreeMap;

use serde::de::DeserializeOwned;

use crate::control::observation::FeatureMeasurement;
use crate::control::parameter::ParameterError;
use crate::control::qp::QpOptions;
use crate::robot::parts::RobotNames;

/// A task's or constraint's parameters: a serde struct read from its table (`[task.NAME]` in a
/// run config), checked on its own.
pub trait TaskParameters: DeserializeOwned + Default {
    /// The name in stack expressions, e.g. `COM`.
    const NAME: &'static str;
    /// The values' ranges, with a message naming the key.
    fn validate(&self) -> Result<(), ParameterError> {
        Ok(())
    }
}

/// Every task's and constraint's table, by its stack name.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct TaskTables(BTreeMap<String, toml::Table>);

impl TaskTables {
    /// Tables by name.
    pub fn new(tables: BTreeMap<String, toml::Table>) -> Self {
        TaskTables(tables)
    }

    /// The parameters of `T`, from its table (its defaults for what the table leaves out).
    pub fn parameters<T: TaskParameters>(&self) -> Result<T, ParameterError> {
        let t: T = self.read()?;
        t.validate()?;
        Ok(t)
    }

    /// The same, with the ranges not checked yet: for a caller that names the value out of
    /// range by a key of its own (a run config's flat key).
    pub fn read<T: TaskParameters>(&self) -> Result<T, ParameterError> {
        read(self.0.get(T::NAME).unwrap_or(&toml::Table::new()))
    }
}

/// `T` from `table`, checked: an unknown key or a value out of range names the key.
pub fn parse<T: TaskParameters>(table: &toml::Table) -> Result<T, ParameterError> {
    let t: T = read(table)?;
    t.validate()?;
    Ok(t)
}

/// `T` from `table`, unknown keys refused, ranges not checked.
fn read<T: TaskParameters>(table: &toml::Table) -> Result<T, ParameterError> {
    toml::Value::Table(table.clone())
        .try_into()
        .map_err(|e: toml::de::Error| ParameterError::Invalid {
            task: T::NAME,
            message: format!("[task.{}]: {}", T::NAME, e.message()),
        })
}

/// Whether `table` holds valid parameters of `T` (what a registry entry checks a run config's
/// `[task.NAME]` with, before anything runs).
pub fn check<T: TaskParameters>(table: &toml::Table) -> Result<(), ParameterError> {
    parse::<T>(table).map(|_| ())
}

/// What the scene gives the tasks to prepare from, besides the controller's model and robot.
#[derive(Debug, Clone, Default)]
pub struct SceneFacts {
    /// `s_d`, the desired features on the controller's camera, with their depths (None: the
    /// scene has no pattern to servo on).
    pub desired_features: Option<FeatureMeasurement>,
    /// The posture the robot starts in (nq): the postural target.
    pub initial_posture: Vec<f64>,
}

/// The numbers a controller needs besides the stack.
#[derive(Debug, Clone)]
pub struct ControllerSettings {
    /// Control period [s].
    pub dt: f64,
    /// Regularization ε.
    pub epsilon: f64,
    /// How each level's QP is solved (fast paths on by default).
    pub qp: QpOptions,
    /// The names of the robot's parts in the controller's model.
    pub robot: RobotNames,
    /// The centroidal momentum `CMC` keeps, h₀ (linear, angular about the CoM): the measured
    /// state at t = 0 through the controller's own `A(q₀)`, `h₀ = A(q₀) q̇₀` (zero from rest).
    pub initial_momentum: [f64; 6],
    /// Each task's and constraint's parameters.
    pub tasks: TaskTables,
    /// What the tasks prepare from.
    pub scene: SceneFacts,
}
