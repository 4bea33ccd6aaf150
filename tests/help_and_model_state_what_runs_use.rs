//! What a user reads before a run is what the run uses: `run --help` shows the default of every
//! parameter it has a flag for, equal to the code's defaults, and `model --json` gives the
//! camera's initial pose in the form `--goal-camera-pose` takes (a goal at the initial pose is
//! a task already done) and its intrinsics.

mod common;

use floatsim::config::scenario::Scenario;

#[test]
fn run_help_shows_every_default_from_the_code() {
    let o = common::floatsim(&["run", "--help"]);
    assert!(o.status.success());
    let help = String::from_utf8(o.stdout).unwrap();
    let defaults = toml::Table::try_from(Scenario::default()).unwrap();
    let mut shown = 0;
    for (key, value) in &defaults {
        let flag = format!("--{}", key.replace('_', "-"));
        let Some(at) = help.find(&format!("{flag} ")) else {
            continue; // config-only keys (weights, images) have no flag
        };
        let entry = &help[at..];
        let entry = &entry[..entry[2..].find("\n      --").map_or(entry.len(), |e| e + 2)];
        let value = match value {
            toml::Value::String(s) if s.contains(' ') => format!("\"{s}\""),
            toml::Value::String(s) => s.clone(),
            v => v.to_string(),
        };
        assert!(
            entry.contains(&format!("[default: {value}]")),
            "{flag}: the help does not show its default {value}:\n{entry}"
        );
        shown += 1;
    }
    assert!(shown >= 12, "{shown} defaults shown");
    for (flag, default) in [
        ("--duration", "60.0"),
        ("--stack", "(VS / P) << (CMC + JOINTS)"),
        ("--vs-gain", "0.2"),
        ("--control-rate", "1000.0"),
        ("--self-collision", "physical"),
    ] {
        let at = help.find(&format!("{flag} ")).unwrap();
        assert!(help[at..].contains(default), "{flag} {default}");
    }
}

#[test]
fn the_help_introduces_any_floating_robot_and_where_to_start() {
    let o = common::floatsim(&["--help"]);
    assert!(o.status.success());
    let help = String::from_utf8(o.stdout).unwrap();
    let first = help.lines().next().unwrap_or_default();
    assert!(
        first.starts_with("MuJoCo co-simulation of a humanoid floating in a space cabin (COMAN built in, any floating robot from an MJCF or URDF profile)"),
        "{first}"
    );
    assert!(!help.contains("the COMAN humanoid"), "{help}");
    assert!(
        help.contains("Start with `floatsim reproduce`") && help.contains("--robot PROFILE.toml"),
        "{help}"
    );
}

#[test]
fn the_model_gives_the_cameras_initial_pose_and_intrinsics() {
    let o = common::floatsim(&["model", "--json"]);
    assert!(o.status.success(), "{}", common::stderr(&o));
    let model: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let xtion = model["cameras"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["name"] == "xtion")
        .unwrap();
    // 45° vertical field of view over 480 rows: f = 240 / tan(22.5°).
    let f = xtion["intrinsics"]["f"].as_f64().unwrap();
    assert!((f - 240.0 / 22.5f64.to_radians().tan()).abs() < 1e-9, "{f}");
    assert_eq!(xtion["intrinsics"]["cx"], 319.5);
    assert_eq!(xtion["intrinsics"]["cy"], 239.5);
    let pose: Vec<String> = xtion["initial_pose"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap().to_string())
        .collect();
    assert_eq!(pose.len(), 7);
    let tmp = common::tempdir();
    let out = tmp.path().join("run");
    let mut args = vec![
        "run",
        "--duration",
        "0.1",
        "--no-images",
        "--out",
        out.to_str().unwrap(),
        "--goal-camera-pose",
    ];
    args.extend(pose.iter().map(String::as_str));
    let o = common::floatsim(&args);
    assert!(o.status.success(), "{}", common::stderr(&o));
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let e0 = summary["initial_visual_error_px"].as_f64().unwrap();
    assert!(e0 < 0.5, "a goal at the initial pose leaves {e0} px to do");
}
