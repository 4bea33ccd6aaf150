//! The constraints of the stack language: `CMC`, `JOINTS`, `CONT`.

pub mod centroidal_momentum;
pub mod contact;
pub mod joint_limits;
