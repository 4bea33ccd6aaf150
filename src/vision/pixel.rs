//! Pixel coordinates of an image point: u right, v down, origin at the centre of the top-left pixel.

/// A point in pixel coordinates `(u, v)` [px], as in OpenCV.
///
/// `u` grows to the right (column), `v` grows downwards (row), and the centre of the top-left pixel is `(0, 0)`,
/// so pixel `(i, j)` covers `[i − ½, i + ½] × [j − ½, j + ½]` and integer coordinates are pixel centres.
/// Normalised image coordinates (`ImagePoint`) are a different type, obtained through the camera intrinsics.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PixelPoint {
    /// Horizontal coordinate, to the right [px].
    pub u: f64,
    /// Vertical coordinate, downwards [px].
    pub v: f64,
}

impl PixelPoint {
    /// The point `(u, v)` [px].
    pub const fn new(u: f64, v: f64) -> Self {
        Self { u, v }
    }

    /// Squared Euclidean distance `(Δu)² + (Δv)²` to `other` [px²].
    pub fn distance_squared(self, other: PixelPoint) -> f64 {
        let (du, dv) = (self.u - other.u, self.v - other.v);
        du * du + dv * dv
    }

    /// Euclidean distance to `other` [px].
    pub fn distance(self, other: PixelPoint) -> f64 {
        self.distance_squared(other).sqrt()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn distance_is_euclidean() {
        let a = PixelPoint::new(1.0, 2.0);
        let b = PixelPoint::new(4.0, 6.0);
        assert_eq!(a.distance_squared(b), 25.0);
        assert_eq!(a.distance(b), 5.0);
    }
}
