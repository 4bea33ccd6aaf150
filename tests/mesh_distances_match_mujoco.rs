//! The self-collision distance of a pair with a mesh in it (GJK/EPA between convex hulls, through
//! parry3d), for mesh–mesh, mesh–sphere, mesh–capsule and mesh–box pairs at random
//! configurations: the exact distance between the hulls (an independent convex QP, to 1e-5 m: GJK on a capsule stops within microns);
//! MuJoCo's own contacts agree with it to 0.5 mm (a contact exactly when it says the hulls
//! overlap by more than 0.5 mm, none when they are more than 0.5 mm apart, 200 of each per
//! pair); and MuJoCo's distance with a margin, an MPR estimate, is never larger than it.
//! MuJoCo's depths and margin distances are estimates centimetres off (printed with
//! `--nocapture`), so they cannot be the reference themselves.

mod common;

#[allow(dead_code)]
#[path = "robots/meshbot.rs"]
mod meshbot;

use std::sync::Arc;

use floatsim::mujoco::{Data, Model};
use rand::{Rng, SeedableRng};

/// MuJoCo reports the distance of shapes nearer than this [m]: SCA's influence distance. (With
/// a margin MuJoCo inflates both hulls and takes the depth of the inflated pair by MPR, whose
/// estimate loses accuracy as the inflation grows: at 1 m it is centimetres off.)
const MARGIN: f64 = 0.06;

/// Two free bodies with one geom each, meshes from `dir`; MuJoCo reports their distance
/// whenever it is below [`MARGIN`].
fn pair_model(dir: &std::path::Path, a: &str, b: &str, margin: f64) -> Arc<Model> {
    let xml = format!(
        r#"<mujoco><compiler meshdir="{}"/><option gravity="0 0 0"/>
        <asset><mesh name="diamond" file="diamond.stl"/><mesh name="brick" file="brick.stl"/></asset>
        <worldbody>
        <body name="a"><freejoint/><geom {a} margin="{margin}" gap="0"/></body>
        <body name="b" pos="1 0 0"><freejoint/><geom {b} margin="{margin}" gap="0"/></body>
        </worldbody></mujoco>"#,
        dir.display()
    );
    Arc::new(Model::from_xml_string(&xml).expect("the pair model loads"))
}

fn random_pose(rng: &mut impl Rng, q: &mut [f64], spread: f64) {
    for v in q.iter_mut().take(3) {
        *v = rng.gen_range(-spread..spread);
    }
    let mut quat: Vec<f64> = (0..4).map(|_| rng.gen_range(-1.0..1.0)).collect();
    let n = quat.iter().map(|x| x * x).sum::<f64>().sqrt();
    quat.iter_mut().for_each(|x| *x /= n);
    q[3..7].copy_from_slice(&quat);
}

const DIAMOND: &str = r#"type="mesh" mesh="diamond""#;
const BRICK: &str = r#"type="mesh" mesh="brick""#;
const SPHERE: &str = r#"type="sphere" size="0.06""#;
const CAPSULE: &str = r#"type="capsule" size="0.04 0.1""#;
const BOX: &str = r#"type="box" size="0.05 0.08 0.03""#;

/// The contact distance MuJoCo reports for the pair (its smallest), if any.
fn mujoco_distance(data: &Data) -> Option<f64> {
    data.contacts()
        .iter()
        .map(|c| c.dist)
        .fold(None, |m, d| Some(m.map_or(d, |m: f64| m.min(d))))
}

fn ours(model: &Model, data: &Data) -> f64 {
    floatsim::robot::collision_pairs::distance_between_geoms(model, data, 0, 1)
        .expect("meshes are covered")
        .distance
}

fn write_meshes(dir: &std::path::Path) {
    std::fs::write(
        dir.join("diamond.stl"),
        meshbot::stl(&meshbot::octahedron_triangles([0.08, 0.05, 0.12]), [0.0; 3]),
    )
    .unwrap();
    // Off-centre on purpose: MuJoCo re-centres a mesh on its centroid and the geom follows.
    std::fs::write(
        dir.join("brick.stl"),
        meshbot::stl(
            &meshbot::box_triangles([0.1, 0.04, 0.06], [0.02, -0.01, 0.03]),
            [0.02, -0.01, 0.03],
        ),
    )
    .unwrap();
}

const PAIRS: [(&str, &str); 5] = [
    (DIAMOND, BRICK),
    (DIAMOND, DIAMOND),
    (BRICK, SPHERE),
    (DIAMOND, CAPSULE),
    (BRICK, BOX),
];

/// Poses of the pair within reach of each other.
fn pose(rng: &mut rand_chacha::ChaCha8Rng, data: &mut Data) {
    random_pose(rng, &mut data.qpos_mut()[..7], 0.05);
    random_pose(rng, &mut data.qpos_mut()[7..], 0.2);
    data.forward();
}

#[test]
fn mesh_distances_are_the_exact_distances_between_the_convex_hulls() {
    let tmp = common::tempdir();
    write_meshes(tmp.path());
    for (seed, (a, b)) in PAIRS.iter().enumerate() {
        let model = pair_model(tmp.path(), a, b, MARGIN);
        let mut data = Data::new(model.clone());
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(100 + seed as u64);
        let mut compared = 0;
        while compared < 200 {
            pose(&mut rng, &mut data);
            let d = ours(&model, &data);
            if !(1e-4..0.2).contains(&d) {
                continue;
            }
            let qp = hull_qp(&model, &data);
            assert!((d - qp).abs() < 1e-5, "{a} / {b}: ours {d}, QP {qp}");
            compared += 1;
        }
    }
}

#[test]
fn mesh_distances_agree_with_mujocos_contacts_to_half_a_millimetre() {
    let tmp = common::tempdir();
    write_meshes(tmp.path());
    for (seed, (a, b)) in PAIRS.iter().enumerate() {
        // Margin 0: MuJoCo reports a contact exactly when the hulls overlap, with its depth.
        let model = pair_model(tmp.path(), a, b, 0.0);
        let mut data = Data::new(model.clone());
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(200 + seed as u64);
        let (mut apart, mut overlapping, mut worst_depth) = (0, 0, 0.0f64);
        while apart < 200 || overlapping < 200 {
            pose(&mut rng, &mut data);
            let d = ours(&model, &data);
            if d.abs() < 5e-4 || d > 0.1 {
                continue;
            }
            match (d > 0.0, mujoco_distance(&data)) {
                (true, None) => apart += 1,
                (false, Some(depth)) => {
                    worst_depth = worst_depth.max((depth - d).abs());
                    overlapping += 1;
                }
                (true, Some(m)) => panic!("{a} / {b}: ours {d} apart, MuJoCo a contact at {m}"),
                (false, None) => panic!("{a} / {b}: ours {d} overlapping, MuJoCo no contact"),
            }
        }
        eprintln!("{a} / {b}: MuJoCo's depth (MPR) within {worst_depth:.2e} m of EPA's");
    }
}

#[test]
fn mujocos_margin_distance_never_exceeds_the_exact_one() {
    // With a margin MuJoCo inflates both hulls and takes the inflated pair's depth by MPR, an
    // estimate that errs on the near side: the exact distance is never smaller.
    let tmp = common::tempdir();
    write_meshes(tmp.path());
    for (seed, (a, b)) in PAIRS.iter().enumerate() {
        let model = pair_model(tmp.path(), a, b, MARGIN);
        let mut data = Data::new(model.clone());
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(300 + seed as u64);
        let (mut compared, mut worst) = (0, 0.0f64);
        while compared < 200 {
            pose(&mut rng, &mut data);
            let Some(theirs) = mujoco_distance(&data).filter(|m| *m > 5e-4) else {
                continue;
            };
            let d = ours(&model, &data);
            assert!(d >= theirs - 5e-4, "{a} / {b}: ours {d}, MuJoCo {theirs}");
            worst = worst.max(d - theirs);
            compared += 1;
        }
        eprintln!("{a} / {b}: MuJoCo's margin distance up to {worst:.2e} m short of the exact one");
    }
}

/// The distance between the two geoms' vertex hulls as the QP `min ‖Σ λᵢ aᵢ − Σ μⱼ bⱼ‖²` over
/// the simplices λ, μ (Clarabel), the vertices in the world.
fn hull_qp(model: &Model, data: &Data) -> f64 {
    use nalgebra::{DMatrix, DVector, Matrix3, Vector3};
    // Each shape as the hull of points grown by a radius: a sphere its centre, a capsule its
    // segment, a box its corners, a mesh its vertices.
    let world = |g: usize| -> (Vec<Vector3<f64>>, f64) {
        let x = &data.geom_xpos()[3 * g..3 * g + 3];
        let r = Matrix3::from_row_slice(&data.geom_xmat()[9 * g..9 * g + 9]);
        let c = Vector3::new(x[0], x[1], x[2]);
        let id = model.checked(g).unwrap();
        let size = model.geom_size(id);
        match model.geom_type(id).unwrap() {
            floatsim::mujoco::GeomType::Mesh => (
                model
                    .geom_mesh_vertices(id)
                    .unwrap()
                    .iter()
                    .map(|p| c + r * Vector3::from(*p))
                    .collect(),
                0.0,
            ),
            floatsim::mujoco::GeomType::Sphere => (vec![c], size[0]),
            floatsim::mujoco::GeomType::Capsule => {
                let h = r.column(2) * size[1];
                (vec![c - h, c + h], size[0])
            }
            floatsim::mujoco::GeomType::Box => (
                (0..8)
                    .map(|k| {
                        let s = |i: usize| if k & (1 << i) != 0 { size[i] } else { -size[i] };
                        c + r * Vector3::new(s(0), s(1), s(2))
                    })
                    .collect(),
                0.0,
            ),
            other => panic!("{other:?}"),
        }
    };
    let ((a, ra), (b, rb)) = (world(0), world(1));
    let n = a.len() + b.len();
    let mut g = DMatrix::zeros(3, n);
    for (i, p) in a.iter().enumerate() {
        g.column_mut(i).copy_from(p);
    }
    for (j, p) in b.iter().enumerate() {
        g.column_mut(a.len() + j).copy_from(&(-p));
    }
    let mut c = DMatrix::zeros(n + 2, n);
    let mut lower = DVector::zeros(n + 2);
    let upper = DVector::from_element(n + 2, 1.0);
    for i in 0..n {
        c[(i, i)] = 1.0;
    }
    for i in 0..a.len() {
        c[(n, i)] = 1.0;
    }
    for j in 0..b.len() {
        c[(n + 1, a.len() + j)] = 1.0;
    }
    lower[n] = 1.0;
    lower[n + 1] = 1.0;
    let problem = floatsim::control::qp::QpProblem {
        hessian: g.transpose() * &g,
        gradient: DVector::zeros(n),
        constraints: c,
        lower,
        upper,
    };
    let options = floatsim::control::qp::QpOptions {
        fast_path: false,
        tolerance: 1e-12,
        ..Default::default()
    };
    let z = problem.solve(&options).expect("Clarabel solves it").x;
    (&g * z).norm() - ra - rb
}
