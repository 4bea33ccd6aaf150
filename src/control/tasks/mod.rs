//! The tasks of the stack language (`VS`, `P`, `ATT`) and a Cartesian frame task for library users.
//!
//! A new task is one file here implementing [`Task`](crate::control::task::Task) and one line in
//! [`REGISTRY`].

pub mod attitude;
pub mod center_of_mass;
pub mod frame;
pub mod posture;
pub mod visual_servo;

use crate::control::context::BuildContext;
use crate::control::error::ControlError;
use crate::control::parameter::ParameterError;
use crate::control::settings::check;
use crate::control::task::Task;

/// A task the stack language knows: its name and how to build it.
pub struct TaskEntry {
    /// The name in stack expressions, e.g. `VS`.
    pub name: &'static str,
    /// Builds the task once, when a stack that names it is resolved.
    pub build: fn(&BuildContext) -> Result<Box<dyn Task>, ControlError>,
    /// Checks a run config's `[task.NAME]` table before anything runs.
    pub check: fn(&toml::Table) -> Result<(), ParameterError>,
}

/// The registered tasks, in the order error messages list them.
pub const REGISTRY: &[TaskEntry] = &[
    TaskEntry {
        name: "VS",
        build: visual_servo::build,
        check: check::<visual_servo::VisualServoParameters>,
    },
    TaskEntry {
        name: "P",
        build: posture::build,
        check: check::<posture::PostureParameters>,
    },
    TaskEntry {
        name: "ATT",
        build: attitude::build,
        check: check::<attitude::AttitudeParameters>,
    },
    TaskEntry {
        name: "COM",
        build: center_of_mass::build,
        check: check::<center_of_mass::CenterOfMassParameters>,
    },
];
