//! SCA keeps the robot's links apart: the postural stack, whose legs cross within 6 s, makes
//! self-contacts in the physics without SCA and none with it, the nearest pair staying at the
//! safety distance; and SCA still holds when the controller's model differs from the physics.

mod common;

use serde_json::Value;

fn run(name: &str, tmp: &std::path::Path, extra: &[&str]) -> Value {
    let out = tmp.join(name);
    let mut args = vec![
        "run",
        "--duration",
        "6",
        "--no-images",
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    let o = common::floatsim(&args);
    assert_eq!(common::exit_code(&o), 0, "{}", common::stderr(&o));
    common::summary(&out)
}

fn mm(s: &Value, key: &str) -> f64 {
    s["min_self_distance_mm"][key]
        .as_f64()
        .unwrap_or_else(|| panic!("{key}: {}", s["min_self_distance_mm"]))
}

#[test]
fn the_legs_that_touch_without_sca_keep_the_safety_distance_with_it() {
    let tmp = common::tempdir();
    let without = run(
        "without",
        tmp.path(),
        &["--stack", "(VS / P) << (CMC + JOINTS)"],
    );
    let with = run(
        "with",
        tmp.path(),
        &["--stack", "(VS / P) << (CMC + JOINTS + SCA)"],
    );
    assert_eq!(without["self_collisions"]["mode"], "physical");
    assert!(
        without["self_collisions"]["ticks"].as_u64().unwrap() > 100,
        "without SCA the legs touch: {}",
        without["self_collisions"]
    );
    assert!(mm(&without, "measured") < 0.0 && mm(&without, "commanded") < 0.0);
    assert_eq!(
        with["self_collisions"]["ticks"], 0,
        "{}",
        with["self_collisions"]
    );
    assert_eq!(with["qp_failures"], 0);
    // d_s = 20 mm: the controller's model keeps it, the physics within 2 mm of it.
    assert!(
        mm(&with, "commanded") >= 20.0 - 1e-3,
        "{}",
        with["min_self_distance_mm"]
    );
    assert!(
        mm(&with, "measured") >= 18.0,
        "{}",
        with["min_self_distance_mm"]
    );
    assert!(with["max_commanded_momentum"].as_f64().unwrap() < 1e-8);
}

#[test]
fn sca_holds_when_the_controllers_model_has_other_masses() {
    let tmp = common::tempdir();
    let copy = common::scene_copy(&tmp.path().join("heavy"));
    let coman = copy.with_file_name("coman.xml");
    let text = std::fs::read_to_string(&coman).unwrap();
    let heavier = text
        .replace(r#"mass="1.0462304""#, r#"mass="2.0924608""#)
        .replace(r#"mass="1.7001134""#, r#"mass="3.4002268""#);
    assert_ne!(text, heavier);
    std::fs::write(&coman, heavier).unwrap();
    let s = run(
        "mismatched",
        tmp.path(),
        &[
            "--stack",
            "(VS / P) << (CMC + JOINTS + SCA)",
            "--controller-mjcf",
            copy.to_str().unwrap(),
        ],
    );
    assert_eq!(s["self_collisions"]["ticks"], 0, "{}", s["self_collisions"]);
    assert!(
        mm(&s, "commanded") >= 20.0 - 1e-3,
        "{}",
        s["min_self_distance_mm"]
    );
    assert!(mm(&s, "measured") >= 18.0, "{}", s["min_self_distance_mm"]);
}

#[test]
fn bad_sca_parameters_are_refused_by_name() {
    let tmp = common::tempdir();
    let out = tmp.path().join("run");
    let o = common::floatsim(&[
        "run",
        "--sca-safety-distance",
        "0.05",
        "--sca-influence-distance",
        "0.04",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(common::exit_code(&o), 1);
    assert_eq!(
        common::stderr(&o),
        "floatsim: error: invalid value for 'sca_influence_distance': SCA: influence distance d_i = 0.04 m must be larger than the safety distance d_s = 0.05 m and ≤ 1 m\n"
    );
    assert!(!out.exists());
}
