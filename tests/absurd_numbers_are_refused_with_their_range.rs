//! Class 7, non-finite or absurd numbers: every number a user gives has a valid range, said in
//! the error, and a value outside it is refused before anything runs, never carried into wrong
//! results. The ranges: state entries within ±10⁴ (m, rad, m/s, rad/s) and quaternions of unit
//! norm (±10⁻³); model lengths within 10⁴ m and masses within 10⁶ kg, every number finite;
//! stack weights and QP weights within [0, 10⁶]; gains within [0, control rate]; joint speeds
//! within (0, 100] rad/s; a goal position within 100 m; SCA distances within 0.5 m and 1 m;
//! durations of whole control periods, at most a day. (A QP that fails at every tick is an
//! error too: see faults_are_handled_and_recorded.rs.)

mod common;

use std::path::Path;

fn assert_refused(o: &std::process::Output, message: &str) {
    assert_eq!(common::stderr(o), message);
    assert_eq!(common::exit_code(o), 1);
    assert_eq!(common::stdout(o), "");
}

/// A state file at the initial keyframe's shape with `edit` applied.
fn state(dir: &Path, name: &str, edit: impl Fn(&mut Vec<f64>, &mut Vec<f64>)) -> String {
    let mut qpos = vec![0.0; 36];
    qpos[2] = 0.7;
    qpos[3] = 1.0;
    let mut qvel = vec![0.0; 35];
    edit(&mut qpos, &mut qvel);
    let path = dir.join(name);
    std::fs::write(
        &path,
        serde_json::json!({"qpos": qpos, "qvel": qvel}).to_string(),
    )
    .unwrap();
    path.to_str().unwrap().to_string()
}

#[test]
fn cmm_refuses_states_beyond_what_double_precision_resolves() {
    let tmp = common::tempdir();
    let range = "is out of range: every entry is finite and within ±1e4 (m, rad, m/s, rad/s), where double precision still resolves the robot's millimetres";
    for (name, edit, message) in [
        (
            "far.json",
            (|q: &mut Vec<f64>, _: &mut Vec<f64>| q[0] = 1e300) as fn(&mut Vec<f64>, &mut Vec<f64>),
            format!("qpos[0] = 1e300 {range}"),
        ),
        ("1e12.json", |q, _| q[1] = 1e12, format!("qpos[1] = 1e12 {range}")),
        ("fast.json", |_, v| v[7] = -1e5, format!("qvel[7] = -100000 {range}")),
        (
            "zero-quat.json",
            |q, _| q[3] = 0.0,
            "qpos[3..7] of joint 'Waist' is a quaternion of norm 0, not a unit quaternion (within 1e-3 of 1)".into(),
        ),
        (
            "long-quat.json",
            |q, _| q[3] = 2.0,
            "qpos[3..7] of joint 'Waist' is a quaternion of norm 2, not a unit quaternion (within 1e-3 of 1)".into(),
        ),
    ] {
        let path = state(tmp.path(), name, edit);
        let o = common::floatsim(&["cmm", "--state", &path]);
        assert_refused(&o, &format!("floatsim: error: '{path}': {message}\n"));
    }
    // A quaternion rounded by hand is normalised, and A(q) is that of the unit quaternion.
    let rounded = state(tmp.path(), "rounded.json", |q, _| {
        q[3] = 0.7071;
        q[6] = 0.7071;
    });
    let exact = state(tmp.path(), "exact.json", |q, _| {
        q[3] = std::f64::consts::FRAC_1_SQRT_2;
        q[6] = std::f64::consts::FRAC_1_SQRT_2;
    });
    let a: Vec<serde_json::Value> = [rounded, exact]
        .iter()
        .map(|p| {
            let o = common::floatsim(&["cmm", "--state", p]);
            assert!(o.status.success(), "{}", common::stderr(&o));
            serde_json::from_str(&common::stdout(&o)).unwrap()
        })
        .collect();
    let flat = |v: &serde_json::Value| -> Vec<f64> {
        v["A"]
            .as_array()
            .unwrap()
            .iter()
            .flat_map(|r| r.as_array().unwrap().iter().map(|x| x.as_f64().unwrap()))
            .collect()
    };
    for (x, y) in flat(&a[0]).iter().zip(flat(&a[1])) {
        assert!((x - y).abs() < 1e-12, "{x} vs {y}");
    }
    // Numbers JSON cannot hold are the parser's error, with the position.
    let inf = tmp.path().join("inf.json");
    std::fs::write(&inf, r#"{"qpos": [1e999], "qvel": []}"#).unwrap();
    let o = common::floatsim(&["cmm", "--state", inf.to_str().unwrap()]);
    assert_refused(
        &o,
        &format!(
            "floatsim: error: '{}' is not a state {{\"qpos\": [..], \"qvel\": [..]}}: number out of range at line 1 column 15\n",
            inf.display()
        ),
    );
}

#[test]
fn an_mjcf_with_a_non_finite_or_absurd_number_is_refused_by_element() {
    let tmp = common::tempdir();
    let cases = [
        (
            r#"<body name="RHipMot" pos="0 -0.023 0">"#,
            r#"<body name="RHipMot" pos="nan -0.023 0">"#,
            "'{dir}/coman.xml' line 74: <body name=\"RHipMot\"> pos = \"nan -0.023 0\" holds a number that is not finite",
        ),
        (
            r#"<body name="RHipMot" pos="0 -0.023 0">"#,
            r#"<body name="RHipMot" pos="0 -1e400 0">"#,
            "'{dir}/coman.xml' line 74: <body name=\"RHipMot\"> pos = \"0 -1e400 0\" holds a number that is not finite",
        ),
        (
            r#"<body name="RHipMot" pos="0 -0.023 0">"#,
            r#"<body name="RHipMot" pos="1e30 -0.023 0">"#,
            "'{dir}/space_vehicle.xml': body 'RHipMot' pos = [1e30, -0.023, 0.0] is out of range: valid |value| ≤ 1e4 m",
        ),
        (
            r#"mass="1.8108695""#,
            r#"mass="1e9""#,
            "'{dir}/space_vehicle.xml': body 'Waist' mass = [1000000000.0] is out of range: valid |value| ≤ 1e6 kg",
        ),
    ];
    for (i, (from, to, message)) in cases.iter().enumerate() {
        let dir = tmp.path().join(format!("scene{i}"));
        let mjcf = common::scene_copy(&dir);
        common::edit(&dir.join("coman.xml"), from, to);
        let message = message.replace("{dir}", dir.to_str().unwrap());
        for command in ["model", "render", "run"] {
            let mut args = vec![command, "--mjcf", mjcf.to_str().unwrap()];
            let png = tmp.path().join("x.png");
            if command == "render" {
                args.extend(["--out", png.to_str().unwrap()]);
            }
            let o = common::floatsim(&args);
            assert_refused(&o, &format!("floatsim: error: {message}\n"));
        }
    }
}

#[test]
fn stack_weights_beyond_a_million_are_refused_also_as_products() {
    for (stack, message) in [
        (
            "1e308*1e308*VS << JOINTS",
            "weight must be between 0 and 1e6, got 1e308 at position 0 in stack expression:\n  1e308*1e308*VS << JOINTS\n  ^^^^^\n",
        ),
        (
            "1e5*1e5*VS << JOINTS",
            "weight must be between 0 and 1e6, got 1e10 at position 0 in stack expression:\n  1e5*1e5*VS << JOINTS\n  ^^^^^^^\n",
        ),
        (
            "VS / 2e6*P << JOINTS",
            "weight must be between 0 and 1e6, got 2000000 at position 5 in stack expression:\n  VS / 2e6*P << JOINTS\n       ^^^\n",
        ),
    ] {
        let o = common::floatsim(&["run", "--stack", stack]);
        assert_refused(&o, &format!("floatsim: error: {message}"));
    }
}

#[test]
fn run_numbers_out_of_their_range_are_refused_with_the_range() {
    let cases: [(&[&str], &str); 10] = [
        (
            &["--vs-gain", "1e300"],
            "invalid value for 'vs_gain': 1e300 is out of range: valid ≥ 0 and ≤ 1000 1/s (the control rate)",
        ),
        (
            &["--posture-gain", "1001"],
            "invalid value for 'posture_gain': 1001 is out of range: valid ≥ 0 and ≤ 1000 1/s (the control rate)",
        ),
        (
            &["--epsilon", "1e7"],
            "invalid value for 'epsilon': 10000000 is out of range: valid ≥ 0 and ≤ 1000000",
        ),
        (
            &["--max-joint-velocity", "1000"],
            "invalid value for 'max_joint_velocity': 1000 is out of range: valid > 0 and ≤ 100 rad/s",
        ),
        (
            &["--goal-camera-pose", "1000", "0", "0", "1", "0", "0", "0"],
            "invalid value for 'goal_camera_pose': position [1000.0, 0.0, 0.0] m is out of range: valid |x|, |y|, |z| ≤ 100 m",
        ),
        (
            &["--goal-camera-pose", "0", "0", "0.7", "0", "0", "0", "0"],
            "invalid value for 'goal_camera_pose': [0.0, 0.0, 0.7, 0.0, 0.0, 0.0, 0.0] must be 7 finite numbers: x y z [m] and a unit quaternion w x y z (its norm is 0)",
        ),
        (
            &["--duration", "1e9"],
            "invalid value for 'duration': 1e9 s is longer than the 86400 s a run may last",
        ),
        (
            &["--sca-gain", "1e4"],
            "invalid value for 'sca_gain': 10000 is out of range: valid ≥ 0 and ≤ 1000 1/s (the control rate)",
        ),
        (
            &["--sca-safety-distance", "10"],
            "invalid value for 'sca_safety_distance': SCA: safety distance d_s = 10 m must be ≥ 0 and ≤ 0.5 m",
        ),
        (
            &["--sca-influence-distance", "20"],
            "invalid value for 'sca_influence_distance': SCA: influence distance d_i = 20 m must be larger than the safety distance d_s = 0.02 m and ≤ 1 m",
        ),
    ];
    let tmp = common::tempdir();
    for (i, (args, message)) in cases.iter().enumerate() {
        let out = tmp.path().join(format!("run{i}"));
        let mut all = vec!["run"];
        all.extend_from_slice(args);
        all.extend(["--out", out.to_str().unwrap()]);
        let o = common::floatsim(&all);
        assert_refused(&o, &format!("floatsim: error: {message}\n"));
        assert!(!out.exists());
    }
    // Config-only keys have ranges too.
    for (line, message) in [
        (
            "vs_weight = 1e7",
            "invalid value for 'vs_weight': 10000000 is out of range: valid ≥ 0 and ≤ 1000000",
        ),
        (
            "joint_limit_margin = 4.0",
            "invalid value for 'joint_limit_margin': 4 is out of range: valid ≥ 0 and ≤ 3.141592653589793 rad",
        ),
    ] {
        let cfg = tmp.path().join("c.toml");
        std::fs::write(&cfg, format!("{line}\n")).unwrap();
        let o = common::floatsim(&["run", "--config", cfg.to_str().unwrap()]);
        assert_refused(&o, &format!("floatsim: error: {message}\n"));
    }
}
