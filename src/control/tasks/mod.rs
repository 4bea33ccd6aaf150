//! The tasks of the stack language: `VS`, `P`, and a Cartesian frame task for library users.

pub mod frame;
pub mod posture;
pub mod visual_servo;
