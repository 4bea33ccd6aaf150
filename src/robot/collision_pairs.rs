//! CollisionPairs: the pairs of the robot's collision geoms that may touch, by MuJoCo's own
//! filter, and their distances at a configuration.
//!
//! The filter is the one `mj_collision` applies (so the pairs are the ones the contact report
//! can name): both geoms on the robot, `contype`/`conaffinity` compatible, on different weld
//! bodies, not a body and its parent (unless the model disables that filter), and not in the
//! model's `<contact><exclude>` list. Pairs that no joint can move relative to each other (a
//! sphere centred on the axes of the joints between it and its neighbour, such as COMAN's
//! shoulders against its chest) are left out too: their distance is a constant of the model,
//! which no constraint can change and no motion can make smaller. They are found by their
//! distance gradient, which vanishes at every one of [`RIGID_SAMPLES`] sampled postures.

use std::sync::Arc;

use nalgebra::{Matrix3, Point3, Vector3};

use crate::mujoco::{BodyId, Data, GeomId, GeomType, Model, MujocoError, ObjectId, ObjectKind};
use crate::robot::distance_bound::{DistanceMemory, RelativePose};
use crate::robot::geometry::{closest, Closest, Core, Cuboid, Shape};
use crate::robot::hull::{self, Hull, Solid, Trail};

/// What the reports say when a mesh is among the collision geoms.
pub const MESH_DISTANCES: &str = "meshes by their convex hulls, GJK/EPA (parry3d), as MuJoCo collides them; primitives in closed form";

/// Postures at which a pair's distance gradient is sampled to tell a rigid pair.
pub const RIGID_SAMPLES: usize = 8;

/// How a geom's core is built from its pose and size.
#[derive(Debug, Clone)]
enum Primitive {
    /// A sphere of this radius (also the bound of an ellipsoid).
    Sphere(f64),
    /// A capsule of this radius and half-length (also the bound of a cylinder).
    Capsule(f64, f64),
    /// A box of these half-extents.
    Box([f64; 3]),
    /// A mesh, by its convex hull (as MuJoCo collides it).
    Hull(Hull),
}

/// The primitive of a geom, or an error naming a shape the distances do not cover.
fn primitive(model: &Model, id: GeomId) -> Result<Primitive, MujocoError> {
    let size = model.geom_size(id);
    Ok(match model.geom_type(id)? {
        GeomType::Sphere => Primitive::Sphere(size[0]),
        GeomType::Ellipsoid => Primitive::Sphere(size[0].max(size[1]).max(size[2])),
        GeomType::Capsule | GeomType::Cylinder => Primitive::Capsule(size[0], size[1]),
        GeomType::Box => Primitive::Box(size),
        GeomType::Mesh => {
            let hull = model
                .geom_mesh_vertices(id)
                .and_then(|v| Hull::new(&v))
                .ok_or_else(|| MujocoError::Value {
                    what: format!(
                        "mesh of collision geom '{}' on body '{}'",
                        model.name_of(ObjectKind::Geom, id.index()),
                        model.name_of(ObjectKind::Body, model.geom_body(id).index())
                    ),
                    value: "no volume".into(),
                    valid: "a mesh whose vertices span a volume (its convex hull is what collides)",
                })?;
            Primitive::Hull(hull)
        }
        other => {
            return Err(MujocoError::Value {
                what: format!(
                    "type of collision geom '{}' on body '{}'",
                    model.name_of(ObjectKind::Geom, id.index()),
                    model.name_of(ObjectKind::Body, model.geom_body(id).index())
                ),
                value: format!("{other:?}"),
                valid: "sphere, capsule, box or mesh (cylinders and ellipsoids are bounded by a capsule and a sphere); set contype=\"0\" conaffinity=\"0\" on geoms that only show",
            })
        }
    })
}

impl Primitive {
    /// The centre of the sphere that holds the primitive, in the geom's frame (None: the geom's
    /// origin).
    fn centre(&self) -> Option<[f64; 3]> {
        match self {
            Primitive::Hull(hull) => Some(hull.centre),
            _ => None,
        }
    }

    /// The radius of the sphere about [`Primitive::centre`] that holds the primitive [m]: for a
    /// cylinder's capsule `r + h`, more than MuJoCo's cylinder bound `√(r² + h²)`, which would
    /// prune a pair whose capsules already overlap.
    fn reach(&self) -> f64 {
        match self {
            Primitive::Sphere(r) => *r,
            Primitive::Capsule(r, h) => r + h,
            Primitive::Box(h) => (h[0] * h[0] + h[1] * h[1] + h[2] * h[2]).sqrt(),
            Primitive::Hull(hull) => hull.reach,
        }
    }

    /// As parry sees it.
    fn solid(&self) -> Solid<'_> {
        match self {
            Primitive::Sphere(r) => Solid::Sphere(*r),
            Primitive::Capsule(r, h) => Solid::Capsule(*r, *h),
            Primitive::Box(h) => Solid::Box(*h),
            Primitive::Hull(hull) => Solid::Hull(hull),
        }
    }
}

/// One robot collision geom.
#[derive(Debug, Clone)]
struct Geom {
    id: GeomId,
    body: BodyId,
    primitive: Primitive,
    /// The centre of the primitive's bounding sphere in the geom's frame (None: its origin).
    centre: Option<[f64; 3]>,
    /// The primitive's bounding radius about that centre [m].
    reach: f64,
}

/// The distance of one pair at a configuration.
#[derive(Debug, Clone, Copy)]
pub struct PairDistance {
    /// Index of the pair.
    pub pair: usize,
    /// The distance, closest points and normal (from the first geom to the second).
    pub closest: Closest,
}

/// The robot's candidate self-collision pairs.
#[derive(Debug, Clone)]
pub struct CollisionPairs {
    geoms: Vec<Geom>,
    pairs: Vec<(usize, usize)>,
    names: Vec<String>,
    /// The pair nearest at the last [`CollisionPairs::nearest`] call: tried first next time.
    last_nearest: usize,
    /// The smallest distance of the pairs left out as rigid (their distance never changes) [m].
    rigid_distance: f64,
    /// The pairs left out because they overlap in every posture.
    left_out: Vec<LeftOut>,
    /// Each geom's bounding-sphere centre at the last [`CollisionPairs::nearest`] call.
    centres: Vec<[f64; 3]>,
}

/// A pair that overlaps at every one of [`RIGID_SAMPLES`] postures drawn within the joint
/// ranges (such as hip links whose shapes a URDF draws inside each other): no motion separates
/// it, so `SCA` would be infeasible at every tick. It is left out of `SCA` and of the reported
/// self-distance; MuJoCo's contacts between its links are internal forces all the same.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct LeftOut {
    /// The bodies `A|B`.
    pub pair: String,
    /// Its largest distance over the sampled postures [mm] (negative: it always overlaps).
    pub largest_distance_mm: f64,
}

/// What [`CollisionPairs::sample`] finds per pair.
struct Samples {
    moving: Vec<bool>,
    deepest_separation: Vec<f64>,
    rigid_distance: f64,
}

/// The world position of `g`'s bounding-sphere centre at `data`.
fn sphere_centre(data: &Data, g: &Geom) -> [f64; 3] {
    let k = g.id.index();
    let x = &data.geom_xpos()[3 * k..3 * k + 3];
    match g.centre {
        None => [x[0], x[1], x[2]],
        Some(c) => {
            // geom_xmat is row-major: world = x + R c.
            let r = &data.geom_xmat()[9 * k..9 * k + 9];
            [
                x[0] + r[0] * c[0] + r[1] * c[1] + r[2] * c[2],
                x[1] + r[3] * c[0] + r[4] * c[1] + r[5] * c[2],
                x[2] + r[6] * c[0] + r[7] * c[1] + r[8] * c[2],
            ]
        }
    }
}

/// The gap between the bounding spheres of geoms `a` and `b` centred at `ca` and `cb` [m]: a
/// lower bound on their distance.
fn sphere_gap(a: &Geom, ca: [f64; 3], b: &Geom, cb: [f64; 3]) -> f64 {
    let d2 = (0..3).map(|c| (ca[c] - cb[c]).powi(2)).sum::<f64>();
    d2.sqrt() - a.reach - b.reach
}

/// Robot geom `id` with the bounding sphere of the primitive its distance uses.
fn geom(model: &Model, id: GeomId) -> Result<Geom, MujocoError> {
    let primitive = primitive(model, id)?;
    Ok(Geom {
        id,
        body: model.geom_body(id),
        reach: primitive.reach(),
        centre: primitive.centre(),
        primitive,
    })
}

impl CollisionPairs {
    /// The pairs of the robot rooted at `root`; a collision geom of a shape the distances do not
    /// cover (plane, height field, mesh) is an error naming it.
    pub fn new(model: &Arc<Model>, root: BodyId) -> Result<Self, MujocoError> {
        let on_robot = |id: GeomId| model.body_root(model.geom_body(id)) == root;
        // The file's explicit pairs, checked by MuJoCo whatever the filter says.
        let explicit: Vec<(GeomId, GeomId)> = model
            .explicit_pairs()
            .into_iter()
            .filter(|&(a, b)| on_robot(a) && on_robot(b))
            .collect();
        let mut geoms = Vec::new();
        for g in 0..model.ngeom() {
            let id: GeomId = model.checked(g)?;
            let in_pair = explicit.iter().any(|&(a, b)| a == id || b == id);
            if !(model.geom_collides(id) || in_pair) || !on_robot(id) {
                continue;
            }
            geoms.push(geom(model, id)?);
        }
        let index = |id: GeomId| geoms.iter().position(|g| g.id == id);
        let weld = model.body_weld();
        let parents = model.body_parents();
        let weld_parent = |b: usize| weld[parents[weld[b] as usize] as usize];
        let mut pairs = Vec::new();
        for i in 0..geoms.len() {
            for j in i + 1..geoms.len() {
                let (a, b) = (&geoms[i], &geoms[j]);
                let (ta, ca) = model.geom_contact_bits(a.id);
                let (tb, cb) = model.geom_contact_bits(b.id);
                if ta & cb == 0 && tb & ca == 0 {
                    continue;
                }
                let (ba, bb) = (a.body.index(), b.body.index());
                let (wa, wb) = (weld[ba], weld[bb]);
                if wa == wb {
                    continue;
                }
                if model.filters_parent()
                    && wa != 0
                    && wb != 0
                    && (wa == weld_parent(bb) || wb == weld_parent(ba))
                {
                    continue;
                }
                if model.is_excluded(a.body, b.body) {
                    continue;
                }
                pairs.push((i, j));
            }
        }
        for &(a, b) in &explicit {
            let (i, j) = (
                index(a).expect("explicit pairs' geoms are listed"),
                index(b).expect("explicit pairs' geoms are listed"),
            );
            let (i, j) = (i.min(j), i.max(j));
            if i != j && !pairs.contains(&(i, j)) {
                pairs.push((i, j));
            }
        }
        let names = pairs
            .iter()
            .map(|&(i, j)| {
                let (na, nb) = (
                    model.name_of(ObjectKind::Body, geoms[i].body.index()),
                    model.name_of(ObjectKind::Body, geoms[j].body.index()),
                );
                if na <= nb {
                    format!("{na}|{nb}")
                } else {
                    format!("{nb}|{na}")
                }
            })
            .collect();
        let mut all = CollisionPairs {
            geoms,
            pairs,
            names,
            last_nearest: 0,
            rigid_distance: f64::INFINITY,
            left_out: Vec::new(),
            centres: Vec::new(),
        };
        let sampled = all.sample(model)?;
        all.rigid_distance = sampled.rigid_distance;
        let keep: Vec<bool> = (0..all.pairs.len())
            .map(|k| sampled.moving[k] && sampled.deepest_separation[k] >= 0.0)
            .collect();
        for k in 0..all.pairs.len() {
            if sampled.moving[k] && sampled.deepest_separation[k] < 0.0 {
                all.left_out.push(LeftOut {
                    pair: all.names[k].clone(),
                    largest_distance_mm: sampled.deepest_separation[k] * 1000.0,
                });
            }
        }
        let mut k = 0;
        all.pairs.retain(|_| {
            k += 1;
            keep[k - 1]
        });
        let mut k = 0;
        all.names.retain(|_| {
            k += 1;
            keep[k - 1]
        });
        Ok(all)
    }

    /// Each pair's distance gradient `nᵀ(J_p₂ − J_p₁)` and distance at [`RIGID_SAMPLES`]
    /// postures drawn (seeded) within the joint ranges: a pair whose gradient is zero at every
    /// one is rigid (no joint moves it), and one that overlaps at every one cannot be separated
    /// by any posture the controller could reach.
    fn sample(&self, model: &Arc<Model>) -> Result<Samples, MujocoError> {
        use rand::{Rng, SeedableRng};
        let mut data = Data::new(model.clone());
        let nv = model.nv();
        let (mut j1, mut j2, mut jr) = (vec![0.0; 3 * nv], vec![0.0; 3 * nv], vec![0.0; 3 * nv]);
        let mut moving = vec![false; self.pairs.len()];
        let mut deepest_separation = vec![f64::NEG_INFINITY; self.pairs.len()];
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(0x5CA);
        for _ in 0..RIGID_SAMPLES {
            data.reset();
            for j in 0..model.njnt() {
                let joint = model.checked(j)?;
                if model.joint_type(joint)? == crate::mujoco::JointType::Hinge {
                    let (lo, hi) = model
                        .joint_range(joint)
                        .unwrap_or((-std::f64::consts::PI, std::f64::consts::PI));
                    data.qpos_mut()[model.joint_qposadr(joint)] = rng.gen_range(lo..=hi);
                }
            }
            // mj_jac reads the dof axes that mj_comPos computes.
            data.kinematics();
            data.com_pos();
            for (k, m) in moving.iter_mut().enumerate() {
                let d = self.distance(&data, k).closest;
                deepest_separation[k] = deepest_separation[k].max(d.distance);
                if *m {
                    continue;
                }
                let (b1, b2) = self.bodies(k);
                data.jac_point([d.p1.x, d.p1.y, d.p1.z], b1, &mut j1, &mut jr)?;
                data.jac_point([d.p2.x, d.p2.y, d.p2.z], b2, &mut j2, &mut jr)?;
                let gradient = (0..nv)
                    .map(|c| {
                        (0..3)
                            .map(|a| d.normal[a] * (j2[a * nv + c] - j1[a * nv + c]))
                            .sum::<f64>()
                            .powi(2)
                    })
                    .sum::<f64>()
                    .sqrt();
                *m = gradient > 1e-9;
            }
        }
        let rigid_distance = (0..self.pairs.len())
            .filter(|&k| !moving[k])
            .map(|k| self.distance(&data, k).closest.distance)
            .fold(f64::INFINITY, f64::min);
        Ok(Samples {
            moving,
            deepest_separation,
            rigid_distance,
        })
    }

    /// The pairs left out because they overlap at every sampled posture, by name.
    pub fn left_out(&self) -> &[LeftOut] {
        &self.left_out
    }

    /// The smallest distance of the pairs left out because no joint moves them apart [m]
    /// (`+∞` if none): with [`CollisionPairs::nearest`], a bound on every pair MuJoCo checks.
    pub fn rigid_distance(&self) -> f64 {
        self.rigid_distance
    }

    /// Number of candidate pairs.
    pub fn len(&self) -> usize {
        self.pairs.len()
    }

    /// Whether there is no candidate pair.
    pub fn is_empty(&self) -> bool {
        self.pairs.is_empty()
    }

    /// The body pair `A|B` (sorted names) of pair `k`.
    pub fn name(&self, k: usize) -> &str {
        &self.names[k]
    }

    /// The bodies of pair `k` (first geom's, second geom's).
    pub fn bodies(&self, k: usize) -> (BodyId, BodyId) {
        let (i, j) = self.pairs[k];
        (self.geoms[i].body, self.geoms[j].body)
    }

    /// The shape of robot geom `i` at the state `data` (kinematics current).
    fn shape(&self, data: &Data, i: usize) -> Shape {
        let g = &self.geoms[i];
        let k = g.id.index();
        let p = &data.geom_xpos()[3 * k..3 * k + 3];
        let centre = Point3::new(p[0], p[1], p[2]);
        let rotation = Matrix3::from_row_slice(&data.geom_xmat()[9 * k..9 * k + 9]);
        match &g.primitive {
            Primitive::Sphere(r) => Shape {
                core: Core::Point(centre),
                radius: *r,
            },
            Primitive::Capsule(r, h) => {
                let axis: Vector3<f64> = rotation.column(2) * *h;
                Shape {
                    core: Core::Segment(centre - axis, centre + axis),
                    radius: *r,
                }
            }
            Primitive::Box(h) => Shape {
                core: Core::Box(Cuboid {
                    centre,
                    rotation,
                    half: Vector3::new(h[0], h[1], h[2]),
                }),
                radius: 0.0,
            },
            Primitive::Hull(_) => unreachable!("hulls are measured by hull::closest"),
        }
    }

    /// How the distances are computed, when a mesh is among the geoms: `None` for closed forms
    /// only (primitives).
    pub fn mesh_distances(&self) -> Option<&'static str> {
        self.geoms
            .iter()
            .any(|g| matches!(g.primitive, Primitive::Hull(_)))
            .then_some(MESH_DISTANCES)
    }

    /// A lower bound on pair `k`'s distance from the geoms' bounding spheres.
    fn lower_bound(&self, data: &Data, k: usize) -> f64 {
        let (i, j) = self.pairs[k];
        let (a, b) = (&self.geoms[i], &self.geoms[j]);
        sphere_gap(a, sphere_centre(data, a), b, sphere_centre(data, b))
    }

    /// The exact distance of pair `k` at `data`: in closed form for two primitives, by
    /// GJK/EPA between convex hulls when a mesh is in the pair.
    pub fn distance(&self, data: &Data, k: usize) -> PairDistance {
        self.distance_from(data, k, &mut Default::default())
    }

    /// As [`CollisionPairs::distance`], the hulls' support points climbing from the ends of the
    /// last query's in `trails`, left with this query's (see [`crate::robot::hull`]).
    fn distance_from(&self, data: &Data, k: usize, trails: &mut [Trail; 2]) -> PairDistance {
        let (i, j) = self.pairs[k];
        let (a, b) = (&self.geoms[i], &self.geoms[j]);
        let closest = if matches!(a.primitive, Primitive::Hull(_))
            || matches!(b.primitive, Primitive::Hull(_))
        {
            let pose = |g: &Geom| {
                let k = g.id.index();
                let p = &data.geom_xpos()[3 * k..3 * k + 3];
                hull::pose(
                    Point3::new(p[0], p[1], p[2]),
                    &Matrix3::from_row_slice(&data.geom_xmat()[9 * k..9 * k + 9]),
                )
            };
            hull::closest_from(
                &a.primitive.solid(),
                &pose(a),
                &b.primitive.solid(),
                &pose(b),
                trails,
            )
        } else {
            closest(&self.shape(data, i), &self.shape(data, j))
        };
        PairDistance { pair: k, closest }
    }

    /// The pairs closer than `within` [m] at `data`, into `out` (cleared first); the others are
    /// ruled out by their bounding spheres or their exact distance.
    pub fn within(&self, data: &Data, within: f64, out: &mut Vec<PairDistance>) {
        out.clear();
        for k in 0..self.pairs.len() {
            if self.lower_bound(data, k) < within {
                let d = self.distance(data, k);
                if d.closest.distance < within {
                    out.push(d);
                }
            }
        }
    }

    /// The pairs closer than `within` [m] at `data`, as [`CollisionPairs::within`] finds them, for
    /// a caller that measures them tick after tick: a pair with a mesh in it whose distance
    /// cannot have come below `within` since `memory` last saw it (the bound of
    /// [`crate::robot::distance_bound`]) skips GJK. The pairs and distances are the same.
    pub fn within_remembering(
        &self,
        data: &Data,
        within: f64,
        memory: &mut DistanceMemory,
        out: &mut Vec<PairDistance>,
    ) {
        out.clear();
        // Each geom's bounding-sphere centre once, not once per pair it is in.
        let mut centres = memory.take_centres();
        centres.clear();
        centres.extend(self.geoms.iter().map(|g| sphere_centre(data, g)));
        for k in 0..self.pairs.len() {
            let (i, j) = self.pairs[k];
            let (a, b) = (&self.geoms[i], &self.geoms[j]);
            if sphere_gap(a, centres[i], b, centres[j]) >= within {
                continue;
            }
            // Closed forms cost less than the bound.
            if !(matches!(a.primitive, Primitive::Hull(_))
                || matches!(b.primitive, Primitive::Hull(_)))
            {
                let d = self.distance(data, k);
                if d.closest.distance < within {
                    out.push(d);
                }
                continue;
            }
            let pose = RelativePose::between(data, a.id, b.id, centres[j]);
            if memory.lower_bound(k, &pose, b.reach) >= within {
                continue;
            }
            let d = self.distance_from(data, k, memory.trails(k));
            memory.remember(k, d.closest.distance, pose);
            if d.closest.distance < within {
                out.push(d);
            }
        }
        memory.keep_centres(centres);
    }

    /// The nearest pair at `data` (exact; the pairs whose bounding spheres are farther than the
    /// best so far are skipped), if the robot has any pair.
    pub fn nearest(&mut self, data: &Data) -> Option<PairDistance> {
        if self.pairs.is_empty() {
            return None;
        }
        // Last call's nearest first: it is usually still the nearest, and prunes the most.
        let mut best = self.distance(data, self.last_nearest.min(self.pairs.len() - 1));
        // Each geom's centre once, not once per pair it is in (the same numbers).
        let mut centres = std::mem::take(&mut self.centres);
        centres.clear();
        centres.extend(self.geoms.iter().map(|g| sphere_centre(data, g)));
        for (k, &(i, j)) in self.pairs.iter().enumerate() {
            let (a, b) = (&self.geoms[i], &self.geoms[j]);
            if k != best.pair && sphere_gap(a, centres[i], b, centres[j]) < best.closest.distance {
                let d = self.distance(data, k);
                if d.closest.distance < best.closest.distance {
                    best = d;
                }
            }
        }
        self.centres = centres;
        self.last_nearest = best.pair;
        Some(best)
    }

    /// The nearest pair's distance at `data` [m] (exact), without changing which pair
    /// [`CollisionPairs::nearest`] tries first.
    pub fn nearest_distance(&self, data: &Data) -> Option<f64> {
        if self.pairs.is_empty() {
            return None;
        }
        let first = self.last_nearest.min(self.pairs.len() - 1);
        let mut best = self.distance(data, first).closest.distance;
        for k in 0..self.pairs.len() {
            if k != first && self.lower_bound(data, k) < best {
                best = best.min(self.distance(data, k).closest.distance);
            }
        }
        Some(best)
    }
}

/// The exact distance between geoms `g1` and `g2` of `model` at `data` (any two geoms, on the
/// robot or not), or an error naming a shape the distances do not cover.
pub fn distance_between_geoms(
    model: &Model,
    data: &Data,
    g1: usize,
    g2: usize,
) -> Result<Closest, MujocoError> {
    let pairs = CollisionPairs {
        geoms: vec![
            geom(model, model.checked(g1)?)?,
            geom(model, model.checked(g2)?)?,
        ],
        pairs: vec![(0, 1)],
        names: vec![String::new()],
        last_nearest: 0,
        rigid_distance: f64::INFINITY,
        left_out: Vec::new(),
        centres: Vec::new(),
    };
    Ok(pairs.distance(data, 0).closest)
}
