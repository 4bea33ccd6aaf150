//! What COMAN is and its kinematics on the controller's side: configuration, frames, centroidal momentum.

pub mod centroidal;
pub mod collision_pairs;
pub mod coman;
pub mod configuration;
pub mod description;
pub mod distance_bound;
pub mod finite_difference;
pub mod frames;
pub mod geometry;
pub mod hull;
pub mod parts;
pub mod profile;
pub mod state;
