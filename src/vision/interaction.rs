//! The interaction matrix `L` of point features (paper eq. 5) and the depth it uses.

use nalgebra::{SMatrix, Vector6};

use crate::vision::pinhole::ImagePoint;

/// Which depth `Z` and features `L` is evaluated at (as ViSP's `vpServo` offers).
#[derive(
    Debug,
    Clone,
    Copy,
    PartialEq,
    Eq,
    Default,
    serde::Serialize,
    serde::Deserialize,
    clap::ValueEnum,
)]
#[serde(rename_all = "lowercase")]
pub enum DepthChoice {
    /// `L(s, Z)`: current features, depth measured at each blob in the rendered depth image.
    #[default]
    Current,
    /// `L(s_d, Z_d)`: desired features at their desired depths (constant).
    Desired,
    /// `½ (L(s, Z) + L(s_d, Z_d))`.
    Mean,
}

/// `L` of one normalized point at depth `Z` [m] (2 × 6), for the camera twist `(v, ω)` in the
/// optical frame: `ṡ = L (v, ω)`:
/// `[−1/Z  0  x/Z  xy  −(1+x²)  y ; 0  −1/Z  y/Z  1+y²  −xy  −x]`.
pub fn point_interaction(p: ImagePoint, z: f64) -> SMatrix<f64, 2, 6> {
    let (x, y) = (p.x, p.y);
    SMatrix::<f64, 2, 6>::from_row_slice(&[
        -1.0 / z,
        0.0,
        x / z,
        x * y,
        -(1.0 + x * x),
        y,
        0.0,
        -1.0 / z,
        y / z,
        1.0 + y * y,
        -x * y,
        -x,
    ])
}

/// `L` of four points (8 × 6), rows (x₀, y₀, x₁, y₁, ...).
pub fn interaction_matrix(points: &[ImagePoint; 4], depths: &[f64; 4]) -> SMatrix<f64, 8, 6> {
    let mut l = SMatrix::<f64, 8, 6>::zeros();
    for i in 0..4 {
        l.fixed_view_mut::<2, 6>(2 * i, 0)
            .copy_from(&point_interaction(points[i], depths[i]));
    }
    l
}

/// Applies `L` to a twist: the feature velocity (8).
pub fn feature_velocity(l: &SMatrix<f64, 8, 6>, twist: &Vector6<f64>) -> nalgebra::SVector<f64, 8> {
    l * twist
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Isometry3, Point3, Vector3};

    #[test]
    fn interaction_matrix_matches_finite_differences_of_projections_in_all_six_directions() {
        // Points in front of the camera (optical frame); move the camera by a small twist.
        let pts = [
            Point3::new(0.2, -0.1, 2.0),
            Point3::new(-0.3, 0.15, 1.5),
            Point3::new(0.05, 0.3, 2.5),
            Point3::new(-0.1, -0.25, 1.8),
        ];
        let proj = |cam_motion: &Isometry3<f64>| -> Vec<f64> {
            // The camera moved by cam_motion (new camera pose in old camera frame).
            pts.iter()
                .flat_map(|p| {
                    let q = cam_motion.inverse_transform_point(p);
                    [q.x / q.z, q.y / q.z]
                })
                .collect()
        };
        let image: [ImagePoint; 4] = std::array::from_fn(|i| ImagePoint {
            x: pts[i].x / pts[i].z,
            y: pts[i].y / pts[i].z,
        });
        let depths: [f64; 4] = std::array::from_fn(|i| pts[i].z);
        let l = interaction_matrix(&image, &depths);
        let h = 1e-6;
        for k in 0..6 {
            let mut tw = [0.0; 6];
            tw[k] = 1.0;
            let v = Vector3::new(tw[0], tw[1], tw[2]);
            let w = Vector3::new(tw[3], tw[4], tw[5]);
            // exp of a body twist, to first order exact enough with central differences.
            let plus = Isometry3::new(v * h, w * h);
            let minus = Isometry3::new(-v * h, -w * h);
            let (sp, sm) = (proj(&plus), proj(&minus));
            for r in 0..8 {
                let fd = (sp[r] - sm[r]) / (2.0 * h);
                let rel = (l[(r, k)] - fd).abs() / l[(r, k)].abs().max(1e-3);
                assert!(rel < 1e-6, "row {r} dir {k}: L = {} fd = {fd}", l[(r, k)]);
            }
        }
    }
}
