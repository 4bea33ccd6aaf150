//! A sweep's plan is checked whole before anything runs: a bad stack in one axis value is
//! refused when the spec is expanded (nothing is written), and a `plan.json` whose config was
//! edited with its hash kept is refused by `run-one`, `status`, `merge` and a resume alike, so
//! that they agree on what a complete run is.

mod common;

#[test]
fn a_bad_stack_in_one_axis_value_is_refused_before_any_run() {
    let tmp = common::tempdir();
    let spec = tmp.path().join("spec.toml");
    std::fs::write(
        &spec,
        "[base]\nduration = 0.1\nimages = false\n[axes]\nstack = [\"VS << (CMC + JOINTS)\", \"VS << (CMC + JOINTZ)\"]\n",
    )
    .unwrap();
    let out = tmp.path().join("s");
    for extra in [&[][..], &["--slurm", "--dry-run"][..]] {
        let mut args = vec![
            "sweep",
            spec.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ];
        args.extend_from_slice(extra);
        let o = common::floatsim(&args);
        let e = common::stderr(&o);
        assert!(
            e.starts_with(&format!(
                "floatsim: error: sweep spec '{}': run 1 (stack = VS << (CMC + JOINTZ)): unknown constraint 'JOINTZ' at position 13",
                spec.display()
            )),
            "{e}"
        );
        assert_eq!(common::exit_code(&o), 1);
        assert!(!out.exists());
    }
}

#[test]
fn an_edited_config_with_its_hash_kept_is_refused_by_every_command() {
    let tmp = common::tempdir();
    let spec = tmp.path().join("spec.toml");
    std::fs::write(
        &spec,
        "[base]\nstack = \"VS << (CMC + JOINTS)\"\nduration = 0.1\nimages = false\n[axes]\nyaw_target = [0.6, 0.8]\n",
    )
    .unwrap();
    let out = tmp.path().join("s");
    let o = common::floatsim(&[
        "sweep",
        spec.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", common::stderr(&o));
    let plan_path = out.join("plan.json");
    let mut plan: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&plan_path).unwrap()).unwrap();
    let config = plan["runs"][1]["config"].as_str().unwrap().to_string();
    plan["runs"][1]["config"] = config
        .replace("yaw_target = 0.8", "yaw_target = 0.9")
        .into();
    std::fs::write(&plan_path, serde_json::to_string_pretty(&plan).unwrap()).unwrap();
    let hash = plan["runs"][1]["hash"].as_str().unwrap();
    let message = format!(
        "floatsim: error: '{}': run 1 (0001-yaw_target=0.8): its config does not have its planned hash {hash} (the plan was edited): plan.json must be as floatsim wrote it; to run another config, sweep into a new --out\n",
        plan_path.display()
    );
    let s = out.to_str().unwrap();
    for args in [
        vec!["sweep", "run-one", s, "--index", "1"],
        vec!["sweep", "status", s],
        vec!["sweep", "merge", s],
    ] {
        let o = common::floatsim(&args);
        assert_eq!(common::stderr(&o), message, "{args:?}");
        assert_eq!(common::exit_code(&o), 1);
        assert_eq!(common::stdout(&o), "");
    }
}
