//! Class 5, config against flags: a flag overrides the file's key and also its alternative
//! (`--yaw-target` replaces a `goal_camera_pose`, `--mjcf` a `scene`); two alternatives given
//! together are an error, in the file or on the command line; `reproduce` refuses the keys it
//! chooses itself; an array longer or shorter than its key takes is refused, not truncated.

mod common;

use std::path::Path;

use floatsim::config::scenario::Scenario;

/// The goal pose of a 0.7 rad turn (any unit quaternion would do).
const POSE: &str =
    "[0.006648595, 0.005755622, 0.670416, 0.640998583, 0.641509227, -0.298100775, -0.297863487]";

fn write(dir: &Path, name: &str, text: &str) -> std::path::PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

fn config_of(dir: &Path) -> Scenario {
    Scenario::from_toml(&std::fs::read_to_string(dir.join("config.toml")).unwrap()).unwrap()
}

fn assert_refused(o: &std::process::Output, status: i32, message: &str) {
    assert_eq!(common::stderr(o), message);
    assert_eq!(common::exit_code(o), status);
    assert_eq!(common::stdout(o), "");
}

#[test]
fn yaw_target_on_the_command_line_replaces_the_files_goal_camera_pose() {
    let tmp = common::tempdir();
    let cfg = write(
        tmp.path(),
        "goal.toml",
        &format!("goal_camera_pose = {POSE}\nduration = 0.05\nimages = false\n"),
    );
    let out = tmp.path().join("run");
    let o = common::floatsim(&[
        "run",
        "--config",
        cfg.to_str().unwrap(),
        "--yaw-target",
        "0.5",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", common::stderr(&o));
    let got = config_of(&out);
    assert_eq!(got.goal_camera_pose, None);
    assert_eq!(got.yaw_target, 0.5);
    // Without the flag, the file's pose is the goal and no yaw target is written.
    let out = tmp.path().join("run2");
    let o = common::floatsim(&[
        "run",
        "--config",
        cfg.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", common::stderr(&o));
    assert!(config_of(&out).goal_camera_pose.is_some());
    let text = std::fs::read_to_string(out.join("config.toml")).unwrap();
    assert!(!text.contains("yaw_target"), "{text}");
}

#[test]
fn mjcf_on_the_command_line_replaces_the_files_scene() {
    let tmp = common::tempdir();
    let cfg = write(
        tmp.path(),
        "scene.toml",
        "scene = \"cabin_feet_held\"\nduration = 0.05\nimages = false\n",
    );
    let out = tmp.path().join("run");
    let mjcf = common::repo("mjcf/space_vehicle.xml");
    let o = common::floatsim(&[
        "run",
        "--config",
        cfg.to_str().unwrap(),
        "--mjcf",
        mjcf.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", common::stderr(&o));
    let got = config_of(&out);
    assert_eq!(got.scene, None);
    assert_eq!(got.mjcf.as_deref(), Some(mjcf.as_path()));
}

#[test]
fn alternatives_given_together_are_refused() {
    let tmp = common::tempdir();
    let o = common::floatsim(&[
        "run",
        "--yaw-target",
        "0.5",
        "--goal-camera-pose",
        "0",
        "0",
        "0.7",
        "1",
        "0",
        "0",
        "0",
    ]);
    assert_eq!(common::exit_code(&o), 2);
    assert!(
        common::stderr(&o).starts_with(
            "error: the argument '--yaw-target <YAW_TARGET>' cannot be used with '--goal-camera-pose <X> <Y> <Z> <QW> <QX> <QY> <QZ>'\n"
        ),
        "{}",
        common::stderr(&o)
    );
    let cfg = write(
        tmp.path(),
        "both.toml",
        "scene = \"cabin\"\nmjcf = \"mjcf/space_vehicle.xml\"\n",
    );
    let o = common::floatsim(&["run", "--config", cfg.to_str().unwrap()]);
    assert_refused(
        &o,
        1,
        &format!(
            "floatsim: error: config file '{}': 'scene' and 'mjcf' are alternatives: set one of them\n",
            cfg.display()
        ),
    );
    let cfg = write(
        tmp.path(),
        "goals.toml",
        &format!("yaw_target = 0.5\ngoal_camera_pose = {POSE}\n"),
    );
    let o = common::floatsim(&["run", "--config", cfg.to_str().unwrap()]);
    assert_refused(
        &o,
        1,
        &format!(
            "floatsim: error: config file '{}': 'yaw_target' and 'goal_camera_pose' are alternatives: set one of them\n",
            cfg.display()
        ),
    );
}

#[test]
fn reproduce_refuses_the_keys_it_chooses_itself() {
    let tmp = common::tempdir();
    for (key, line) in [
        ("stack", "stack = \"VS << JOINTS\""),
        ("mjcf", "mjcf = \"mjcf/space_vehicle.xml\""),
        ("scene", "scene = \"cabin\""),
    ] {
        let cfg = write(tmp.path(), &format!("{key}.toml"), &format!("{line}\n"));
        let out = tmp.path().join(format!("repro-{key}"));
        let o = common::floatsim(&[
            "reproduce",
            "--config",
            cfg.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ]);
        assert_refused(
            &o,
            1,
            &format!(
                "floatsim: error: config file '{}' sets '{key}', which reproduce chooses itself (its six stacks in the built-in scenes, feet held for S_VS-CONT); use `floatsim run --config ...` for one stack\n",
                cfg.display()
            ),
        );
        assert!(!out.exists());
    }
    let o = common::floatsim(&["reproduce", "--mjcf", "mjcf/space_vehicle.xml"]);
    assert_refused(
        &o,
        1,
        "floatsim: error: reproduce runs the built-in scenes (free-floating, and feet-held for S_VS-CONT); use --controller-mjcf for a model-mismatch study, or `floatsim run --mjcf ... --stack ...` for one stack in another scene\n",
    );
    let o = common::floatsim(&["reproduce", "--stack", "VS << JOINTS"]);
    assert_refused(
        &o,
        1,
        "floatsim: error: reproduce runs its six stacks (the paper's four and two with SCA); use `floatsim run --stack ...` for another one\n",
    );
}

#[test]
fn a_goal_pose_of_other_than_seven_numbers_is_refused_not_truncated() {
    let tmp = common::tempdir();
    for (n, numbers) in [
        (8, "[0, 0, 0.7, 1, 0, 0, 0, 5]"),
        (6, "[0, 0, 0.7, 1, 0, 0]"),
    ] {
        let cfg = write(
            tmp.path(),
            &format!("pose{n}.toml"),
            &format!("goal_camera_pose = {numbers}\n"),
        );
        let o = common::floatsim(&["run", "--config", cfg.to_str().unwrap()]);
        let err = common::stderr(&o);
        assert_eq!(common::exit_code(&o), 1);
        assert!(
            err.starts_with(&format!(
                "floatsim: error: config file '{}': TOML parse error at line 1, column 20\n",
                cfg.display()
            )) && err.contains(&format!(
                "{n} numbers where x y z [m] and the quaternion qw qx qy qz take exactly 7\n"
            )),
            "{err}"
        );
    }
}
