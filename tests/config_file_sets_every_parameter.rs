//! `--config FILE.toml` sets every parameter of a run, rejects unknown keys by name, yields to
//! flags, and the run directory's `config.toml` repeats the run byte for byte.

mod common;

use std::path::{Path, PathBuf};

use floatsim::config::scenario::{GroupScale, ReorientSettings, Scenario, SceneChoice, Solver};
use floatsim::scene::SelfCollision;
use floatsim::vision::interaction::DepthChoice;

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

fn config_of(run: &Path) -> Scenario {
    let text = std::fs::read_to_string(run.join("config.toml")).unwrap();
    Scenario::from_toml(&text).unwrap_or_else(|e| panic!("the run's config.toml: {e}"))
}

#[test]
fn an_unknown_key_is_rejected_by_name_with_its_line() {
    let tmp = common::tempdir();
    let cfg = write(tmp.path(), "cfg.toml", "duration = 0.2\nvs_gian = 0.3\n");
    let out = tmp.path().join("run");
    let o = common::floatsim(&[
        "run",
        "--config",
        cfg.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    let err = common::stderr(&o);
    let head = format!(
        "floatsim: error: config file '{}': TOML parse error at line 2, column 1\n  |\n2 | vs_gian = 0.3\n  | ^^^^^^^\nunknown field `vs_gian`, expected one of `stack`, `duration`, ",
        cfg.display()
    );
    assert!(err.starts_with(&head), "{err}");
    assert_eq!(common::exit_code(&o), 1);
    assert!(!out.exists(), "a refused config left a run directory");
}

#[test]
fn a_value_of_the_wrong_type_or_range_is_rejected_by_key() {
    let tmp = common::tempdir();
    let cases = [
        (
            "duration = \"long\"\n",
            "TOML parse error at line 1, column 12\n  |\n1 | duration = \"long\"\n  |            ^^^^^^\ninvalid type: string \"long\", expected f64\n",
        ),
        (
            "duration = 0.2\ncamera_rate = -10.0\n",
            "invalid value for 'camera_rate': -10 must be a finite number > 0",
        ),
        (
            "duration = 0.2\nvs_depth = \"deep\"\n",
            "TOML parse error at line 2, column 12\n  |\n2 | vs_depth = \"deep\"\n  |            ^^^^^^\nunknown variant `deep`, expected one of `current`, `desired`, `mean`\n",
        ),
    ];
    for (i, (text, message)) in cases.iter().enumerate() {
        let cfg = write(tmp.path(), &format!("cfg{i}.toml"), text);
        let out = tmp.path().join(format!("run{i}"));
        let o = common::floatsim(&[
            "run",
            "--config",
            cfg.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ]);
        let shown = if message.starts_with("invalid value") {
            format!("floatsim: error: {message}\n")
        } else {
            format!(
                "floatsim: error: config file '{}': {message}\n",
                cfg.display()
            )
        };
        assert_eq!(common::stderr(&o), shown);
        assert_eq!(common::exit_code(&o), 1);
        assert!(!out.exists());
    }
}

#[test]
fn a_missing_config_file_is_named() {
    let tmp = common::tempdir();
    let cfg = tmp.path().join("missing.toml");
    let o = common::floatsim(&["run", "--config", cfg.to_str().unwrap()]);
    assert_eq!(
        common::stderr(&o),
        format!(
            "floatsim: error: cannot read config file '{}': No such file or directory (os error 2)\n",
            cfg.display()
        )
    );
    assert_eq!(common::exit_code(&o), 1);
}

/// A scenario in which every parameter differs from the default.
fn every_parameter_changed() -> Scenario {
    let scene = common::repo("mjcf/space_vehicle.xml");
    // Listed without `..Scenario::default()` on purpose: a new parameter must be added here.
    Scenario {
        stack: "(VS / 0.5*P) << (CMC + JOINTS)".into(),
        duration: 0.2,
        // An alternative to goal_camera_pose: see the_alternatives_come_from_the_file_too.
        yaw_target: Scenario::default().yaw_target,
        // The initial camera pose turned by 0.7 rad about the vertical through the CoM.
        goal_camera_pose: Some([
            0.006648595,
            0.005755622,
            0.670416,
            0.640998583,
            0.641509227,
            -0.298100775,
            -0.297863487,
        ]),
        control_rate: 500.0,
        camera_rate: 20.0,
        log_rate: Some(50.0),
        epsilon: 2e-3,
        vs_gain: 0.3,
        vs_weight: 2.0,
        vs_depth: DepthChoice::Mean,
        posture_gain: 0.2,
        posture_weight_base: 0.5,
        posture_weight_torso_yaw: 50.0,
        posture_weight_joints: 2.0,
        max_joint_velocity: 0.8,
        joint_limit_margin: 0.01,
        sca_safety_distance: 0.015,
        sca_influence_distance: 0.05,
        sca_gain: 3.0,
        // An alternative to mjcf: see the_alternatives_come_from_the_file_too.
        scene: None,
        mjcf: Some(scene.clone()),
        controller_mjcf: Some(scene),
        // Alternatives to mjcf and controller_mjcf: see a_robot_profile_comes_from_the_file.
        robot: None,
        controller_robot: None,
        seed: 7,
        camera_noise_sigma: 2.0,
        camera_salt_pepper: 0.001,
        camera_blur: 0.5,
        camera_latency: 0.004,
        camera_drop_probability: 0.1,
        initial_base_twist: [0.0, 0.0, 0.0, 0.0, 0.0, 0.01],
        controller_mass_scale: GroupScale {
            arms: 1.1,
            legs: 0.9,
            torso: 1.05,
        },
        controller_inertia_scale: GroupScale {
            arms: 1.2,
            legs: 0.8,
            torso: 1.0,
        },
        attitude_target: Some([0.9238795, 0.0, 0.0, 0.3826834]),
        attitude_gain: 0.7,
        reorient: Some(ReorientSettings {
            max_amplitude: 0.3,
            speed_fraction: 0.5,
            settle_below_deg: 3.0,
            correct_off_axis: true,
        }),
        self_collision: Some(SelfCollision::Detect),
        solver: Solver::Clarabel,
        render_quality_high: true,
        images: false,
        // A task's own table (a task the stack does not name is checked, then unused).
        task: std::collections::BTreeMap::from([(
            "COM".to_string(),
            toml::from_str("gain = 1.5\ntarget = [0.0, 0.0, 0.5]").unwrap(),
        )]),
        // Your own controller in the stack's place: see EXTERNAL_KEYS.
        controller_exec: None,
        controller_deadline: None,
    }
}

/// Keys that are one of two alternatives (`scene` or `mjcf`, `yaw_target` or
/// `goal_camera_pose`): the scenario above sets the other one.
const ALTERNATIVES: [&str; 2] = ["scene", "yaw_target"];

/// Alternatives to `mjcf` and `controller_mjcf`, set by their own test.
const ROBOT_KEYS: [&str; 2] = ["robot", "controller_robot"];

/// A process in the stack's place (which a reorientation cannot supervise), set by
/// tests/an_external_controller_is_a_config_key_like_any_other.rs.
const EXTERNAL_KEYS: [&str; 2] = ["controller_exec", "controller_deadline"];

#[test]
fn a_robot_profile_comes_from_the_file() {
    let tmp = common::tempdir();
    let profile = common::repo("tests/robots/minibot.toml");
    let cfg = write(
        tmp.path(),
        "robot.toml",
        &format!(
            "robot = \"{}\"\ncontroller_robot = \"{}\"\nduration = 0.05\nimages = false\n",
            profile.display(),
            profile.display()
        ),
    );
    let out = tmp.path().join("run");
    let o = common::floatsim(&[
        "run",
        "--config",
        cfg.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", common::stderr(&o));
    let got = config_of(&out);
    assert_eq!(got.robot.as_deref(), Some(profile.as_path()));
    assert_eq!(got.controller_robot.as_deref(), Some(profile.as_path()));
}

#[test]
fn the_alternatives_come_from_the_file_too() {
    let wanted = Scenario {
        stack: "VS << (CONT + JOINTS)".into(),
        duration: 0.2,
        yaw_target: 0.7,
        scene: Some(SceneChoice::CabinFeetHeld),
        images: false,
        ..Scenario::default()
    };
    for key in ALTERNATIVES {
        assert_ne!(
            serde_json::to_value(&wanted).unwrap()[key],
            serde_json::to_value(Scenario::default()).unwrap()[key],
            "'{key}' is set to its default"
        );
    }
    let tmp = common::tempdir();
    let cfg = write(tmp.path(), "alt.toml", &wanted.to_toml());
    let out = tmp.path().join("run");
    let o = common::floatsim(&[
        "run",
        "--config",
        cfg.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", common::stderr(&o));
    // config.toml holds the effective values: the defaults that depend on others written out.
    assert_eq!(config_of(&out), wanted.effective());
}

#[test]
fn every_parameter_comes_from_the_file_into_the_runs_config() {
    let wanted = every_parameter_changed();
    // Every key really differs from the default (else the test would prove nothing for it).
    let (a, b) = (
        serde_json::to_value(&wanted).unwrap(),
        serde_json::to_value(Scenario::default()).unwrap(),
    );
    for (key, value) in a.as_object().unwrap() {
        if ALTERNATIVES.contains(&key.as_str())
            || ROBOT_KEYS.contains(&key.as_str())
            || EXTERNAL_KEYS.contains(&key.as_str())
        {
            continue;
        }
        assert_ne!(Some(value), b.get(key), "'{key}' is set to its default");
    }
    let tmp = common::tempdir();
    let cfg = write(tmp.path(), "every.toml", &wanted.to_toml());
    let out = tmp.path().join("run");
    let o = common::floatsim(&[
        "run",
        "--config",
        cfg.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", common::stderr(&o));
    // config.toml holds the effective values: the defaults that depend on others written out.
    assert_eq!(config_of(&out), wanted.effective());
    let s = common::summary(&out);
    assert_eq!(s["stack"], "(VS / 0.5*P) << (CMC + JOINTS)");
    assert_eq!(s["sim_time_s"], 0.2);
    // log_rate 50 Hz over 0.2 s: rows at 0, 0.02, ..., 0.2.
    assert_eq!(common::timeseries(&out).1.len(), 11);
}

#[test]
fn flags_override_the_file() {
    let tmp = common::tempdir();
    let cfg = write(
        tmp.path(),
        "cfg.toml",
        "stack = \"VS << JOINTS\"\nduration = 30.0\nvs_gain = 0.3\nimages = false\n",
    );
    let out = tmp.path().join("run");
    let o = common::floatsim(&[
        "run",
        "--config",
        cfg.to_str().unwrap(),
        "--duration",
        "0.2",
        "--vs-gain",
        "0.25",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", common::stderr(&o));
    let got = config_of(&out);
    assert_eq!(
        got,
        Scenario {
            stack: "VS << JOINTS".into(),
            duration: 0.2,
            vs_gain: 0.25,
            images: false,
            ..Scenario::default()
        }
        .effective()
    );
    assert_eq!(common::summary(&out)["sim_time_s"], 0.2);
}

#[test]
fn the_runs_config_repeats_the_run_byte_for_byte_from_any_directory() {
    let tmp = common::tempdir();
    let first = tmp.path().join("first");
    // A relative --mjcf: config.toml must still find it when run from elsewhere.
    let o = common::floatsim(&[
        "run",
        "--stack",
        "VS << (CMC + JOINTS)",
        "--duration",
        "0.5",
        "--log-rate",
        "100",
        "--no-images",
        "--mjcf",
        "mjcf/space_vehicle.xml",
        "--out",
        first.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", common::stderr(&o));
    let again = tmp.path().join("again");
    let o = common::floatsim_in(
        tmp.path(),
        &[
            "run",
            "--config",
            first.join("config.toml").to_str().unwrap(),
            "--out",
            "again",
        ],
    );
    assert!(o.status.success(), "{}", common::stderr(&o));
    for f in ["config.toml", "timeseries.csv", "summary.json"] {
        let (a, b) = (
            std::fs::read(first.join(f)).unwrap(),
            std::fs::read(again.join(f)).unwrap(),
        );
        assert!(
            a == b,
            "{f} differs when the run is repeated from its config.toml"
        );
    }
    assert_eq!(common::timeseries(&again).1.len(), 51);
}
