//! No self-contact in the initial posture; an arm folded into the torso produces contacts.

mod common;

use floatsim::mujoco::{ObjectId, ObjectKind};

/// A posture of the right arm that folds it into the chest (from the initial posture).
const FOLDED_RIGHT_ARM: [(&str, f64); 4] = [
    ("RShSag", -0.6),
    ("RShLat", 0.3),
    ("RShYaw", 1.2),
    ("RElbj", -2.0),
];

fn contact_bodies(d: &floatsim::mujoco::Data) -> Vec<(String, String)> {
    let m = d.model();
    d.contacts()
        .iter()
        .map(|c| {
            let b1 = m.geom_body(m.checked(c.geom1).unwrap()).index();
            let b2 = m.geom_body(m.checked(c.geom2).unwrap()).index();
            (
                m.name_of(ObjectKind::Body, b1),
                m.name_of(ObjectKind::Body, b2),
            )
        })
        .collect()
}

#[test]
fn the_initial_posture_has_no_contact() {
    let (model, robot) = common::cabin();
    let d = common::initial_state(&model, &robot);
    assert_eq!(contact_bodies(&d), vec![]);
}

#[test]
fn an_arm_folded_into_the_torso_touches_it() {
    let (model, robot) = common::cabin();
    let mut d = common::initial_state(&model, &robot);
    for (name, value) in FOLDED_RIGHT_ARM {
        d.qpos_mut()[robot.hinge(name).unwrap().qpos] = value;
    }
    d.forward();
    let pairs = contact_bodies(&d);
    assert!(
        pairs
            .iter()
            .any(|(a, b)| a == "DWYTorso" || b == "DWYTorso"),
        "the right arm touches the torso: {pairs:?}"
    );
    assert!(
        pairs
            .iter()
            .all(|(a, b)| !a.starts_with('L') && !b.starts_with('L')),
        "only the right arm is involved: {pairs:?}"
    );
}

#[test]
fn no_cabin_or_pattern_geom_can_collide() {
    let (model, robot) = common::cabin();
    let mut robot_geoms = 0;
    for g in 0..model.ngeom() {
        let geom = model.checked(g).unwrap();
        let body = model.geom_body(geom);
        let on_robot = body.index() != 0 && model.body_root(body) == robot.base;
        if on_robot {
            robot_geoms += model.geom_collides(geom) as usize;
        } else {
            assert!(
                !model.geom_collides(geom),
                "cabin geom '{}' must not collide",
                model.name_of(ObjectKind::Geom, g)
            );
        }
    }
    assert!(
        robot_geoms > 20,
        "robot links collide with each other ({robot_geoms} geoms)"
    );
}

#[test]
fn self_contacts_are_reported_without_force_by_default_and_push_when_physical() {
    use floatsim::scene::{SceneSource, SelfCollision};
    let fold = |model: &std::sync::Arc<floatsim::mujoco::Model>| {
        let robot = floatsim::robot::parts::Robot::coman(model.clone()).unwrap();
        let mut d = common::initial_state(model, &robot);
        for (name, value) in FOLDED_RIGHT_ARM {
            d.qpos_mut()[robot.hinge(name).unwrap().qpos] = value;
            d.ctrl_mut()[robot.hinge(name).unwrap().actuator] = value;
        }
        d.forward();
        let contacts = d.contacts().len();
        // The folded arm stays where the servos hold it unless the contact pushes it out.
        let before = d.qpos()[robot.hinge("RElbj").unwrap().qpos];
        for _ in 0..200 {
            d.step();
        }
        (
            contacts,
            (d.qpos()[robot.hinge("RElbj").unwrap().qpos] - before).abs(),
        )
    };
    let (n_detect, moved_detect) = fold(&SceneSource::Cabin.load().unwrap());
    let (n_physical, moved_physical) = fold(
        &SceneSource::Cabin
            .load_with(Some(SelfCollision::Physical))
            .unwrap(),
    );
    assert!(
        n_detect > 0 && n_physical > 0,
        "both modes detect the contact"
    );
    assert!(
        moved_detect < 1e-3,
        "no force in detect mode: the elbow moved {moved_detect} rad"
    );
    assert!(
        moved_physical > 10.0 * moved_detect.max(1e-4),
        "physical contacts push the arm out: {moved_physical} rad"
    );
}

#[test]
fn skipping_the_probe_when_no_pair_is_near_misses_no_contact() {
    use floatsim::config::scenario::Scenario;
    use floatsim::config::setup::Setup;
    use floatsim::engine::cosim::{run, Observer};
    use floatsim::engine::recorder::Recorder;
    use floatsim::scene::SelfCollision;
    struct Quiet;
    impl Observer for Quiet {}
    // The postural stack's legs touch from about 4 s, in detect mode (the probe's own model).
    let summary = |every_tick: bool| {
        let mut setup = Setup::new(Scenario {
            duration: 8.0,
            images: false,
            self_collision: Some(SelfCollision::Detect),
            ..Scenario::default()
        })
        .unwrap();
        if every_tick {
            setup.contacts = setup.contacts.every_tick();
        }
        let recorder = Recorder::discard(&floatsim::report::record::Layout::of(&setup));
        let never = std::sync::atomic::AtomicBool::new(false);
        run(setup, recorder, &never, &mut Quiet).unwrap().summary
    };
    let (skipping, every) = (summary(false), summary(true));
    assert!(
        every.self_collisions.ticks > 1000,
        "{:?}",
        every.self_collisions
    );
    assert_eq!(skipping.self_collisions, every.self_collisions);
    assert_eq!(skipping, every, "the whole summary is the same");
}
