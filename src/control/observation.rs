//! Observation: what the camera gave the controller at a tick — four point features, normalized,
//! with their depths (None while the camera does not see all four).

use nalgebra::DVector;

use crate::vision::pinhole::ImagePoint;

/// What the camera measured: four normalized points (matched to the desired ones) and their depths Z [m].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FeatureMeasurement {
    /// `s`: normalized points (x, y) in the optical frame.
    pub points: [ImagePoint; 4],
    /// Depth of each point along the optical axis [m].
    pub depths: [f64; 4],
}

impl FeatureMeasurement {
    /// `s` as a vector (x₀, y₀, …, x₃, y₃).
    pub fn vector(&self) -> DVector<f64> {
        DVector::from_iterator(8, self.points.iter().flat_map(|p| [p.x, p.y]))
    }
}

/// What the controller sees at a tick: the latest camera features (None when lost: VS sits out).
#[derive(Debug, Clone, Default)]
pub struct Observation {
    /// The matched features, if the camera sees all four dots.
    pub features: Option<FeatureMeasurement>,
    /// The base's measured attitude (w x y z, world frame: an IMU's, here MuJoCo's ground
    /// truth), for a supervisor that plans from it; None where no measurement reaches the
    /// controller.
    pub base_attitude: Option<[f64; 4]>,
}
