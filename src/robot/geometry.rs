//! Geometry: the robot's collision primitives as swept cores (a point, a segment or a box, grown by a
//! radius) and the exact distance between two of them, with the closest points.
//!
//! Sphere = point + r, capsule = segment + r, box = box + 0; a cylinder is bounded by the capsule
//! of its radius and half-length and an ellipsoid by the sphere of its largest semi-axis (both
//! conservative: they never report a distance larger than the true one). The distance between two
//! cores is exact, in closed form: point–point, point–segment, segment–segment; point–box by
//! clamping; segment–box by minimising the piecewise quadratic squared distance along the segment;
//! box–box from the edges of one against the other box and the vertices of the other against the
//! first (the closest pair of two convex polytopes lies on a vertex–face or an edge–edge pair).
//! Then `d = ‖x₂ − x₁‖ − r₁ − r₂`, exact also when the sphere-swept parts overlap. Cores that
//! intersect (a box inside another, a segment through a box) are not measured: their distance is
//! `−r₁ − r₂` whatever the depth (0 for two boxes), which says "overlapping", not how deep.
//!
//! Why not MuJoCo's own collision functions with a margin: they are built for contacts, return
//! several points for parallel capsules and faces, and cost a `mj_collision` per query; these
//! closed forms give one closest pair, deterministically, on the controller's own model.

use nalgebra::{Matrix3, Point3, Vector3};

/// The core of a primitive, in world coordinates [m].
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Core {
    /// A point.
    Point(Point3<f64>),
    /// The segment from `a` to `b`.
    Segment(Point3<f64>, Point3<f64>),
    /// A box.
    Box(Cuboid),
}

/// A box: centre, rotation (columns = the box's axes in the world) and half-extents [m].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cuboid {
    /// Centre.
    pub centre: Point3<f64>,
    /// World from box axes.
    pub rotation: Matrix3<f64>,
    /// Half-extents along the box's axes.
    pub half: Vector3<f64>,
}

/// A collision primitive: a core grown by `radius` [m].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Shape {
    /// The core.
    pub core: Core,
    /// The radius swept around it.
    pub radius: f64,
}

/// The distance between two shapes and where it is taken.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Closest {
    /// Signed distance [m] (negative: penetration).
    pub distance: f64,
    /// The point of the first shape's surface nearest the second [m].
    pub p1: Point3<f64>,
    /// The point of the second shape's surface nearest the first [m].
    pub p2: Point3<f64>,
    /// Unit normal from the first shape to the second.
    pub normal: Vector3<f64>,
}

impl Core {
    /// A representative inner point (for the direction between intersecting cores).
    fn centre(&self) -> Point3<f64> {
        match *self {
            Core::Point(p) => p,
            Core::Segment(a, b) => Point3::from((a.coords + b.coords) * 0.5),
            Core::Box(b) => b.centre,
        }
    }
}

/// Closest points of the two cores (x₁ on `a`, x₂ on `b`), or `None` if the cores intersect.
fn core_points(a: &Core, b: &Core) -> Option<(Point3<f64>, Point3<f64>)> {
    use Core::*;
    match (a, b) {
        (Point(p), Point(q)) => Some((*p, *q)),
        (Point(p), Segment(s, t)) => Some((*p, point_segment(p, s, t))),
        (Segment(s, t), Point(p)) => Some((point_segment(p, s, t), *p)),
        (Segment(p1, q1), Segment(p2, q2)) => Some(segment_segment(p1, q1, p2, q2)),
        (Point(p), Box(b)) => point_box(p, b).map(|q| (*p, q)),
        (Box(a), Point(p)) => point_box(p, a).map(|q| (q, *p)),
        (Segment(s, t), Box(b)) => segment_box(s, t, b),
        (Box(a), Segment(s, t)) => segment_box(s, t, a).map(|(x, y)| (y, x)),
        (Box(a), Box(b)) => box_box(a, b),
    }
}

/// The signed distance between two shapes, the closest points and the normal from `a` to `b`.
pub fn closest(a: &Shape, b: &Shape) -> Closest {
    let (x1, x2, separated) = match core_points(&a.core, &b.core) {
        Some((x1, x2)) => (x1, x2, true),
        None => (a.core.centre(), b.core.centre(), false),
    };
    let gap = x2 - x1;
    let length = gap.norm();
    let normal = if length > 0.0 {
        gap / length
    } else {
        // Coincident cores: any direction is as good; z keeps it deterministic.
        Vector3::z()
    };
    // Intersecting cores (boxes inside each other): the centres' direction, zero core distance.
    let core_distance = if separated { length } else { 0.0 };
    Closest {
        distance: core_distance - a.radius - b.radius,
        p1: x1 + normal * a.radius,
        p2: x2 - normal * b.radius,
        normal,
    }
}

/// The point of segment `s t` nearest `p`.
fn point_segment(p: &Point3<f64>, s: &Point3<f64>, t: &Point3<f64>) -> Point3<f64> {
    let d = t - s;
    let len2 = d.norm_squared();
    if len2 == 0.0 {
        return *s;
    }
    let u = ((p - s).dot(&d) / len2).clamp(0.0, 1.0);
    s + d * u
}

/// Closest points of segments `p1 q1` and `p2 q2` (Ericson, *Real-Time Collision Detection*
/// 5.1.9); parallel segments that overlap take the middle of the overlap, so the pair does not
/// jump from end to end as they slide.
fn segment_segment(
    p1: &Point3<f64>,
    q1: &Point3<f64>,
    p2: &Point3<f64>,
    q2: &Point3<f64>,
) -> (Point3<f64>, Point3<f64>) {
    let d1 = q1 - p1;
    let d2 = q2 - p2;
    let r = p1 - p2;
    let a = d1.norm_squared();
    let e = d2.norm_squared();
    let f = d2.dot(&r);
    if a == 0.0 && e == 0.0 {
        return (*p1, *p2);
    }
    if a == 0.0 {
        return (*p1, p2 + d2 * (f / e).clamp(0.0, 1.0));
    }
    let c = d1.dot(&r);
    if e == 0.0 {
        return (p1 + d1 * (-c / a).clamp(0.0, 1.0), *p2);
    }
    let b = d1.dot(&d2);
    let denom = a * e - b * b;
    let mut s = if denom > 1e-12 * a * e {
        ((b * f - c * e) / denom).clamp(0.0, 1.0)
    } else {
        // Parallel: the middle of the overlap of segment 2's projection on segment 1, if any.
        let (sa, sb) = (-c / a, (b - c) / a);
        let (lo, hi) = (sa.min(sb).max(0.0), sa.max(sb).min(1.0));
        if lo <= hi {
            0.5 * (lo + hi)
        } else {
            0.0
        }
    };
    let mut t = (b * s + f) / e;
    if t < 0.0 {
        t = 0.0;
        s = (-c / a).clamp(0.0, 1.0);
    } else if t > 1.0 {
        t = 1.0;
        s = ((b - c) / a).clamp(0.0, 1.0);
    }
    (p1 + d1 * s, p2 + d2 * t)
}

/// The point of box `b` nearest `p`, or `None` if `p` is inside.
fn point_box(p: &Point3<f64>, b: &Cuboid) -> Option<Point3<f64>> {
    let (c, r, h) = (b.centre, b.rotation, b.half);
    let local = r.transpose() * (p - c);
    let clamped = Vector3::new(
        local.x.clamp(-h.x, h.x),
        local.y.clamp(-h.y, h.y),
        local.z.clamp(-h.z, h.z),
    );
    if clamped == local {
        return None;
    }
    Some(c + r * clamped)
}

/// The box's 8 vertices, in world coordinates.
fn vertices(b: &Cuboid) -> [Point3<f64>; 8] {
    let (c, r, h) = (b.centre, b.rotation, b.half);
    std::array::from_fn(|k| {
        let s = |bit: usize| if k & (1 << bit) != 0 { 1.0 } else { -1.0 };
        c + r * Vector3::new(s(0) * h.x, s(1) * h.y, s(2) * h.z)
    })
}

/// The box's 12 edges, as vertex index pairs of [`vertices`].
const EDGES: [(usize, usize); 12] = [
    (0, 1),
    (2, 3),
    (4, 5),
    (6, 7),
    (0, 2),
    (1, 3),
    (4, 6),
    (5, 7),
    (0, 4),
    (1, 5),
    (2, 6),
    (3, 7),
];

/// Keeps the closer of two candidate pairs.
fn nearer(best: &mut Option<(Point3<f64>, Point3<f64>, f64)>, pair: (Point3<f64>, Point3<f64>)) {
    let d2 = (pair.1 - pair.0).norm_squared();
    if best.is_none_or(|(_, _, b)| d2 < b) {
        *best = Some((pair.0, pair.1, d2));
    }
}

/// Closest points of segment `s t` (first) and box `b` (second), `None` if they meet.
///
/// In the box's frame the squared distance from `p(u) = s + u (t − s)` to the box is convex and
/// piecewise quadratic in `u`: between the values where a coordinate of `p` crosses a face plane
/// the clamped coordinates do not change, so on each of those (at most seven) pieces the minimum
/// is a closed form. The least of them is the exact distance.
fn segment_box(s: &Point3<f64>, t: &Point3<f64>, b: &Cuboid) -> Option<(Point3<f64>, Point3<f64>)> {
    let (c, r, h) = (b.centre, b.rotation, b.half);
    let p0 = r.transpose() * (s - c);
    let d = r.transpose() * (t - s);
    // The pieces' ends: 0, 1 and every crossing of a face plane inside (0, 1).
    let mut cuts = [0.0f64; 8];
    let mut n = 0;
    cuts[n] = 0.0;
    n += 1;
    for i in 0..3 {
        if d[i] != 0.0 {
            for bound in [-h[i], h[i]] {
                let u = (bound - p0[i]) / d[i];
                if u > 0.0 && u < 1.0 {
                    cuts[n] = u;
                    n += 1;
                }
            }
        }
    }
    cuts[n] = 1.0;
    n += 1;
    let cuts = &mut cuts[..n];
    cuts.sort_by(f64::total_cmp);
    let mut best: Option<(f64, f64)> = None;
    for w in cuts.windows(2) {
        let (lo, hi) = (w[0], w[1]);
        // Which coordinates are beyond the box on this piece, and at which face.
        let mid = p0 + d * (0.5 * (lo + hi));
        let (mut a2, mut a1) = (0.0, 0.0);
        for i in 0..3 {
            let face = if mid[i] > h[i] {
                h[i]
            } else if mid[i] < -h[i] {
                -h[i]
            } else {
                continue;
            };
            // (p0_i + u d_i − face)²
            a2 += d[i] * d[i];
            a1 += d[i] * (p0[i] - face);
        }
        let u = if a2 > 0.0 {
            (-a1 / a2).clamp(lo, hi)
        } else {
            lo
        };
        let p = p0 + d * u;
        let q = Vector3::new(
            p.x.clamp(-h.x, h.x),
            p.y.clamp(-h.y, h.y),
            p.z.clamp(-h.z, h.z),
        );
        let d2 = (p - q).norm_squared();
        if best.is_none_or(|(_, b)| d2 < b) {
            best = Some((u, d2));
        }
    }
    let (u, d2) = best.expect("there is at least one piece");
    if d2 == 0.0 {
        return None;
    }
    let p = p0 + d * u;
    let q = Vector3::new(
        p.x.clamp(-h.x, h.x),
        p.y.clamp(-h.y, h.y),
        p.z.clamp(-h.z, h.z),
    );
    Some((c + r * p, c + r * q))
}

/// Whether two boxes overlap (separating-axis test on the 15 axes).
fn boxes_overlap(a: &Cuboid, b: &Cuboid) -> bool {
    let d = b.centre - a.centre;
    let radius = |axis: &Vector3<f64>, box_: &Cuboid| {
        (0..3)
            .map(|i| box_.half[i] * box_.rotation.column(i).dot(axis).abs())
            .sum::<f64>()
    };
    let separates = |axis: Vector3<f64>| {
        axis.norm_squared() > 1e-18 && d.dot(&axis).abs() > radius(&axis, a) + radius(&axis, b)
    };
    for i in 0..3 {
        if separates(a.rotation.column(i).into_owned())
            || separates(b.rotation.column(i).into_owned())
        {
            return false;
        }
        for j in 0..3 {
            if separates(a.rotation.column(i).cross(&b.rotation.column(j))) {
                return false;
            }
        }
    }
    true
}

/// Closest points of two boxes, `None` if they overlap: each edge of `a` against box `b` (its
/// vertices and edge–edge pairs) and each vertex of `b` against box `a` (vertex–face pairs the
/// other way).
fn box_box(a: &Cuboid, b: &Cuboid) -> Option<(Point3<f64>, Point3<f64>)> {
    if boxes_overlap(a, b) {
        return None;
    }
    let mut best = None;
    let va = vertices(a);
    for (i, j) in EDGES {
        nearer(&mut best, segment_box(&va[i], &va[j], b)?);
    }
    for p in &vertices(b) {
        nearer(&mut best, (point_box(p, a)?, *p));
    }
    best.map(|(x, y, _)| (x, y))
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Rotation3, Vector3};

    fn capsule(a: [f64; 3], b: [f64; 3], r: f64) -> Shape {
        Shape {
            core: Core::Segment(Point3::from(a), Point3::from(b)),
            radius: r,
        }
    }

    fn sphere(c: [f64; 3], r: f64) -> Shape {
        Shape {
            core: Core::Point(Point3::from(c)),
            radius: r,
        }
    }

    fn cuboid(c: [f64; 3], axis_angle: [f64; 3], h: [f64; 3]) -> Shape {
        Shape {
            core: Core::Box(Cuboid {
                centre: Point3::from(c),
                rotation: Rotation3::new(Vector3::from(axis_angle)).into_inner(),
                half: Vector3::from(h),
            }),
            radius: 0.0,
        }
    }

    fn close(a: f64, b: f64) {
        assert!((a - b).abs() < 1e-12, "{a} vs {b}");
    }

    #[test]
    fn parallel_capsules_are_their_axes_apart_less_the_radii() {
        let a = capsule([0.0, 0.0, 0.0], [0.0, 0.0, 1.0], 0.1);
        let b = capsule([0.5, 0.0, 0.3], [0.5, 0.0, 1.6], 0.05);
        let c = closest(&a, &b);
        close(c.distance, 0.35);
        close(c.normal.x, 1.0);
        // The middle of the overlap [0.3, 1.0].
        close(c.p1.z, 0.65);
        close(c.p2.z, 0.65);
    }

    #[test]
    fn crossing_capsules_meet_at_their_common_perpendicular() {
        let a = capsule([-1.0, 0.0, 0.0], [1.0, 0.0, 0.0], 0.1);
        let b = capsule([0.2, -1.0, 0.7], [0.2, 1.0, 0.7], 0.2);
        let c = closest(&a, &b);
        close(c.distance, 0.4);
        close(c.p1.x, 0.2);
        close(c.p2.z, 0.5);
        // Overlapping capsules give a negative, still exact, distance.
        let b = capsule([0.2, -1.0, 0.25], [0.2, 1.0, 0.25], 0.2);
        close(closest(&a, &b).distance, -0.05);
    }

    #[test]
    fn a_capsule_above_a_box_face_and_beside_an_edge() {
        let b = cuboid([0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [0.5, 0.3, 0.2]);
        // Parallel to the top face, above it.
        let c = closest(&capsule([-0.2, 0.0, 0.5], [0.2, 0.1, 0.5], 0.05), &b);
        close(c.distance, 0.25);
        close(c.normal.z, -1.0);
        // Skew past the edge x = 0.5, z = 0.2: the closest point of the box is on that edge.
        let c = closest(&capsule([0.8, -1.0, 0.5], [0.8, 1.0, 0.5], 0.0), &b);
        close(c.distance, (0.3f64 * 0.3 + 0.3 * 0.3).sqrt());
        close(c.p2.x, 0.5);
        close(c.p2.z, 0.2);
        // Through the box: the cores meet.
        let c = closest(&capsule([-1.0, 0.0, 0.0], [1.0, 0.0, 0.0], 0.05), &b);
        assert!(c.distance < 0.0);
    }

    #[test]
    fn two_boxes_face_to_face_and_edge_to_edge() {
        let a = cuboid([0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [0.5, 0.5, 0.5]);
        let b = cuboid([1.3, 0.2, 0.0], [0.0, 0.0, 0.0], [0.5, 0.5, 0.5]);
        close(closest(&a, &b).distance, 0.3);
        // Turned 45° about z and shifted along the diagonal: its edge faces a's edge.
        let b = cuboid(
            [2.0, 0.0, 0.0],
            [0.0, 0.0, std::f64::consts::FRAC_PI_4],
            [0.5, 0.5, 0.5],
        );
        close(closest(&a, &b).distance, 2.0 - 0.5 - 0.5 * 2f64.sqrt());
    }

    #[test]
    fn a_sphere_off_a_box_corner() {
        let b = cuboid([0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [0.1, 0.2, 0.3]);
        let c = closest(&sphere([0.4, 0.6, 0.7], 0.1), &b);
        close(c.distance, (0.09f64 + 0.16 + 0.16).sqrt() - 0.1);
        close(
            closest(
                &sphere([0.0, 0.0, 1.0], 0.25),
                &sphere([0.0, 0.0, 0.0], 0.5),
            )
            .distance,
            0.25,
        );
    }
}
