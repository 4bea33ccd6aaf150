//! Large reorientations re-plan every cycle from the measured attitude: with a controller's model
//! whose arm and leg masses are 1.3 times the physics' (its loops then mispredict the turn), a
//! 45° yaw (the suite's short turn) still ends within 2° of the target on the logged
//! (ground-truth) attitude, each cycle planned from the attitude measured after the last.

mod common;

#[test]
fn a_yaw_ends_on_target_with_limb_masses_thirty_percent_off() {
    let tmp = common::tempdir();
    let out = tmp.path().join("run");
    let o = common::floatsim(&[
        "reorient",
        "--yaw",
        "45",
        "--duration",
        "34",
        "--controller-limb-mass-scale",
        "1.3",
        "--no-images",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", common::stderr(&o));
    let s = common::summary(&out);
    let att = &s["attitude"];
    assert!(
        (att["initial_error_deg"].as_f64().unwrap() - 45.0).abs() < 1e-6,
        "{att}"
    );
    assert!(att["final_error_deg"].as_f64().unwrap() < 2.0, "{att}");
    assert!(att["reached_at_s"].as_f64().is_some(), "{att}");
    assert!(s["max_commanded_momentum"].as_f64().unwrap() < 1e-8, "{s}");
    assert_eq!(s["self_collisions"]["ticks"], 0, "{s}");
    assert!(
        s["max_joint_limit_excess_rad"].as_f64().unwrap() <= 1e-9,
        "{s}"
    );
    let record: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("reorient.json")).unwrap()).unwrap();
    let cycles = record["cycles"].as_array().unwrap();
    assert!(cycles.len() >= 3, "{record}");
    assert!(record["stopped_because"].is_string(), "{record}");
}
