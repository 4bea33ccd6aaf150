//! Large reorientations: a loop primitive's rotation per cycle, predicted by integrating
//! `A(q) q̇ = 0` on the controller's model, is what the physics does (to 5 %, the whole rotation
//! vector, from a start rolled 60°); and `floatsim reorient --yaw 90` (the suite's short
//! variant of the 180° turn) ends within 2° of the target on the logged (ground-truth)
//! attitude, its posture back near the nominal, with CMC, joint limits and no self-contact
//! throughout, bit for bit the same twice.

mod common;

use floatsim::config::scenario::Scenario;
use floatsim::config::setup::Setup;
use floatsim::reorient::primitive::rank;
use floatsim::robot::frames::quat_wxyz;
use floatsim::robot::parts::Robot;
use nalgebra::{UnitQuaternion, Vector3};

#[test]
fn the_predicted_rotation_per_cycle_is_the_physics_one_from_a_rolled_start() {
    let setup = Setup::new(Scenario {
        images: false,
        ..Scenario::default()
    })
    .unwrap();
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
    let best = rank(&model, &robot, &q0, &Vector3::z(), 0.5)
        .unwrap()
        .remove(0);
    let predicted = best
        .primitive
        .predict(&model, &robot, &q0, best.amplitude, 1.0)
        .unwrap();
    assert!(
        predicted.norm().to_degrees() > 5.0,
        "{}: {predicted:?}",
        best.primitive.name
    );
    // Slowly enough for the servos to follow the path (their lag shrinks the loop).
    let measured = best
        .primitive
        .measure(&start, &setup.robot, &q0, best.amplitude, 1.0, 12.0);
    let rel = (measured - predicted).norm() / predicted.norm();
    assert!(
        rel < 0.05,
        "{}: predicted {:.3?}°, measured {:.3?}° (the whole rotation vector {:.1} % off)",
        best.primitive.name,
        predicted.map(f64::to_degrees),
        measured.map(f64::to_degrees),
        100.0 * rel
    );
    // The other direction turns the other way.
    let back = best
        .primitive
        .predict(&model, &robot, &q0, best.amplitude, -1.0)
        .unwrap();
    assert!(
        (back + predicted).norm() < 0.02 * predicted.norm(),
        "{back:?} vs {predicted:?}"
    );
}

fn reorient(out: &std::path::Path) -> serde_json::Value {
    let o = common::floatsim(&[
        "reorient",
        "--yaw",
        "90",
        "--duration",
        "60",
        "--no-images",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", common::stderr(&o));
    serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap()
}

#[test]
fn a_ninety_degree_yaw_ends_within_its_tolerances_bit_for_bit() {
    let tmp = common::tempdir();
    let s = reorient(&tmp.path().join("a"));
    let att = &s["attitude"];
    assert!(
        (att["initial_error_deg"].as_f64().unwrap() - 90.0).abs() < 1e-6,
        "{att}"
    );
    assert!(att["final_error_deg"].as_f64().unwrap() < 2.0, "{att}");
    assert!(att["reached_at_s"].as_f64().is_some(), "{att}");
    assert!(s["max_commanded_momentum"].as_f64().unwrap() < 1e-8, "{s}");
    assert!(
        s["max_base_orientation_error_deg"].as_f64().unwrap() < 2.0,
        "{s}"
    );
    assert!(
        s["max_angular_momentum"].as_f64().unwrap() < 1e-5,
        "momentum at today's level: {s}"
    );
    assert_eq!(s["self_collisions"]["ticks"], 0, "{s}");
    assert_eq!(s["self_collisions"]["mode"], "physical");
    assert!(
        s["max_joint_limit_excess_rad"].as_f64().unwrap() <= 1e-9,
        "{s}"
    );
    assert_eq!(s["qp_failures"], 0);
    let record: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(tmp.path().join("a/reorient.json")).unwrap())
            .unwrap();
    assert!(record["cycles"].as_array().unwrap().len() >= 3, "{record}");
    // ATT holds the attitude on target while the posture goes back toward its nominal.
    assert!(
        record["posture_from_nominal_rad"].as_f64().unwrap() < 0.3,
        "{record}"
    );
    let table = std::fs::read_to_string(tmp.path().join("a/reorient_primitives.csv")).unwrap();
    assert_eq!(
        table.lines().count(),
        1 + 2 * 3,
        "two primitives at three amplitudes:\n{table}"
    );
    // Bit-repeatable.
    let again = reorient(&tmp.path().join("b"));
    assert_eq!(
        std::fs::read(tmp.path().join("a/summary.json")).unwrap(),
        std::fs::read(tmp.path().join("b/summary.json")).unwrap()
    );
    assert_eq!(s, again);
}
