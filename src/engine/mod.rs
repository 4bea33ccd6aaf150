//! The co-simulation engine: the loop (cosim) and its stages — ground truth, camera, control and
//! recorder — on a built [`Setup`](crate::config::setup::Setup).

pub mod camera;
pub mod collision_skip;
pub mod control;
pub mod cosim;
pub mod ground_truth;
pub mod recorder;
