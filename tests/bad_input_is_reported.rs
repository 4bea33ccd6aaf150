//! Bad input gets a clear error and a non-zero exit: never a panic, a crash or MuJoCo's own exit,
//! and never a run directory left behind.

mod common;

use std::path::{Path, PathBuf};

/// `floatsim run` with quick settings, the extra arguments and `--out out`.
fn run(extra: &[&str], out: &Path) -> std::process::Output {
    let mut args = vec!["run", "--duration", "0.2", "--no-images"];
    args.extend_from_slice(extra);
    args.extend_from_slice(&["--out", out.to_str().unwrap()]);
    common::floatsim(&args)
}

/// Asserts exit status 1, exactly `message` on stderr, nothing on stdout, and no run directory.
fn assert_refused(o: &std::process::Output, out: &Path, message: &str) {
    assert_eq!(common::stderr(o), message);
    assert_eq!(common::exit_code(o), 1, "{}", common::stderr(o));
    assert_eq!(common::stdout(o), "");
    assert!(
        !out.exists(),
        "bad input left a run directory behind: {:?}",
        common::file_names(out)
    );
}

/// A scene copy in `dir` with `from` replaced by `to` in `file`; returns the copy's main file.
fn edited_scene(dir: &Path, edits: &[(&str, &str, &str)]) -> PathBuf {
    let main = common::scene_copy(dir);
    for (file, from, to) in edits {
        common::edit(&dir.join(file), from, to);
    }
    main
}

#[test]
fn a_missing_mjcf_file_is_named_with_the_os_reason() {
    let tmp = common::tempdir();
    let (mjcf, out) = (tmp.path().join("missing.xml"), tmp.path().join("run"));
    let o = run(&["--mjcf", mjcf.to_str().unwrap()], &out);
    assert_refused(
        &o,
        &out,
        &format!(
            "floatsim: error: cannot read model file '{}': No such file or directory (os error 2)\n",
            mjcf.display()
        ),
    );
}

#[test]
fn a_directory_given_as_mjcf_file_is_named_as_such() {
    let tmp = common::tempdir();
    let out = tmp.path().join("run");
    let o = run(&["--mjcf", tmp.path().to_str().unwrap()], &out);
    assert_refused(
        &o,
        &out,
        &format!(
            "floatsim: error: model file '{}' is not a regular file (a directory)\n",
            tmp.path().display()
        ),
    );
}

#[test]
fn an_unreadable_mjcf_file_is_named_with_the_os_reason() {
    use std::os::unix::fs::PermissionsExt;
    let tmp = common::tempdir();
    let mjcf = common::scene_copy(&tmp.path().join("scene"));
    std::fs::set_permissions(&mjcf, std::fs::Permissions::from_mode(0o000)).unwrap();
    // As root (CI's containers), mode 000 does not stop reads: then there is nothing to test.
    if std::fs::File::open(&mjcf).is_ok() {
        eprintln!("skipped: running as root, chmod 000 does not make a file unreadable");
        return;
    }
    let out = tmp.path().join("run");
    let o = run(&["--mjcf", mjcf.to_str().unwrap()], &out);
    assert_refused(
        &o,
        &out,
        &format!(
            "floatsim: error: cannot read model file '{}': Permission denied (os error 13)\n",
            mjcf.display()
        ),
    );
}

#[test]
fn a_file_that_is_not_xml_gets_the_xml_parser_message_with_its_line() {
    let tmp = common::tempdir();
    let (mjcf, out) = (tmp.path().join("notes.xml"), tmp.path().join("run"));
    std::fs::write(&mjcf, "just some notes\nnot a model\n").unwrap();
    let o = run(&["--mjcf", mjcf.to_str().unwrap()], &out);
    assert_refused(
        &o,
        &out,
        &format!(
            "floatsim: error: '{}' is not XML: unknown token at 1:1\n",
            mjcf.display()
        ),
    );
}

#[test]
fn an_mjcf_that_mujoco_rejects_gets_mujocos_message_with_the_element_and_line() {
    let tmp = common::tempdir();
    // A typo in an attribute, in the main file at line 12.
    let mjcf = edited_scene(
        tmp.path(),
        &[(
            "space_vehicle.xml",
            r#"<option gravity="0 0 0" integrator="RK4" timestep="0.001"/>"#,
            r#"<option gravity="0 0 0" integrator="RK4" timestep="0.001" gravty="1"/>"#,
        )],
    );
    let out = tmp.path().join("run");
    let o = run(&["--mjcf", mjcf.to_str().unwrap()], &out);
    assert_refused(
        &o,
        &out,
        &format!(
            "floatsim: error: MuJoCo could not load '{}': XML Error: Schema violation: unrecognized attribute: 'gravty'\n\nElement 'option', line 12\n",
            mjcf.display()
        ),
    );
}

#[test]
fn an_mjcf_without_the_camera_names_it_and_lists_the_cameras() {
    let tmp = common::tempdir();
    let mjcf = edited_scene(
        tmp.path(),
        &[(
            "coman.xml",
            r#"camera name="xtion""#,
            r#"camera name="kinect""#,
        )],
    );
    let out = tmp.path().join("run");
    let o = run(&["--mjcf", mjcf.to_str().unwrap()], &out);
    assert_refused(
        &o,
        &out,
        "floatsim: error: camera 'xtion' not found in the model; cameras: [cabin_side, cabin_rear, kinect]\n",
    );
}

#[test]
fn an_mjcf_with_the_torso_body_renamed_still_runs() {
    // The robot is found by its base, camera and joints: the body the camera rides on may have
    // any name (issue 15: a renamed body used to stop the run).
    let tmp = common::tempdir();
    let mjcf = edited_scene(
        tmp.path(),
        &[(
            "coman.xml",
            r#"body name="DWYTorso""#,
            r#"body name="Chest""#,
        )],
    );
    let out = tmp.path().join("run");
    let o = run(&["--mjcf", mjcf.to_str().unwrap()], &out);
    assert!(o.status.success(), "{}", common::stderr(&o));
}

#[test]
fn an_mjcf_without_the_torso_yaw_joint_names_it_and_lists_the_joints() {
    let tmp = common::tempdir();
    let mjcf = edited_scene(
        tmp.path(),
        &[
            (
                "coman.xml",
                r#"joint name="WaistYaw""#,
                r#"joint name="TorsoYaw""#,
            ),
            (
                "coman_servos.xml",
                r#"joint="WaistYaw""#,
                r#"joint="TorsoYaw""#,
            ),
        ],
    );
    let out = tmp.path().join("run");
    let o = run(&["--mjcf", mjcf.to_str().unwrap()], &out);
    assert_refused(
        &o,
        &out,
        "floatsim: error: joint 'WaistYaw' not found in the model; joints: [RHipSag, RHipLat, \
         RHipYaw, RKneeSag, RAnkLat, RAnkSag, LHipSag, LHipLat, LHipYaw, LKneeSag, LAnkLat, \
         LAnkSag, WaistLat, WaistSag, TorsoYaw, RShSag, RShLat, RShYaw, RElbj, RForearmPlate, \
         RWrj1, RWrj2, LShSag, LShLat, LShYaw, LElbj, LForearmPlate, LWrj1, LWrj2]\n",
    );
}

#[test]
fn a_controller_mjcf_whose_joints_differ_from_the_physics_names_the_difference() {
    let tmp = common::tempdir();
    let mjcf = edited_scene(
        tmp.path(),
        &[
            (
                "coman.xml",
                r#"joint name="RElbj""#,
                r#"joint name="RElbow""#,
            ),
            ("coman_servos.xml", r#"joint="RElbj""#, r#"joint="RElbow""#),
        ],
    );
    let out = tmp.path().join("run");
    let o = run(&["--controller-mjcf", mjcf.to_str().unwrap()], &out);
    assert_refused(
        &o,
        &out,
        "floatsim: error: the controller model does not match the physics model: joints differ \
         (physics has 29, controller 29); missing in the controller: [\"RElbj\"]; not in the \
         physics: [\"RElbow\"]\n",
    );
}

#[test]
fn rates_that_are_not_positive_or_do_not_divide_are_refused_by_name() {
    let tmp = common::tempdir();
    let cases: [(&[&str], &str); 6] = [
        (
            &["--control-rate", "0"],
            "invalid value for 'control_rate': 0 must be a finite number > 0",
        ),
        (
            &["--control-rate", "-5"],
            "invalid value for 'control_rate': -5 must be a finite number > 0",
        ),
        (
            &["--control-rate", "300"],
            "control rate 300 Hz does not divide the physics rate 1000 Hz into a whole number of steps",
        ),
        (
            &["--camera-rate", "7"],
            "camera rate 7 Hz does not divide the control rate 1000 Hz into a whole number of steps",
        ),
        (
            &["--camera-rate", "2000"],
            "camera rate 2000 Hz does not divide the control rate 1000 Hz into a whole number of steps",
        ),
        (
            &["--log-rate", "3"],
            "log rate 3 Hz does not divide the control rate 1000 Hz into a whole number of steps",
        ),
    ];
    for (i, (args, message)) in cases.iter().enumerate() {
        let out = tmp.path().join(format!("run{i}"));
        let o = run(args, &out);
        assert_refused(&o, &out, &format!("floatsim: error: {message}\n"));
    }
}

#[test]
fn durations_that_are_not_positive_and_finite_are_refused() {
    let tmp = common::tempdir();
    for (i, (value, shown)) in [("0", "0"), ("-1", "-1"), ("nan", "NaN"), ("inf", "inf")]
        .iter()
        .enumerate()
    {
        let out = tmp.path().join(format!("run{i}"));
        let o = common::floatsim(&[
            "run",
            "--duration",
            value,
            "--no-images",
            "--out",
            out.to_str().unwrap(),
        ]);
        assert_refused(
            &o,
            &out,
            &format!(
                "floatsim: error: invalid value for 'duration': {shown} must be a finite number > 0\n"
            ),
        );
    }
}

#[test]
fn gains_and_numbers_of_the_wrong_sign_or_not_finite_are_refused_by_name() {
    let tmp = common::tempdir();
    let cases: [(&[&str], &str); 5] = [
        (
            &["--vs-gain", "-0.2"],
            "invalid value for 'vs_gain': -0.2 is out of range: valid ≥ 0 and ≤ 1000 1/s (the control rate)",
        ),
        (
            &["--posture-gain", "nan"],
            "invalid value for 'posture_gain': NaN is out of range: valid ≥ 0 and ≤ 1000 1/s (the control rate)",
        ),
        (
            &["--epsilon", "inf"],
            "invalid value for 'epsilon': inf is out of range: valid ≥ 0 and ≤ 1000000",
        ),
        (
            &["--max-joint-velocity", "0"],
            "invalid value for 'max_joint_velocity': 0 is out of range: valid > 0 and ≤ 100 rad/s",
        ),
        (
            &["--yaw-target", "-inf"],
            "invalid value for 'yaw_target': -inf must be a finite angle [rad]",
        ),
    ];
    for (i, (args, message)) in cases.iter().enumerate() {
        let out = tmp.path().join(format!("run{i}"));
        let o = run(args, &out);
        assert_refused(&o, &out, &format!("floatsim: error: {message}\n"));
    }
}

#[test]
fn a_yaw_target_that_turns_the_pattern_out_of_view_is_refused_as_infeasible() {
    let tmp = common::tempdir();
    let out = tmp.path().join("run");
    let o = run(&["--yaw-target", "2"], &out);
    assert_refused(
        &o,
        &out,
        "floatsim: error: pattern dot dot0 is outside the image at the goal camera pose (yaw \
         target 2 rad): the task is not feasible\n",
    );
}

#[test]
fn a_number_that_does_not_parse_is_refused_by_the_command_line_parser() {
    let tmp = common::tempdir();
    let out = tmp.path().join("run");
    let o = run(&["--vs-gain", "fast"], &out);
    assert_eq!(
        common::stderr(&o),
        "error: invalid value 'fast' for '--vs-gain <VS_GAIN>': invalid float literal\n\n\
         For more information, try '--help'.\n"
    );
    assert_eq!(common::exit_code(&o), 2);
    assert!(!out.exists());
}

#[test]
fn an_unknown_task_is_shown_with_a_caret_under_it_and_the_valid_names() {
    let tmp = common::tempdir();
    let out = tmp.path().join("run");
    let o = run(&["--stack", "(VS / PP) << CMC"], &out);
    assert_refused(
        &o,
        &out,
        "floatsim: error: unknown task 'PP' at position 6 in stack expression:\n  \
         (VS / PP) << CMC\n        ^^\n\
         valid tasks: VS, P, ATT, COM; valid constraints: CMC, JOINTS, CONT, SCA\n",
    );
}

#[test]
fn a_malformed_stack_is_shown_with_a_caret_at_the_position() {
    let tmp = common::tempdir();
    let cases = [
        (
            "(VS / P << CMC",
            "unclosed '(' at position 0 in stack expression:\n  (VS / P << CMC\n  ^\n",
        ),
        (
            "VS << JOINTS JOINTS",
            "unexpected 'JOINTS' after a complete stack (expected '+', '/', '<<' or the end) at \
             position 13 in stack expression:\n  VS << JOINTS JOINTS\n               ^^^^^^\n",
        ),
        (
            "VS << JOINTS + JOINTS",
            "duplicate constraint 'JOINTS' (first used at position 6) at position 15 in stack \
             expression:\n  VS << JOINTS + JOINTS\n                 ^^^^^^\n",
        ),
        (
            "-1*VS << JOINTS",
            "weight must be between 0 and 1e6, got -1 at position 0 in stack \
             expression:\n  -1*VS << JOINTS\n  ^^\n",
        ),
    ];
    for (i, (stack, message)) in cases.iter().enumerate() {
        let out = tmp.path().join(format!("run{i}"));
        let o = run(&["--stack", stack], &out);
        assert_refused(&o, &out, &format!("floatsim: error: {message}"));
    }
}

#[test]
fn features_of_a_file_that_is_not_an_image_exit_with_status_2() {
    let tmp = common::tempdir();
    let fake = tmp.path().join("frame.png");
    std::fs::write(&fake, "not an image\n").unwrap();
    let o = common::floatsim(&["features", fake.to_str().unwrap()]);
    assert_eq!(
        common::stderr(&o),
        format!(
            "floatsim: error: '{}' is not a PNG image: The image format could not be determined\n",
            fake.display()
        )
    );
    assert_eq!(common::exit_code(&o), 2);

    let missing = tmp.path().join("missing.png");
    let o = common::floatsim(&["features", missing.to_str().unwrap()]);
    assert_eq!(
        common::stderr(&o),
        format!(
            "floatsim: error: cannot read image '{}': No such file or directory (os error 2)\n",
            missing.display()
        )
    );
    assert_eq!(common::exit_code(&o), 2);
}

#[test]
fn features_of_an_image_without_the_four_dots_exit_with_status_3() {
    let tmp = common::tempdir();
    let white = tmp.path().join("white.png");
    image::RgbImage::from_pixel(64, 48, image::Rgb([255, 255, 255]))
        .save(&white)
        .unwrap();
    let o = common::floatsim(&["features", white.to_str().unwrap()]);
    assert_eq!(
        common::stderr(&o),
        format!(
            "floatsim: features lost: found 0 green blobs in '{}', need exactly 4\n",
            white.display()
        )
    );
    assert_eq!(common::exit_code(&o), 3);
}

#[test]
fn an_output_directory_that_cannot_be_created_is_refused_before_the_run() {
    let tmp = common::tempdir();
    let file = tmp.path().join("a-file");
    std::fs::write(&file, "x").unwrap();
    let under_file = file.join("run");
    let o = run(&[], &under_file);
    assert_refused(
        &o,
        &under_file,
        &format!(
            "floatsim: error: cannot create output directory '{}': Not a directory (os error 20)\n",
            under_file.display()
        ),
    );
    assert_eq!(std::fs::read(&file).unwrap(), b"x");

    let proc_dir = Path::new("/proc/floatsim-x");
    let o = run(&[], proc_dir);
    assert_refused(
        &o,
        proc_dir,
        "floatsim: error: cannot create output directory '/proc/floatsim-x': No such file or \
         directory (os error 2)\n",
    );

    let o = common::floatsim(&["render", "--out", under_file.to_str().unwrap()]);
    assert_eq!(
        common::stderr(&o),
        format!(
            "floatsim: error: cannot write '{}': '{}' is not a directory\n",
            under_file.display(),
            file.display()
        )
    );
    assert_eq!(common::exit_code(&o), 1);
}

#[test]
fn an_output_directory_that_holds_an_earlier_run_is_refused_and_left_untouched() {
    let tmp = common::tempdir();
    let out = tmp.path().join("run");
    let first = run(&[], &out);
    assert!(first.status.success(), "{}", common::stderr(&first));
    let before: Vec<(String, Vec<u8>)> = common::file_names(&out)
        .into_iter()
        .map(|n| {
            let bytes = std::fs::read(out.join(&n)).unwrap();
            (n, bytes)
        })
        .collect();
    assert!(before.iter().any(|(n, _)| n == "summary.json"));

    let message = format!(
        "floatsim: error: output directory '{}' already holds files; floatsim never overwrites a \
         run: choose a new --out\n",
        out.display()
    );
    for o in [
        run(&["--stack", "VS << JOINTS"], &out),
        common::floatsim(&[
            "reproduce",
            "--duration",
            "0.1",
            "--no-images",
            "--out",
            out.to_str().unwrap(),
        ]),
    ] {
        assert_eq!(common::stderr(&o), message);
        assert_eq!(common::exit_code(&o), 1);
    }
    let after: Vec<(String, Vec<u8>)> = common::file_names(&out)
        .into_iter()
        .map(|n| {
            let bytes = std::fs::read(out.join(&n)).unwrap();
            (n, bytes)
        })
        .collect();
    assert!(
        before == after,
        "the earlier run's files changed: {:?} → {:?}",
        before.iter().map(|(n, _)| n).collect::<Vec<_>>(),
        after.iter().map(|(n, _)| n).collect::<Vec<_>>()
    );
}

#[test]
fn runs_too_long_to_keep_are_refused_before_they_start() {
    let tmp = common::tempdir();
    let out = tmp.path().join("run");
    let long = |args: &[&str]| {
        let mut all = vec!["run", "--no-images", "--out", out.to_str().unwrap()];
        all.extend_from_slice(args);
        common::floatsim(&all)
    };
    let o = long(&["--duration", "1e300"]);
    assert_refused(&o, &out, "floatsim: error: invalid value for 'duration': 1e300 s is longer than the 86400 s a run may last\n");
    let o = long(&["--duration", "5000", "--log-rate", "1000"]);
    assert_refused(
        &o,
        &out,
        "floatsim: error: invalid value for 'log_rate': 5000000 rows of timeseries.csv are more than the 2000000 a run keeps; lower the log rate or the duration\n",
    );
}
