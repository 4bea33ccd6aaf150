//! The self-collision distances (robot/geometry.rs) equal independent computations for every pair
//! of primitives COMAN uses, at random poses: MuJoCo's own contact distance (with a margin) for
//! sphere, capsule and box pairs with a sphere or capsule in them, parallel and crossing capsules
//! included; for two boxes, where MuJoCo's contact routine reports a larger distance than the true
//! one, the convex QP `min ‖x − y‖²` over both boxes solved by Clarabel.

mod common;

use std::sync::Arc;

use floatsim::mujoco::{Data, Model, ObjectId};
use floatsim::robot::collision_pairs::CollisionPairs;
use rand::{Rng, SeedableRng};

/// Two free bodies with one geom each; a margin of 1 m makes MuJoCo report their distance
/// whenever it is below 1 m.
fn pair_model(a: &str, b: &str) -> Arc<Model> {
    let xml = format!(
        r#"<mujoco><option gravity="0 0 0"/><worldbody>
        <body name="a"><freejoint/><geom {a} margin="1" gap="0"/></body>
        <body name="b" pos="1 0 0"><freejoint/><geom {b} margin="1" gap="0"/></body>
        </worldbody></mujoco>"#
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

/// MuJoCo's distance (the smallest contact distance) and ours, at `samples` random poses.
fn compare(
    a: &str,
    b: &str,
    samples: usize,
    seed: u64,
    pose: impl Fn(&mut rand_chacha::ChaCha8Rng, &mut [f64]),
) {
    let model = pair_model(a, b);
    let root = model.body("a").unwrap();
    // The two bodies are separate trees: pair them through a common root by hand.
    let mut data = Data::new(model.clone());
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let mut compared = 0;
    for _ in 0..samples {
        pose(&mut rng, data.qpos_mut());
        data.forward();
        let theirs = data
            .contacts()
            .iter()
            .map(|c| c.dist)
            .fold(f64::INFINITY, f64::min);
        if !(theirs.is_finite() && theirs > 1e-4) {
            continue; // only separated shapes within the margin
        }
        let ours = floatsim_distance(&model, &data);
        assert!(
            (ours - theirs).abs() < 1e-6,
            "{a} / {b}: ours {ours}, MuJoCo {theirs}"
        );
        compared += 1;
    }
    let _ = root;
    assert!(
        compared >= samples / 4,
        "{a} / {b}: only {compared} poses compared"
    );
}

/// Our distance between geom 0 and geom 1 of the pair model.
fn floatsim_distance(model: &Arc<Model>, data: &Data) -> f64 {
    floatsim::robot::collision_pairs::distance_between_geoms(model, data, 0, 1)
        .expect("sphere, capsule and box are covered")
        .distance
}

const SPHERE: &str = r#"type="sphere" size="0.1""#;
const CAPSULE: &str = r#"type="capsule" size="0.05 0.2""#;
const BOX: &str = r#"type="box" size="0.1 0.15 0.05""#;

fn spread(rng: &mut rand_chacha::ChaCha8Rng, q: &mut [f64]) {
    random_pose(rng, &mut q[..7], 0.1);
    random_pose(rng, &mut q[7..], 0.6);
}

#[test]
fn every_primitive_pair_matches_mujoco_at_random_poses() {
    for (i, (a, b)) in [
        (SPHERE, SPHERE),
        (SPHERE, CAPSULE),
        (CAPSULE, CAPSULE),
        (SPHERE, BOX),
        (CAPSULE, BOX),
    ]
    .iter()
    .enumerate()
    {
        compare(a, b, 400, i as u64, spread);
    }
}

#[test]
fn parallel_and_crossing_capsules_match_mujoco() {
    let identity = |q: &mut [f64]| {
        q[3..7].copy_from_slice(&[1.0, 0.0, 0.0, 0.0]);
    };
    // Parallel: both along z, shifted sideways and along the axis.
    compare(CAPSULE, CAPSULE, 100, 7, |rng, q| {
        identity(&mut q[..7]);
        identity(&mut q[7..]);
        q[..3].copy_from_slice(&[0.0, 0.0, 0.0]);
        q[7..10].copy_from_slice(&[rng.gen_range(0.15..0.6), 0.0, rng.gen_range(-0.3..0.3)]);
    });
    // Crossing at right angles: the second turned 90° about x, offset along the common normal.
    compare(CAPSULE, CAPSULE, 100, 8, |rng, q| {
        identity(&mut q[..7]);
        let h = std::f64::consts::FRAC_1_SQRT_2;
        q[10..14].copy_from_slice(&[h, h, 0.0, 0.0]);
        q[7..10].copy_from_slice(&[
            rng.gen_range(0.12..0.6),
            rng.gen_range(-0.1..0.1),
            rng.gen_range(-0.1..0.1),
        ]);
    });
}

#[test]
fn comans_pairs_near_the_initial_posture_match_mujocos_contact_distances() {
    // The built-in scene with a 6 cm margin on the robot's geoms: MuJoCo reports every pair
    // nearer than that, and the nearest contact of each body pair is its distance.
    let tmp = tempfile::tempdir().unwrap();
    let scene = common::scene_copy(tmp.path());
    common::edit(
        &tmp.path().join("coman.xml"),
        r#"condim="3" margin="0" gap="10""#,
        r#"condim="3" margin="0.06" gap="0""#,
    );
    let model = Arc::new(Model::from_xml_file(&scene).unwrap());
    let robot = floatsim::robot::parts::Robot::coman(model.clone()).unwrap();
    let pairs = CollisionPairs::new(&model, robot.base).unwrap();
    let mut data = Data::new(model.clone());
    data.reset_to_key(robot.initial_key).unwrap();
    data.forward();
    let mut theirs = std::collections::BTreeMap::<String, f64>::new();
    for c in data.contacts() {
        let body = |g: usize| {
            let id: floatsim::mujoco::GeomId = model.checked(g).unwrap();
            model.name_of(
                floatsim::mujoco::ObjectKind::Body,
                model.geom_body(id).index(),
            )
        };
        let (a, b) = (body(c.geom1), body(c.geom2));
        let key = if a <= b {
            format!("{a}|{b}")
        } else {
            format!("{b}|{a}")
        };
        let e = theirs.entry(key).or_insert(f64::INFINITY);
        *e = e.min(c.dist);
    }
    let mut near = Vec::new();
    pairs.within(&data, 0.06, &mut near);
    let mut ours = std::collections::BTreeMap::<String, f64>::new();
    for d in &near {
        let e = ours
            .entry(pairs.name(d.pair).to_string())
            .or_insert(f64::INFINITY);
        *e = e.min(d.closest.distance);
    }
    assert!(
        ours.len() >= 5,
        "several pairs are near at the start: {ours:?}"
    );
    for (pair, d) in &ours {
        let m = theirs
            .get(pair)
            .unwrap_or_else(|| panic!("MuJoCo reports {pair} too: {theirs:?}"));
        assert!((d - m).abs() < 1e-6, "{pair}: ours {d}, MuJoCo {m}");
    }
}

/// The distance between two boxes as the QP `min ‖(c₁ + R₁u) − (c₂ + R₂v)‖²` over `|u| ≤ h₁`,
/// `|v| ≤ h₂`, solved by Clarabel.
fn box_box_by_qp(model: &Model, data: &Data) -> f64 {
    use nalgebra::{DMatrix, DVector, Matrix3, Vector3};
    let pose = |g: usize| {
        let x = &data.geom_xpos()[3 * g..3 * g + 3];
        (
            Vector3::new(x[0], x[1], x[2]),
            Matrix3::from_row_slice(&data.geom_xmat()[9 * g..9 * g + 9]),
        )
    };
    let ((c1, r1), (c2, r2)) = (pose(0), pose(1));
    let h = |g: usize| {
        let s = model.geom_size(model.checked(g).unwrap());
        [s[0], s[1], s[2]]
    };
    // Residual G z + b with z = (u, v): G = [R₁, −R₂], b = c₁ − c₂.
    let mut g = DMatrix::zeros(3, 6);
    g.view_mut((0, 0), (3, 3)).copy_from(&r1);
    g.view_mut((0, 3), (3, 3)).copy_from(&(-r2));
    let b = c1 - c2;
    let hessian = g.transpose() * &g;
    let gradient = g.transpose() * DVector::from_column_slice(b.as_slice());
    let bounds: Vec<f64> = h(0).into_iter().chain(h(1)).collect();
    let problem = floatsim::control::qp::QpProblem {
        hessian,
        gradient,
        constraints: DMatrix::identity(6, 6),
        lower: DVector::from_iterator(6, bounds.iter().map(|v| -v)),
        upper: DVector::from_column_slice(&bounds),
    };
    let options = floatsim::control::qp::QpOptions {
        fast_path: false,
        tolerance: 1e-12,
        ..Default::default()
    };
    let z = problem.solve(&options).expect("Clarabel solves it").x;
    (&g * z + DVector::from_column_slice(b.as_slice())).norm()
}

#[test]
fn two_boxes_match_the_convex_qp_of_their_distance() {
    let model = pair_model(BOX, BOX);
    let mut data = Data::new(model.clone());
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
    let mut compared = 0;
    for _ in 0..300 {
        spread(&mut rng, data.qpos_mut());
        data.forward();
        let ours = floatsim_distance(&model, &data);
        if ours <= 1e-3 {
            continue;
        }
        let qp = box_box_by_qp(&model, &data);
        assert!((ours - qp).abs() < 1e-6, "ours {ours}, QP {qp}");
        compared += 1;
    }
    assert!(compared > 100, "{compared}");
}
