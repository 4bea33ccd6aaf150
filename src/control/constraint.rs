//! Constraint: `lower ≤ C q̇ ≤ upper` (OpenSoT's bilateral form; equal bounds are equalities).

pub use crate::control::ihqp::LinearConstraint;
