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
use crate::control::parameter::ParameterError;
use crate::control::settings::check;

/// A constraint the stack language knows: its name and how to build it.
pub struct ConstraintEntry {
    /// The name in stack expressions, e.g. `CMC`.
    pub name: &'static str,
    /// Builds the constraint once, when a stack that names it is resolved.
    pub build: fn(&BuildContext) -> Result<Box<dyn Constraint>, ControlError>,
    /// Checks a run config's `[task.NAME]` table before anything runs.
    pub check: fn(&toml::Table) -> Result<(), ParameterError>,
    /// Whether it needs the robot's feet held by the scene (a foot restraint).
    pub holds_feet: bool,
}

/// The registered constraints, in the order error messages list them.
pub const REGISTRY: &[ConstraintEntry] = &[
    ConstraintEntry {
        name: "CMC",
        build: centroidal_momentum::build,
        check: check::<centroidal_momentum::CentroidalMomentumParameters>,
        holds_feet: false,
    },
    ConstraintEntry {
        name: "JOINTS",
        build: joint_limits::build,
        check: check::<joint_limits::JointLimitParameters>,
        holds_feet: false,
    },
    ConstraintEntry {
        name: "CONT",
        build: contact::build,
        check: check::<contact::ContactParameters>,
        holds_feet: true,
    },
    ConstraintEntry {
        name: "SCA",
        build: self_collision::build,
        check: check::<self_collision::SelfCollisionSettings>,
        holds_feet: false,
    },
];

/// Whether a stack with these constraints needs the robot's feet held by its scene.
pub fn hold_feet<'a>(constraints: impl IntoIterator<Item = &'a String>) -> bool {
    constraints
        .into_iter()
        .any(|c| REGISTRY.iter().any(|e| e.name == c && e.holds_feet))
}
