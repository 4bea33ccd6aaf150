//! Convex hulls of mesh geoms, and the signed distance between a hull and any collision shape by
//! GJK (separated) and EPA (overlapping), through parry3d: MuJoCo collides a mesh by its convex
//! hull too, so the distance means what MuJoCo's contacts mean.

use std::sync::Arc;

use nalgebra::{Isometry3, Matrix3, Point3, Rotation3, Translation3, UnitQuaternion, Vector3};
use parry3d_f64::shape::{Ball, Capsule, ConvexPolyhedron, Cuboid, Shape as ParryShape};

use crate::robot::geometry::Closest;

/// Farther than any two links can be [m]: parry reports every distance below it.
const FAR: f64 = 1e3;

/// A mesh geom's convex hull, in the geom's frame [m].
#[derive(Debug, Clone)]
pub struct Hull {
    shape: Arc<ConvexPolyhedron>,
    /// The centre of the vertices' bounding box, in the geom's frame [m]: a mesh's origin is
    /// often at one end of its link (a URDF link's frame sits on its joint).
    pub centre: [f64; 3],
    /// The largest distance of a vertex from `centre` [m].
    pub reach: f64,
}

impl Hull {
    /// The hull of `vertices`, or `None` if they span no volume (fewer than 4, or flat).
    pub fn new(vertices: &[[f64; 3]]) -> Option<Self> {
        let points: Vec<Point3<f64>> = vertices.iter().map(|v| Point3::from(*v)).collect();
        if points.len() < 4 {
            return None;
        }
        let (mut lo, mut hi) = (points[0].coords, points[0].coords);
        for p in &points {
            lo = lo.inf(&p.coords);
            hi = hi.sup(&p.coords);
        }
        let centre = (lo + hi) * 0.5;
        let reach = points
            .iter()
            .map(|p| (p.coords - centre).norm())
            .fold(0.0, f64::max);
        // parry's fallible hull: None for flat or degenerate vertex sets.
        let shape = ConvexPolyhedron::from_convex_hull(&points)?;
        Some(Hull {
            shape: Arc::new(shape),
            centre: centre.into(),
            reach,
        })
    }
}

/// A collision shape as parry sees it, in its geom's frame.
#[derive(Debug, Clone)]
pub enum Solid<'a> {
    /// A sphere of this radius.
    Sphere(f64),
    /// A capsule along z: radius, half-length.
    Capsule(f64, f64),
    /// A box of these half-extents.
    Box([f64; 3]),
    /// A mesh's convex hull.
    Hull(&'a Hull),
}

/// The geom's pose: centre and rotation (columns = the geom's axes in the world).
pub fn pose(centre: Point3<f64>, rotation: &Matrix3<f64>) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::from(centre.coords),
        UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(*rotation)),
    )
}

/// The signed distance (negative: penetration depth, by EPA), the closest points in the world
/// and the unit normal from `a` to `b`.
pub fn closest(a: &Solid, pose_a: &Isometry3<f64>, b: &Solid, pose_b: &Isometry3<f64>) -> Closest {
    let (ball_a, capsule_a, cuboid_a);
    let (ball_b, capsule_b, cuboid_b);
    let shape_a: &dyn ParryShape = match a {
        Solid::Sphere(r) => {
            ball_a = Ball::new(*r);
            &ball_a
        }
        Solid::Capsule(r, h) => {
            capsule_a = Capsule::new_z(*h, *r);
            &capsule_a
        }
        Solid::Box(h) => {
            cuboid_a = Cuboid::new(Vector3::from(*h));
            &cuboid_a
        }
        Solid::Hull(hull) => hull.shape.as_ref(),
    };
    let shape_b: &dyn ParryShape = match b {
        Solid::Sphere(r) => {
            ball_b = Ball::new(*r);
            &ball_b
        }
        Solid::Capsule(r, h) => {
            capsule_b = Capsule::new_z(*h, *r);
            &capsule_b
        }
        Solid::Box(h) => {
            cuboid_b = Cuboid::new(Vector3::from(*h));
            &cuboid_b
        }
        Solid::Hull(hull) => hull.shape.as_ref(),
    };
    match parry3d_f64::query::contact(pose_a, shape_a, pose_b, shape_b, FAR) {
        Ok(Some(c)) => Closest {
            distance: c.dist,
            p1: c.point1,
            p2: c.point2,
            normal: c.normal1.into_inner(),
        },
        // Convex shapes are always supported; beyond FAR no pair of one robot can be.
        _ => {
            let gap = pose_b.translation.vector - pose_a.translation.vector;
            Closest {
                distance: FAR,
                p1: pose_a.translation.vector.into(),
                p2: pose_b.translation.vector.into(),
                normal: gap.try_normalize(0.0).unwrap_or(Vector3::z()),
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cube(s: f64) -> Hull {
        let mut v = Vec::new();
        for x in [-s, s] {
            for y in [-s, s] {
                for z in [-s, s] {
                    v.push([x, y, z]);
                }
            }
        }
        Hull::new(&v).unwrap()
    }

    #[test]
    fn a_hull_off_its_origin_is_bounded_about_its_own_centre() {
        // A 0.3 m link drawn from its joint at the origin down to z = -0.3.
        let mut v = Vec::new();
        for x in [-0.02, 0.02] {
            for y in [-0.02, 0.02] {
                for z in [0.0, -0.3] {
                    v.push([x, y, z]);
                }
            }
        }
        let hull = Hull::new(&v).unwrap();
        assert_eq!(hull.centre, [0.0, 0.0, -0.15]);
        let corner = (0.02f64 * 0.02 * 2.0 + 0.15 * 0.15).sqrt();
        assert!((hull.reach - corner).abs() < 1e-15, "{}", hull.reach);
        // Every vertex is within reach of the centre, so the sphere holds the hull.
        for p in &v {
            let d = ((p[0] - hull.centre[0]).powi(2)
                + (p[1] - hull.centre[1]).powi(2)
                + (p[2] - hull.centre[2]).powi(2))
            .sqrt();
            assert!(d <= hull.reach + 1e-15);
        }
    }

    #[test]
    fn a_cube_hull_is_as_far_from_a_sphere_as_the_box_is() {
        let hull = cube(0.1);
        let at = |x: f64| pose(Point3::new(x, 0.0, 0.0), &Matrix3::identity());
        let c = closest(
            &Solid::Hull(&hull),
            &at(0.0),
            &Solid::Sphere(0.05),
            &at(0.4),
        );
        assert!((c.distance - 0.25).abs() < 1e-9, "{c:?}");
        assert!((c.normal.x - 1.0).abs() < 1e-9);
        let c = closest(
            &Solid::Hull(&hull),
            &at(0.0),
            &Solid::Box([0.1; 3]),
            &at(0.15),
        );
        assert!((c.distance + 0.05).abs() < 1e-9, "overlap by EPA: {c:?}");
    }

    #[test]
    fn flat_vertex_sets_have_no_hull() {
        assert!(Hull::new(&[[0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]).is_none());
    }
}
