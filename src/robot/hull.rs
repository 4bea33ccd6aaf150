//! Convex hulls of mesh geoms, and the signed distance between a hull and any collision shape by
//! GJK (separated) and EPA (overlapping), through parry3d: MuJoCo collides a mesh by its convex
//! hull too, so the distance means what MuJoCo's contacts mean.
//!
//! GJK asks a hull for its support point (the vertex farthest along a direction) a few times per
//! distance. parry scans every vertex; here the support climbs the hull's vertex graph (the edges
//! of its triangulated surface) from where the last call ended, to the neighbour farthest along
//! the direction, until none is farther. A linear function has no local maximum on a convex
//! polytope's vertex graph but the global one, so the vertex is the one the scan finds. Where a
//! neighbour ties within rounding (a face perpendicular to the direction, as GJK's last
//! directions are when a face is nearest), the climb walks the face for a higher vertex beyond
//! it, or else takes the first of its equals, as the scan does.

use std::cell::{Cell, RefCell};
use std::sync::Arc;

use nalgebra::{
    Isometry3, Matrix3, Point3, Rotation3, Translation3, Unit, UnitQuaternion, Vector3,
};
use parry3d_f64::math::DEFAULT_EPSILON;
use parry3d_f64::query::details::{
    contact_support_map_support_map, local_point_projection_on_support_map,
};
use parry3d_f64::query::gjk::VoronoiSimplex;
use parry3d_f64::query::Contact;
use parry3d_f64::shape::{
    Ball, Capsule, ConvexPolyhedron, Cuboid, Shape as ParryShape, SupportMap,
};

use crate::robot::geometry::Closest;

/// Farther than any two links can be [m]: parry reports every distance below it.
const FAR: f64 = 1e3;

/// A neighbour whose projection is within this fraction of the hull's size of the climb's best
/// ties with it: the scan decides (rounding of a flat face is ~1e-16 of it).
const TIE: f64 = 1e-12;

/// The most vertices of a face walked before the scan decides instead.
const PLATEAU: usize = 256;

/// Each hull vertex's neighbours on its triangulated surface, compressed: vertex `v`'s are
/// `adjacent[first[v]..first[v + 1]]`.
#[derive(Debug)]
struct VertexGraph {
    first: Vec<u32>,
    adjacent: Vec<u32>,
    /// The largest distance of a vertex from the geom's origin [m], the scale of [`TIE`].
    size: f64,
}

impl VertexGraph {
    fn new(shape: &ConvexPolyhedron) -> Self {
        let n = shape.points().len();
        let mut lists = vec![Vec::new(); n];
        // Every edge of the triangulation, merged coplanar ones too: each vertex keeps one.
        for e in shape.edges() {
            let (a, b) = (e.vertices[0], e.vertices[1]);
            lists[a as usize].push(b);
            lists[b as usize].push(a);
        }
        let mut first = Vec::with_capacity(n + 1);
        let mut adjacent = Vec::new();
        for list in &mut lists {
            list.sort_unstable();
            list.dedup();
            first.push(adjacent.len() as u32);
            adjacent.extend_from_slice(list);
        }
        first.push(adjacent.len() as u32);
        let size = shape
            .points()
            .iter()
            .map(|p| p.coords.norm())
            .fold(0.0, f64::max);
        VertexGraph {
            first,
            adjacent,
            size,
        }
    }

    fn neighbours(&self, v: usize) -> &[u32] {
        &self.adjacent[self.first[v] as usize..self.first[v + 1] as usize]
    }
}

/// A mesh geom's convex hull, in the geom's frame [m].
#[derive(Debug, Clone)]
pub struct Hull {
    shape: Arc<ConvexPolyhedron>,
    graph: Arc<VertexGraph>,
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
            graph: Arc::new(VertexGraph::new(&shape)),
            shape: Arc::new(shape),
            centre: centre.into(),
            reach,
        })
    }

    /// The index of the vertex farthest along `dir`, climbing from vertex `start`: the one
    /// parry's scan finds (the first of equals).
    pub fn support_index(&self, dir: &Vector3<f64>, start: u32) -> u32 {
        let points = self.shape.points();
        let dot = |v: u32| points[v as usize].coords.dot(dir);
        let tie = TIE * self.graph.size * dir.norm();
        let mut at = if (start as usize) < points.len() {
            start
        } else {
            0
        };
        let mut best = dot(at);
        let mut plateau: Vec<u32> = Vec::new();
        'climb: loop {
            loop {
                let mut next = at;
                for &n in self.graph.neighbours(at as usize) {
                    let d = dot(n);
                    if d > best {
                        best = d;
                        next = n;
                    }
                }
                if next == at {
                    break;
                }
                at = next;
            }
            let neighbours = self.graph.neighbours(at as usize);
            if neighbours.is_empty() {
                return parry3d_f64::utils::point_cloud_support_point_id(dir, points) as u32;
            }
            if neighbours.iter().all(|&n| dot(n) < best - tie) {
                return at;
            }
            // A face across the direction: walk it, for a higher vertex beyond it or all its
            // equals (the scan's pick is the first).
            plateau.clear();
            plateau.push(at);
            let mut i = 0;
            while i < plateau.len() {
                for &n in self.graph.neighbours(plateau[i] as usize) {
                    let d = dot(n);
                    if d > best {
                        (at, best) = (n, d);
                        continue 'climb;
                    }
                    if d >= best - tie && !plateau.contains(&n) {
                        if plateau.len() >= PLATEAU {
                            return parry3d_f64::utils::point_cloud_support_point_id(dir, points)
                                as u32;
                        }
                        plateau.push(n);
                    }
                }
                i += 1;
            }
            return plateau
                .iter()
                .copied()
                .filter(|&v| dot(v) == best)
                .min()
                .unwrap_or(at);
        }
    }
}

/// Where each support call of a hull's last query ended, by call. A query a tick later asks
/// nearly the same directions in the same order, so each call starts where its twin ended.
pub type Trail = Vec<u32>;

/// A hull's support map by climbing (see the module's docs), each call from its twin's end in
/// the trail (or else from where the last call ended).
struct Climber<'a> {
    hull: &'a Hull,
    trail: RefCell<Trail>,
    call: Cell<usize>,
    at: Cell<u32>,
}

impl<'a> Climber<'a> {
    fn new(hull: &'a Hull, trail: Trail) -> Self {
        Climber {
            hull,
            at: Cell::new(trail.first().copied().unwrap_or(0)),
            trail: RefCell::new(trail),
            call: Cell::new(0),
        }
    }
}

impl SupportMap for Climber<'_> {
    fn local_support_point(&self, dir: &Vector3<f64>) -> Point3<f64> {
        let k = self.call.get();
        self.call.set(k + 1);
        let mut trail = self.trail.borrow_mut();
        let i = self
            .hull
            .support_index(dir, trail.get(k).copied().unwrap_or(self.at.get()));
        match trail.get_mut(k) {
            Some(t) => *t = i,
            None => trail.push(i),
        }
        self.at.set(i);
        self.hull.shape.points()[i as usize]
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
    closest_from(a, pose_a, b, pose_b, &mut Default::default())
}

/// As [`closest`], the hulls' support points climbing from the ends of the calls in `trails`
/// (of `a`, of `b`; a primitive's stays empty), which are left with this query's: the last
/// tick's are the nearest starts for the next.
pub fn closest_from(
    a: &Solid,
    pose_a: &Isometry3<f64>,
    b: &Solid,
    pose_b: &Isometry3<f64>,
    trails: &mut [Trail; 2],
) -> Closest {
    let pos12 = pose_a.inv_mul(pose_b);
    // The routes parry's dispatcher takes for these shapes, with the climbing support.
    let contact = match (a, b) {
        (Solid::Hull(h), Solid::Sphere(r)) => hull_ball(&pos12, h, *r, &mut trails[0]),
        (Solid::Sphere(r), Solid::Hull(h)) => {
            hull_ball(&pos12.inverse(), h, *r, &mut trails[1]).map(|c| c.map(Contact::flipped))
        }
        (Solid::Hull(_), _) | (_, Solid::Hull(_)) => {
            let ma = Map::new(a, std::mem::take(&mut trails[0]));
            let mb = Map::new(b, std::mem::take(&mut trails[1]));
            let c = contact_support_map_support_map(&pos12, ma.get(), mb.get(), FAR);
            *trails = [ma.into_trail(), mb.into_trail()];
            Some(c)
        }
        _ => None,
    };
    match contact {
        Some(Some(mut c)) => {
            c.transform_by_mut(pose_a, pose_b);
            Closest {
                distance: c.dist,
                p1: c.point1,
                p2: c.point2,
                normal: c.normal1.into_inner(),
            }
        }
        // Beyond FAR no pair of one robot can be.
        Some(None) => far(pose_a, pose_b),
        None => parry_closest(a, pose_a, b, pose_b),
    }
}

/// A shape's support map, a hull's climbing.
enum Map<'a> {
    Ball(Ball),
    Capsule(Capsule),
    Cuboid(Cuboid),
    Hull(Climber<'a>),
}

impl<'a> Map<'a> {
    fn new(solid: &Solid<'a>, trail: Trail) -> Self {
        match solid {
            Solid::Sphere(r) => Map::Ball(Ball::new(*r)),
            Solid::Capsule(r, h) => Map::Capsule(Capsule::new_z(*h, *r)),
            Solid::Box(h) => Map::Cuboid(Cuboid::new(Vector3::from(*h))),
            Solid::Hull(hull) => Map::Hull(Climber::new(hull, trail)),
        }
    }

    fn get(&self) -> &dyn SupportMap {
        match self {
            Map::Ball(s) => s,
            Map::Capsule(s) => s,
            Map::Cuboid(s) => s,
            Map::Hull(s) => s,
        }
    }

    /// A hull's trail (empty for a primitive).
    fn into_trail(self) -> Trail {
        match self {
            Map::Hull(c) => c.trail.into_inner(),
            _ => Trail::new(),
        }
    }
}

/// parry's contact of a convex polyhedron and a ball (the ball's centre projected on the hull by
/// GJK), in the hull's frame; `None` when the centre lies on the surface, where parry takes the
/// normal of the feature it lies on.
fn hull_ball(
    pos12: &Isometry3<f64>,
    hull: &Hull,
    radius: f64,
    trail: &mut Trail,
) -> Option<Option<Contact>> {
    let climber = Climber::new(hull, std::mem::take(trail));
    let centre = Point3::from(pos12.translation.vector);
    let proj =
        local_point_projection_on_support_map(&climber, &mut VoronoiSimplex::new(), &centre, false);
    *trail = climber.trail.into_inner();
    let (dir1, len) = Unit::try_new_and_get(proj.point - centre, DEFAULT_EPSILON)?;
    let (dist, normal1) = if proj.is_inside {
        (-len - radius, dir1)
    } else {
        (len - radius, -dir1)
    };
    if dist > FAR {
        return Some(None);
    }
    let normal2 = pos12.inverse_transform_unit_vector(&-normal1);
    let point2 = Point3::from(*normal2 * radius);
    Some(Some(Contact::new(
        proj.point, point2, normal1, normal2, dist,
    )))
}

/// The answer for a pair beyond [`FAR`].
fn far(pose_a: &Isometry3<f64>, pose_b: &Isometry3<f64>) -> Closest {
    let gap = pose_b.translation.vector - pose_a.translation.vector;
    Closest {
        distance: FAR,
        p1: pose_a.translation.vector.into(),
        p2: pose_b.translation.vector.into(),
        normal: gap.try_normalize(0.0).unwrap_or(Vector3::z()),
    }
}

/// [`closest`] by parry's own dispatcher and support maps.
fn parry_closest(
    a: &Solid,
    pose_a: &Isometry3<f64>,
    b: &Solid,
    pose_b: &Isometry3<f64>,
) -> Closest {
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
        _ => far(pose_a, pose_b),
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
    fn the_climb_finds_the_vertex_the_scan_finds_from_any_start_across_flat_faces_too() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
        // A round cloud, and a box with points on its flat faces (ties along its axes).
        let round: Vec<[f64; 3]> = (0..400)
            .map(|_| [0.0; 3].map(|_: f64| rng.gen_range(-1.0..1.0)))
            .filter(|p| p.iter().map(|v| v * v).sum::<f64>() < 1.0)
            .map(|p| [0.1 * p[0], 0.04 * p[1], 0.2 * p[2]])
            .collect();
        let mut flat = Vec::new();
        for x in [-0.05, 0.0, 0.05] {
            for y in [-0.03, 0.0, 0.03] {
                for z in [-0.1, -0.02, 0.1] {
                    flat.push([x, y, z]);
                }
            }
        }
        for vertices in [round, flat] {
            let hull = Hull::new(&vertices).unwrap();
            let points = hull.shape.points();
            let mut climbed = 0;
            for k in 0..2000 {
                let dir = if k % 4 == 0 {
                    // Axis directions: faces perpendicular to them.
                    let mut d = Vector3::zeros();
                    d[k / 4 % 3] = if k % 8 == 0 { 1.0 } else { -1.0 };
                    d
                } else {
                    Vector3::from([0.0; 3].map(|_: f64| rng.gen_range(-1.0..1.0)))
                };
                let start = rng.gen_range(0..points.len() as u32 + 2);
                let scan = parry3d_f64::utils::point_cloud_support_point_id(&dir, points);
                let climb = hull.support_index(&dir, start) as usize;
                // The same vertex, the first of equals on a face across the direction.
                assert_eq!(climb, scan, "direction {dir:?} from vertex {start}");
                climbed += (climb != start as usize) as usize;
            }
            assert!(climbed > 1000, "{climbed}");
        }
    }

    #[test]
    fn the_climbing_distance_is_parrys() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(2);
        let vertices: Vec<[f64; 3]> = (0..300)
            .map(|_| {
                let p = [0.0; 3].map(|_: f64| rng.gen_range(-1.0..1.0));
                let n = p.iter().map(|v| v * v).sum::<f64>().sqrt();
                [0.08 * p[0] / n, 0.05 * p[1] / n, 0.15 * p[2] / n]
            })
            .collect();
        let hull = Hull::new(&vertices).unwrap();
        let solids = [
            Solid::Hull(&hull),
            Solid::Sphere(0.03),
            Solid::Capsule(0.02, 0.1),
            Solid::Box([0.05, 0.02, 0.04]),
        ];
        let mut trails = Default::default();
        for k in 0..400 {
            let other = &solids[k % 4];
            let q = UnitQuaternion::from_euler_angles(
                rng.gen_range(-3.0..3.0),
                rng.gen_range(-1.5..1.5),
                rng.gen_range(-3.0..3.0),
            );
            let x = Vector3::from([0.0; 3].map(|_: f64| rng.gen_range(-0.3..0.3)));
            let (pa, pb) = (
                pose(Point3::origin(), &Matrix3::identity()),
                pose(Point3::from(x), q.to_rotation_matrix().matrix()),
            );
            for (a, b, pa, pb) in [(&solids[0], other, &pa, &pb), (other, &solids[0], &pb, &pa)] {
                let ours = closest_from(a, pa, b, pb, &mut trails);
                let theirs = parry_closest(a, pa, b, pb);
                assert!(
                    (ours.distance - theirs.distance).abs() <= 1e-12
                        && (ours.p1 - theirs.p1).norm() <= 1e-9
                        && (ours.normal - theirs.normal).norm() <= 1e-9,
                    "{ours:?} against parry's {theirs:?}"
                );
            }
        }
    }

    #[test]
    fn flat_vertex_sets_have_no_hull() {
        assert!(Hull::new(&[[0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]).is_none());
    }
}
