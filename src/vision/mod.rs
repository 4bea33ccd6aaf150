//! What the camera sees: camera model, green-dot point features, the interaction matrix.

pub mod blur;
pub mod disturbance;
pub mod disturbed_frame;
pub mod features;
pub mod interaction;
pub mod noise_ahead;
pub mod overlay;
pub mod philox;
pub mod pinhole;
pub mod pixel;
pub mod pixel_source;
pub mod rounded_gaussian;
pub mod sensor_noise;
