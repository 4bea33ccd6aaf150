//! `--controller-mjcf`: a controller whose model has the wrong limb masses commands base motion
//! that MuJoCo (the true model) does not reproduce — the ground truth shows the mismatch.

mod common;

#[test]
fn heavier_limbs_in_the_controller_make_commanded_and_measured_base_part() {
    let tmp = common::tempdir();
    let copy = common::scene_copy(&tmp.path().join("heavy"));
    // The controller believes the upper arms and thighs (RShy/LShy, R/LThighLowLeg) weigh twice
    // what they do: its momentum balance then predicts the wrong base rotation.
    let coman = copy.with_file_name("coman.xml");
    let text = std::fs::read_to_string(&coman).unwrap();
    assert_eq!(
        text.matches(r#"mass="1.0462304""#).count() + text.matches(r#"mass="1.7001134""#).count(),
        4
    );
    let heavier = text
        .replace(r#"mass="1.0462304""#, r#"mass="2.0924608""#)
        .replace(r#"mass="1.7001134""#, r#"mass="3.4002268""#);
    std::fs::write(&coman, heavier).unwrap();
    let run = |name: &str, extra: &[&str]| {
        let out = tmp.path().join(name);
        // Contacts that only get reported: the legs touch within 8 s, and pushing contacts,
        // which the controller does not know of either, would part the two on their own.
        let mut args = vec![
            "run",
            "--self-collision",
            "detect",
            "--duration",
            "8",
            "--no-images",
            "--out",
            out.to_str().unwrap(),
        ];
        args.extend_from_slice(extra);
        let o = common::floatsim(&args);
        assert_eq!(common::exit_code(&o), 0, "{}", common::stderr(&o));
        common::summary(&out)
    };
    let exact = run("exact", &[]);
    let mismatched = run("mismatched", &["--controller-mjcf", copy.to_str().unwrap()]);
    let err = |s: &serde_json::Value| s["max_base_orientation_error_deg"].as_f64().unwrap();
    println!(
        "base orientation error: exact model {:.3}°, heavier limbs {:.3}°",
        err(&exact),
        err(&mismatched)
    );
    assert!(
        err(&mismatched) > 3.0 * err(&exact) && err(&mismatched) > 0.5,
        "the mismatch shows in the ground truth"
    );
    // The controller still conserves momentum on its own (wrong) model.
    assert!(mismatched["max_commanded_momentum"].as_f64().unwrap() < 1e-8);
}
