//! Turns end with the posture back at its nominal: the cycles, not `ATT` bending the posture,
//! do the turn. The half turn (`floatsim reorient`) is split into its long yaw, the pitch of
//! twice the hip loop's lean at the loop posture, and the short yaw (the hip loop alone ended
//! 21° off, which `ATT` took by bending the posture 0.30 rad); the roll plays the loops at the
//! loop posture as a planned sequence of three turns (the torso loop conjugated by a fixed pitch
//! ended 10° off, the posture 0.24 rad). Both on the logged (ground-truth) attitude, with CMC,
//! no self-contact and the commanded base within 2° of the measured throughout.

mod common;

fn turn(args: &[&str]) -> (serde_json::Value, serde_json::Value) {
    let tmp = common::tempdir();
    let out = tmp.path().join("run");
    let mut all = vec!["reorient"];
    all.extend_from_slice(args);
    all.extend_from_slice(&["--no-images", "--out", out.to_str().unwrap()]);
    let o = common::floatsim(&all);
    assert!(o.status.success(), "{}", common::stderr(&o));
    let s = common::summary(&out);
    let record: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("reorient.json")).unwrap()).unwrap();
    assert!(
        s["attitude"]["final_error_deg"].as_f64().unwrap() < 2.0,
        "{s}"
    );
    assert!(s["max_commanded_momentum"].as_f64().unwrap() < 1e-8, "{s}");
    assert!(
        s["max_base_orientation_error_deg"].as_f64().unwrap() < 2.0,
        "{s}"
    );
    assert_eq!(s["self_collisions"]["ticks"], 0, "{s}");
    assert!(
        s["max_joint_limit_excess_rad"].as_f64().unwrap() <= 1e-9,
        "{s}"
    );
    (s, record)
}

#[test]
fn the_half_turn_ends_on_target_with_the_posture_near_its_nominal() {
    let (s, record) = turn(&["--duration", "80"]);
    assert!(
        s["attitude"]["reached_at_s"].as_f64().unwrap() <= 80.0,
        "{s}"
    );
    assert_eq!(
        record["loop_posture"], "arms forward, legs straight",
        "{record}"
    );
    // The cycles leave ATT a degree or two, not 9°.
    let posture = record["posture_from_nominal_rad"].as_f64().unwrap();
    assert!(posture < 0.08, "{posture} rad: {record}");
    // The pitch between the yaws: the arms' loop at the loop posture.
    let cycles = record["cycles"].as_array().unwrap();
    assert!(
        cycles
            .iter()
            .any(|c| c["primitive"].as_str().unwrap().contains("RShSag, LShSag")),
        "{record}"
    );
}

#[test]
fn the_roll_ends_on_target_back_at_the_nominal_posture() {
    let (s, record) = turn(&["--roll", "90", "--duration", "102"]);
    assert!(
        s["attitude"]["reached_at_s"].as_f64().unwrap() <= 102.0,
        "{s}"
    );
    assert!(record["back_at_nominal_s"].as_f64().is_some(), "{record}");
    let posture = record["posture_from_nominal_rad"].as_f64().unwrap();
    assert!(posture < 0.05, "{posture} rad: {record}");
    // Planned as sequences of three turns.
    let cycles = record["cycles"].as_array().unwrap();
    assert!(cycles.iter().any(|c| c["plan_deg"].is_array()), "{record}");
}
