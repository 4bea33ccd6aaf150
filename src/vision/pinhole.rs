//! Pinhole camera model of a MuJoCo camera: intrinsics from its vertical field of view, projection.
//!
//! Conventions, stated once for all of floatsim's vision code:
//! - The **optical frame** `c` has x right, y down, z along the line of sight (ViSP, OpenCV).
//!   A MuJoCo camera looks along its −z with y up, so `c` is the MuJoCo camera frame turned by
//!   π about its x axis.
//! - **Pixels** (`PixelPoint`): u right, v down, the centre of the top-left pixel at (0, 0).
//! - **Normalized points** (`ImagePoint`): x = X/Z, y = Y/Z in the optical frame, so
//!   u = cx + fx·x and v = cy + fy·y, with (cx, cy) = ((W−1)/2, (H−1)/2), the image centre.

use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};

use crate::vision::pixel::PixelPoint;

/// Image size of the on-board camera (width, height) [px]: the Xtion's RGB stream, as in the
/// paper; every camera floatsim renders uses it unless told otherwise.
pub const IMAGE_SIZE: (usize, usize) = (640, 480);

/// A normalized image point (x = X/Z, y = Y/Z in the optical frame), dimensionless.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImagePoint {
    /// X/Z.
    pub x: f64,
    /// Y/Z.
    pub y: f64,
}

/// Pinhole intrinsics [px].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CameraModel {
    /// Image width [px].
    pub width: usize,
    /// Image height [px].
    pub height: usize,
    /// Focal length along u [px].
    pub fx: f64,
    /// Focal length along v [px].
    pub fy: f64,
    /// Principal point u [px].
    pub cx: f64,
    /// Principal point v [px].
    pub cy: f64,
}

impl CameraModel {
    /// Square pixels with MuJoCo's symmetric frustum: `fy = (H/2) / tan(fovy/2)`, `fx = fy`.
    pub fn from_fovy(fovy_deg: f64, width: usize, height: usize) -> Self {
        let fy = (height as f64 / 2.0) / (fovy_deg.to_radians() / 2.0).tan();
        CameraModel {
            width,
            height,
            fx: fy,
            fy,
            cx: (width as f64 - 1.0) / 2.0,
            cy: (height as f64 - 1.0) / 2.0,
        }
    }

    /// Pixel → normalized.
    pub fn normalize(&self, p: PixelPoint) -> ImagePoint {
        ImagePoint {
            x: (p.u - self.cx) / self.fx,
            y: (p.v - self.cy) / self.fy,
        }
    }

    /// Normalized → pixel.
    pub fn to_pixel(&self, p: ImagePoint) -> PixelPoint {
        PixelPoint {
            u: self.cx + self.fx * p.x,
            v: self.cy + self.fy * p.y,
        }
    }

    /// Projects a point given in the optical frame; `None` behind the camera.
    pub fn project_optical(&self, p: &Point3<f64>) -> Option<(ImagePoint, f64)> {
        (p.z > 1e-9).then(|| {
            (
                ImagePoint {
                    x: p.x / p.z,
                    y: p.y / p.z,
                },
                p.z,
            )
        })
    }

    /// Projects a world point through the optical frame pose `world_from_optical`: the
    /// normalized point and its depth Z [m]; `None` behind the camera.
    pub fn project(
        &self,
        world_from_optical: &Isometry3<f64>,
        p_world: &Point3<f64>,
    ) -> Option<(ImagePoint, f64)> {
        self.project_optical(&world_from_optical.inverse_transform_point(p_world))
    }

    /// Whether a pixel lies inside the image.
    pub fn contains(&self, p: PixelPoint) -> bool {
        p.u >= -0.5
            && p.v >= -0.5
            && p.u <= self.width as f64 - 0.5
            && p.v <= self.height as f64 - 0.5
    }
}

/// `mujoco_camera_from_optical`: the rotation by π about x between the two camera conventions.
pub fn mujoco_camera_from_optical() -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::identity(),
        UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn xtion_intrinsics_from_45_degree_fovy() {
        let cam = CameraModel::from_fovy(45.0, 640, 480);
        assert!((cam.fy - 579.41).abs() < 0.01, "{}", cam.fy);
        assert_eq!((cam.cx, cam.cy), (319.5, 239.5));
        let p = PixelPoint { u: 12.25, v: 400.5 };
        let back = cam.to_pixel(cam.normalize(p));
        assert!((back.u - p.u).abs() < 1e-12 && (back.v - p.v).abs() < 1e-12);
    }

    #[test]
    fn a_point_on_the_line_of_sight_projects_to_the_centre_and_up_is_up() {
        let cam = CameraModel::from_fovy(45.0, 640, 480);
        // MuJoCo camera at the origin looking along world −z: its optical frame.
        let world_from_optical = mujoco_camera_from_optical();
        let (p, z) = cam
            .project(&world_from_optical, &Point3::new(0.0, 0.0, -2.0))
            .unwrap();
        assert!((cam.to_pixel(p).u - 319.5).abs() < 1e-12 && (z - 2.0).abs() < 1e-12);
        // A point above (+y of the MuJoCo camera) appears in the upper half (smaller v).
        let (p, _) = cam
            .project(&world_from_optical, &Point3::new(0.1, 0.2, -2.0))
            .unwrap();
        let px = cam.to_pixel(p);
        assert!(px.v < 239.5 && px.u > 319.5);
        assert!(cam
            .project(&world_from_optical, &Point3::new(0.0, 0.0, 1.0))
            .is_none());
    }
}
