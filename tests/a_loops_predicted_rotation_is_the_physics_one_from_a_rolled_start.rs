//! Large reorientations: the loop the guide picks for a turn about the vertical turns the base,
//! per cycle, by what the controller's model predicts (`A(q) q̇ = 0` integrated along it) in
//! the physics (the path driven into the servos), to 5 % of the whole rotation vector, from a
//! start rolled 60° at rest (not the identity, where a frame mix-up would cancel), the links
//! passing through each other (the SCA's work is not the prediction's).

use floatsim::config::scenario::{ReorientSettings, Scenario};
use floatsim::config::setup::Setup;
use floatsim::reorient::guide::Guide;
use floatsim::robot::frames::quat_wxyz;
use floatsim::robot::parts::Robot;
use nalgebra::{UnitQuaternion, Vector3};

/// A reorientation's setup, its target `turn` from the initial attitude.
fn setup_turning(turn: UnitQuaternion<f64>) -> Setup {
    let scenario = |target: UnitQuaternion<f64>| Scenario {
        images: false,
        stack: "(ATT / P) << (CMC + JOINTS + SCA)".into(),
        attitude_target: Some([target.w, target.i, target.j, target.k]),
        reorient: Some(ReorientSettings::default()),
        // The prediction is the claim, not the contacts: driven open loop into the servos
        // (no SCA), today's hip loop brings the thighs together, and with physical contacts
        // they push (7 % less rotation); in a run the SCA keeps them 20 mm apart.
        self_collision: Some(floatsim::scene::SelfCollision::Detect),
        ..Scenario::default()
    };
    let at_rest = Setup::new(scenario(UnitQuaternion::identity())).unwrap();
    let b = at_rest.robot.base_qpos + 3;
    let initial = quat_wxyz(&at_rest.physics.qpos()[b..b + 4]);
    Setup::new(scenario(turn * initial)).unwrap()
}

#[test]
fn the_guides_loop_turns_the_physics_as_predicted_from_a_rolled_start() {
    let yaw = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 90f64.to_radians());
    let setup = setup_turning(yaw);
    let guide = Guide::new(&setup, ReorientSettings::default()).unwrap();
    let chosen = &guide.loops()[0];
    assert_eq!(chosen.primitive.name, guide.record().primitive);
    // The controller's model predicts; the physics (its own model) measures.
    let model = setup.controller.model().clone();
    let robot = Robot::new(model.clone(), &setup.robot.names).unwrap();
    // The base rolled 60° at rest, on the controller's model and in the physics alike.
    let roll = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), 60f64.to_radians());
    let mut q0 = setup.controller.configuration().qpos().to_vec();
    let b = robot.base_qpos + 3;
    let r = roll * quat_wxyz(&q0[b..b + 4]);
    q0[b..b + 4].copy_from_slice(&[r.w, r.i, r.j, r.k]);
    let mut start = setup.physics.clone();
    let pb = setup.robot.base_qpos + 3;
    start.qpos_mut()[pb..pb + 4].copy_from_slice(&[r.w, r.i, r.j, r.k]);
    let a = chosen.amplitude;
    let predicted = chosen
        .primitive
        .predict(&model, &robot, &q0, a, 1.0)
        .unwrap();
    // The guide's rotation is in the base's frame: from the rolled start the prediction (world
    // frame) is it turned with the base, 60° off the vertical.
    assert!(
        predicted.norm().to_degrees() > 5.0,
        "{}: {predicted:?}",
        chosen.primitive.name
    );
    let expected = r * chosen.rotation;
    assert!(
        (predicted - expected).norm() < 1e-6 * expected.norm(),
        "{predicted:?} vs {expected:?}"
    );
    assert!(predicted.normalize().z.abs() < 0.6, "{predicted:?}");
    // Slowly enough for the servos to follow the path (their lag shrinks the loop).
    let measured = chosen
        .primitive
        .measure(&start, &setup.robot, &q0, a, 1.0, 12.0);
    let rel = (measured - predicted).norm() / predicted.norm();
    assert!(
        rel < 0.05,
        "{}: predicted {:.3?}°, measured {:.3?}° (the whole rotation vector {:.1} % off)",
        chosen.primitive.name,
        predicted.map(f64::to_degrees),
        measured.map(f64::to_degrees),
        100.0 * rel
    );
}
