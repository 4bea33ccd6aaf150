//! Where the four-dot pattern goes in a scene around a profile's robot: in front of its camera
//! on the half-way line of sight of the default yaw task, scaled to cover the share of the image
//! it covers for COMAN, or where the profile puts it.

use nalgebra::{Isometry3, Point3, UnitQuaternion, Vector3};

use crate::robot::profile::PatternSpec;

/// COMAN's pattern: a 0.3 m square 2 m away, seen with a 45° vertical field of view.
const COMAN_PATTERN: (f64, f64, f64) = (0.3, 2.0, 45.0);
/// Half the default yaw target: the pattern is centred on the half-way line of sight, as for COMAN.
const HALF_TURN: f64 = 0.4;

/// The pattern's pose (local x right and y up as the camera sees it, z towards the camera) and
/// its square's side [m].
pub struct Pattern {
    /// The pose in the cabin.
    pub pose: Isometry3<f64>,
    /// The side of the dots' square [m].
    pub side: f64,
    /// A placement given in the profile, written as given.
    explicit: Option<([f64; 3], [f64; 6])>,
}

impl Pattern {
    /// Its body's MJCF `pos` and `xyaxes`.
    pub fn placement(&self) -> (String, String) {
        let nums = crate::scene::compose::nums;
        match self.explicit {
            Some((p, a)) => (nums(&p), nums(&a)),
            None => {
                let r = self.pose.rotation.to_rotation_matrix();
                let (x, y) = (r.matrix().column(0), r.matrix().column(1));
                (
                    nums(self.pose.translation.vector.as_slice()),
                    format!("{} {}", nums(x.as_slice()), nums(y.as_slice())),
                )
            }
        }
    }
}

/// The pattern for a camera at `optical` (optical frame: x right, y down, z forward) with a
/// vertical field of view of `fovy_deg`, as `spec` asks; why it fits nowhere, if it does not.
pub fn place(
    spec: &PatternSpec,
    optical: &Isometry3<f64>,
    fovy_deg: f64,
) -> Result<Pattern, String> {
    let (side0, distance0, fovy0) = COMAN_PATTERN;
    let side_at = |distance: f64| {
        spec.size.unwrap_or(
            side0 * (distance / distance0) * (fovy_deg.to_radians() / 2.0).tan()
                / (fovy0.to_radians() / 2.0).tan(),
        )
    };
    if let (Some(pos), Some(axes)) = (spec.pos, spec.xyaxes) {
        let distance = spec.distance.unwrap_or(distance0);
        return Ok(Pattern {
            pose: Isometry3::identity(),
            side: side_at(distance),
            explicit: Some((pos, axes)),
        });
    }
    let turn = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), HALF_TURN);
    let camera = Isometry3::from_parts(
        (turn * optical.translation.vector).into(),
        turn * optical.rotation,
    );
    let forward = camera.rotation * Vector3::z();
    // Optical x right, y down: the panel's x is the camera's x, its y the camera's −y.
    let rotation =
        camera.rotation * UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI);
    let at = |distance: f64| {
        Isometry3::from_parts(
            (camera.translation.vector + distance * forward).into(),
            rotation,
        )
    };
    // COMAN's 2 m unless it does not fit: then nearer, by 5 cm steps down to 1 m, with the
    // pattern scaled to cover the same share of the image.
    let tries: Vec<f64> = match spec.distance {
        Some(d) => vec![d],
        None => (0..=20).map(|k| distance0 - 0.05 * k as f64).collect(),
    };
    let mut last = String::new();
    for d in tries {
        match check_fits(&at(d), side_at(d), d) {
            Ok(()) => {
                return Ok(Pattern {
                    pose: at(d),
                    side: side_at(d),
                    explicit: None,
                })
            }
            Err(e) => last = e,
        }
    }
    Err(last)
}

/// The panel's corners lie inside the cabin.
fn check_fits(pose: &Isometry3<f64>, side: f64, distance: f64) -> Result<(), String> {
    let half = 0.25 / 0.3 * side;
    for (x, y) in [(-half, -half), (half, -half), (half, half), (-half, half)] {
        let p = pose * Point3::new(x, y, 0.0);
        if p.x.abs() > 1.97 || p.y.abs() > 1.97 || p.z.abs() > 1.47 {
            return Err(format!(
                "the pattern, {distance} m in front of the camera, does not fit in the 4 × 4 × 3 m cabin (a corner at {:.2} {:.2} {:.2} m): set a smaller [pattern] distance",
                p.x, p.y, p.z
            ));
        }
    }
    Ok(())
}
