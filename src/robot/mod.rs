//! What COMAN is and its kinematics on the controller's side: configuration, frames, centroidal momentum.

pub mod centroidal;
pub mod coman;
pub mod configuration;
pub mod finite_difference;
pub mod frames;
pub mod state;
pub mod summary;
