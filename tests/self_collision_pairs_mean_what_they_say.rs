//! The monitored self-collision pairs are the ones MuJoCo can make contacts for, pruned only by
//! bounds that hold: cylinders (distances of their capsules) are seen before they touch, not
//! once their capsules overlap; a file's explicit `<contact><pair>` is monitored even between
//! geoms the filter leaves out; and a pair that overlaps in every posture is left out by name
//! (SCA could never satisfy it) instead of making every tick infeasible.

use std::sync::Arc;

use floatsim::mujoco::{Data, Model};
use floatsim::robot::collision_pairs::CollisionPairs;

fn load(xml: &str) -> Arc<Model> {
    Arc::new(Model::from_memory("robot.xml", &[("robot.xml", xml)]).expect("the test MJCF loads"))
}

/// Two links on hinges above a base, each a cylinder along z (r = 4 cm, half-height 15 cm),
/// coaxial, `gap` [m] between their centres.
fn coaxial_cylinders(gap: f64) -> String {
    format!(
        r#"<mujoco><worldbody><body name="base"><freejoint/><geom type="sphere" size="0.01" contype="0" conaffinity="0"/>
        <body name="a" pos="0 0 0"><joint name="ja" axis="1 0 0"/><geom type="cylinder" size="0.04 0.15"/></body>
        <body name="b" pos="0 0 {gap}"><joint name="jb" axis="1 0 0"/><geom type="cylinder" size="0.04 0.15"/></body>
        </body></worldbody></mujoco>"#
    )
}

#[test]
fn coaxial_cylinders_are_monitored_before_their_capsules_touch() {
    // Capsule distance = gap − 2 (r + h) = gap − 0.38 m: from −1 cm to +5.5 cm here. MuJoCo's
    // cylinder bound √(r² + h²) = 0.155 m would have pruned every gap above 0.37 m.
    for gap in [0.37, 0.39, 0.41, 0.435] {
        let model = load(&coaxial_cylinders(gap));
        let base = model.body("base").unwrap();
        let pairs = CollisionPairs::new(&model, base).unwrap();
        assert_eq!(pairs.len(), 1, "gap {gap}");
        let mut data = Data::new(model.clone());
        data.forward();
        let mut near = Vec::new();
        pairs.within(&data, 0.06, &mut near);
        assert_eq!(
            near.len(),
            1,
            "gap {gap}: the pair is within 6 cm and must be monitored"
        );
        let d = near[0].closest.distance;
        assert!((d - (gap - 0.38)).abs() < 1e-9, "gap {gap}: distance {d}");
    }
}

#[test]
fn an_explicit_pair_is_monitored_although_the_filter_leaves_its_geoms_out() {
    // The geoms collide with nothing by contype/conaffinity; the file pairs them explicitly.
    let xml = r#"<mujoco><worldbody><body name="base"><freejoint/><geom type="sphere" size="0.01" contype="0" conaffinity="0"/>
        <body name="a" pos="0.3 0 0"><joint name="ja" axis="0 0 1"/><geom name="ga" type="sphere" pos="0.2 0 0" size="0.05" contype="0" conaffinity="0"/></body>
        <body name="b" pos="-0.3 0 0"><joint name="jb" axis="0 0 1"/><geom name="gb" type="capsule" fromto="-0.2 0 0 -0.2 0 0.1" size="0.05" contype="0" conaffinity="0"/></body>
        </body></worldbody><contact><pair geom1="ga" geom2="gb"/></contact></mujoco>"#;
    let model = load(xml);
    let pairs = CollisionPairs::new(&model, model.body("base").unwrap()).unwrap();
    assert_eq!(pairs.len(), 1);
    assert_eq!(pairs.name(0), "a|b");
    let mut data = Data::new(model.clone());
    data.forward();
    let mut near = Vec::new();
    pairs.within(&data, 10.0, &mut near);
    assert!((near[0].closest.distance - (1.0 - 0.1)).abs() < 1e-9);
}

#[test]
fn a_pair_that_overlaps_in_every_posture_is_left_out_by_name() {
    // Two hip links drawn inside each other, as URDFs do: no hinge angle separates them.
    let xml = r#"<mujoco><worldbody><body name="pelvis"><freejoint/><geom type="sphere" size="0.01" contype="0" conaffinity="0"/>
        <body name="hip_l" pos="0 0.02 0"><joint name="hl" axis="0 1 0" range="-0.5 0.5" limited="true"/><geom type="sphere" pos="0 0 -0.05" size="0.08"/></body>
        <body name="hip_r" pos="0 -0.02 0"><joint name="hr" axis="0 1 0" range="-0.5 0.5" limited="true"/><geom type="sphere" pos="0 0 -0.05" size="0.08"/></body>
        <body name="arm" pos="0.5 0 0"><joint name="ja" axis="0 0 1"/><geom type="capsule" fromto="0 0 0 0.2 0 0" size="0.03"/></body>
        </body></worldbody></mujoco>"#;
    let model = load(xml);
    let pairs = CollisionPairs::new(&model, model.body("pelvis").unwrap()).unwrap();
    let names: Vec<&str> = (0..pairs.len()).map(|k| pairs.name(k)).collect();
    assert!(!names.contains(&"hip_l|hip_r"), "{names:?}");
    assert!(
        names.contains(&"arm|hip_l") && names.contains(&"arm|hip_r"),
        "{names:?}"
    );
    let left = pairs.left_out();
    assert_eq!(left.len(), 1);
    assert_eq!(left[0].pair, "hip_l|hip_r");
    // Radii 8 cm, centres at most 7 cm apart within the ranges: at least 9 cm deep everywhere.
    assert!(left[0].largest_distance_mm < -90.0, "{:?}", left[0]);
}

#[test]
fn comans_monitored_pairs_are_unchanged_and_none_is_left_out() {
    let model = floatsim::scene::SceneSource::Cabin.load().unwrap();
    let robot = floatsim::robot::parts::Robot::coman(model.clone()).unwrap();
    let pairs = CollisionPairs::new(&model, robot.base).unwrap();
    assert!(pairs.left_out().is_empty(), "{:?}", pairs.left_out());
    assert!(pairs.len() > 50, "{}", pairs.len());
}
