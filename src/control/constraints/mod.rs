//! The constraints of the stack language: `CMC`, `JOINTS`, `CONT`, `SCA`.
//!
//! A new constraint is one file here implementing
//! [`Constraint`](crate::control::constraint::Constraint) and one line in [`REGISTRY`].

pub mod centroidal_momentum;
pub mod contact;
pub mod joint_limits;
pub mod self_collision;

use crate::control::constraint::Constraint;
use crate::control::context::BuildContext;
use crate::control::error::ControlError;

/// A constraint the stack language knows: its name and how to build it.
pub struct ConstraintEntry {
    /// The name in stack expressions, e.g. `CMC`.
    pub name: &'static str,
    /// Builds the constraint once, when a stack that names it is resolved.
    pub build: fn(&BuildContext) -> Result<Box<dyn Constraint>, ControlError>,
}

/// The registered constraints, in the order error messages list them.
pub const REGISTRY: &[ConstraintEntry] = &[
    ConstraintEntry {
        name: "CMC",
        build: centroidal_momentum::build,
    },
    ConstraintEntry {
        name: "JOINTS",
        build: joint_limits::build,
    },
    ConstraintEntry {
        name: "CONT",
        build: contact::build,
    },
    ConstraintEntry {
        name: "SCA",
        build: self_collision::build,
    },
];
