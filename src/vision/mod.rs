//! What the camera sees: camera model, green-dot point features, the interaction matrix.

pub mod camera;
pub mod disturbance;
pub mod features;
pub mod interaction;
pub mod overlay;
pub mod pixel;
