//! A sweep's plan is checked whole before anything runs: every run is built as `floatsim run`
//! would build it when the spec is expanded, so a run that cannot start (a bad stack, a goal
//! with the pattern out of view, a rate that does not divide, a joint margin wider than a
//! joint's range, a task without its parameter, a robot profile that cannot be read) is
//! refused naming its index, its swept values and the reason, with nothing written; and a `plan.json` whose config was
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

/// `floatsim sweep SPEC` and `--slurm --dry-run` of `spec` both refuse it, exit 1, write
/// nothing, and say `run {run}: {reason}` of the spec.
fn refused(spec_text: &str, run: &str, reason: &str) {
    let tmp = common::tempdir();
    let spec = tmp.path().join("spec.toml");
    std::fs::write(&spec, spec_text).unwrap();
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
        assert_eq!(
            common::stderr(&o),
            format!(
                "floatsim: error: sweep spec '{}': run {run}: {reason}\n",
                spec.display()
            ),
            "{extra:?}"
        );
        assert_eq!(common::exit_code(&o), 1);
        assert_eq!(common::stdout(&o), "");
        assert!(!out.exists(), "nothing written");
    }
}

const BASE: &str = "[base]\nstack = \"VS << (CMC + JOINTS)\"\nduration = 0.1\nimages = false\n";

#[test]
fn a_goal_with_the_pattern_out_of_view_is_refused_at_its_run_after_many_good_ones() {
    // 3 × 40 runs share one setup; run 36 (the 37th yaw of the first gain) is the first whose
    // goal leaves the pattern out of view.
    refused(
        &format!("{BASE}[axes]\nyaw_target = {{ from = 0.1, to = 0.9, steps = 40 }}\nvs_gain = [0.2, 0.3, 0.4]\n"),
        "36 (vs_gain = 0.2, yaw_target = 0.838461538)",
        "pattern dot dot1 is outside the image at the goal camera pose (yaw target 0.838461538 rad): the task is not feasible",
    );
}

#[test]
fn a_goal_camera_pose_behind_the_pattern_is_refused() {
    refused(
        &format!("{BASE}[axes]\ngoal_camera_pose = [[0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0]]\n"),
        "0 (goal_camera_pose = [0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0])",
        "pattern dot dot0 is behind the goal camera pose (goal camera pose at [0.0, 0.0, 0.0] m)",
    );
}

#[test]
fn a_camera_rate_that_does_not_divide_the_control_rate_is_refused() {
    refused(
        &format!("{BASE}[axes]\ncamera_rate = [25.0, 30.0]\n"),
        "1 (camera_rate = 30.0)",
        "camera rate 30 Hz does not divide the control rate 1000 Hz into a whole number of steps",
    );
}

#[test]
fn a_joint_margin_wider_than_a_joints_range_is_refused() {
    refused(
        &format!("{BASE}[axes]\njoint_limit_margin = [0.01, 2.0]\n"),
        "1 (joint_limit_margin = 2.0)",
        "JOINTS: margin 2 rad is wider than the range of RHipSag",
    );
}

#[test]
fn a_task_without_its_parameter_is_refused() {
    refused(
        &format!("{BASE}[axes]\nstack = [\"VS << (CMC + JOINTS)\", \"ATT << (CMC + JOINTS)\"]\n"),
        "1 (stack = ATT << (CMC + JOINTS))",
        "ATT: no attitude target: ATT needs one (floatsim reorient sets it)",
    );
}

#[test]
fn a_robot_profile_that_cannot_be_read_is_refused() {
    let tmp = common::tempdir();
    let missing = tmp.path().join("nobot.toml");
    refused(
        &format!(
            "{BASE}[axes]\nrobot = [\"coman\", \"{}\"]\n",
            missing.display()
        ),
        &format!("1 (robot = {})", missing.display()),
        &format!(
            "cannot read robot profile '{}': No such file or directory (os error 2)",
            missing.display()
        ),
    );
}
