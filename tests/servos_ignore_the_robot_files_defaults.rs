//! The servos floatsim puts on a profile's robot are position servos of gear 1 whatever the
//! robot file's `<default>` says: a file default of `gear="10" ctrlrange="-1 1"` and a force
//! limit would otherwise make the joints settle at ctrl/gear or at the control range, and the
//! gap would be charged to the controller. An MJCF scene whose own servos are geared is refused.

mod common;

use std::path::{Path, PathBuf};

use serde_json::Value;

/// Minibot with the defaults of issue 21 and a posture at ±1.5 rad, as a profile in `dir`.
fn geared_robot(dir: &Path) -> PathBuf {
    let text = std::fs::read_to_string(common::repo("tests/robots/minibot.xml")).unwrap();
    let text = text.replacen(
        "<default>",
        "<default>\n    <motor gear=\"10\" ctrlrange=\"-1 1\" ctrllimited=\"true\" forcerange=\"-5 5\" forcelimited=\"true\"/>",
        1,
    );
    std::fs::write(dir.join("geared.xml"), text).unwrap();
    let profile = dir.join("geared.toml");
    std::fs::write(
        &profile,
        "model = \"geared.xml\"\nbase_body = \"pelvis\"\ncamera = \"head_cam\"\nfeet = [\"foot_l\", \"foot_r\"]\nreported_joint = \"waist_yaw\"\n\
         posture = { shoulder_l = 1.5, shoulder_r = -1.5, hip_l = -1.5, knee_l = 1.5 }\n\
         [servo]\nkp = 20.0\nkv = 0.4\n",
    )
    .unwrap();
    profile
}

fn last_row(csv_path: &Path) -> (Vec<String>, Vec<String>) {
    let mut r = csv::Reader::from_path(csv_path).unwrap();
    let header: Vec<String> = r.headers().unwrap().iter().map(String::from).collect();
    let last = r.records().last().unwrap().unwrap();
    (header, last.iter().map(String::from).collect())
}

#[test]
fn servos_track_a_posture_at_one_and_a_half_radians_despite_the_files_motor_defaults() {
    let tmp = common::tempdir();
    let profile = geared_robot(tmp.path());
    let out = tmp.path().join("run");
    let o = common::floatsim(&[
        "run",
        "--robot",
        profile.to_str().unwrap(),
        "--stack",
        "P << (CMC + JOINTS)",
        "--duration",
        "2",
        "--self-collision",
        "detect",
        "--no-images",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", common::stderr(&o));
    let (header, row) = last_row(&out.join("timeseries.csv"));
    let value = |name: &str| -> f64 {
        let i = header
            .iter()
            .position(|h| h == name)
            .unwrap_or_else(|| panic!("{name}"));
        row[i].parse().unwrap()
    };
    for (joint, posture) in [
        ("shoulder_l", 1.5),
        ("shoulder_r", -1.5),
        ("hip_l", -1.5),
        ("knee_l", 1.5),
    ] {
        let measured = value(&format!("measured_{joint}_rad"));
        let commanded = value(&format!("commanded_{joint}_rad"));
        // No load in free flight but the other joints' reactions: the servo's steady-state
        // error is a few mrad, while a gear of 10 would leave it at 0.1 rad and the control
        // range at 1 rad.
        assert!(
            (commanded - posture).abs() < 0.05,
            "{joint}: commanded {commanded}, posture {posture}"
        );
        assert!(
            (measured - commanded).abs() < 0.01,
            "{joint}: measured {measured} rad against commanded {commanded} rad"
        );
    }
}

#[test]
fn model_lists_each_servos_gear_control_range_and_force_range() {
    let tmp = common::tempdir();
    let profile = geared_robot(tmp.path());
    let o = common::floatsim(&["model", "--robot", profile.to_str().unwrap(), "--json"]);
    assert!(o.status.success(), "{}", common::stderr(&o));
    let v: Value = serde_json::from_str(&common::stdout(&o)).unwrap();
    let servos = v["robot"]["servos"].as_array().unwrap();
    assert_eq!(servos.len(), 16);
    let range = |deg: [f64; 2]| [deg[0].to_radians(), deg[1].to_radians()];
    for s in servos {
        assert_eq!(s["gear"], 1.0, "{s}");
        assert!(s["forcerange"].is_null(), "{s}");
        assert_eq!(s["kp"], 20.0, "{s}");
    }
    let shoulder = servos.iter().find(|s| s["joint"] == "shoulder_l").unwrap();
    let r = shoulder["ctrlrange"].as_array().unwrap();
    let want = range([-90.0, 90.0]);
    assert!(
        (r[0].as_f64().unwrap() - want[0]).abs() < 1e-6,
        "{shoulder}"
    );
    assert!(
        (r[1].as_f64().unwrap() - want[1]).abs() < 1e-6,
        "{shoulder}"
    );
}

#[test]
fn an_mjcf_scene_whose_servo_is_geared_is_refused_by_actuator_and_field() {
    let tmp = common::tempdir();
    let dir = tmp.path();
    // The built-in scene, with one servo given a gear of 10.
    for f in [
        "space_vehicle.xml",
        "coman.xml",
        "coman_servos.xml",
        "cabin.xml",
        "initial_posture.xml",
    ] {
        let text = std::fs::read_to_string(common::repo(&format!("mjcf/{f}"))).unwrap();
        let text = if f == "coman_servos.xml" {
            text.replacen(
                "<general name=\"RHipYaw\" joint=\"RHipYaw\"",
                "<general name=\"RHipYaw\" joint=\"RHipYaw\" gear=\"10\"",
                1,
            )
        } else {
            text
        };
        std::fs::write(dir.join(f), text).unwrap();
    }
    let o = common::floatsim(&[
        "run",
        "--mjcf",
        dir.join("space_vehicle.xml").to_str().unwrap(),
        "--duration",
        "0.1",
        "--no-images",
        "--out",
        dir.join("run").to_str().unwrap(),
    ]);
    assert_eq!(common::exit_code(&o), 1, "{}", common::stderr(&o));
    let err = common::stderr(&o);
    assert!(
        err.contains("gear of actuator 'RHipYaw' (joint 'RHipYaw')") && err.contains("10"),
        "{err}"
    );
    assert!(
        !dir.join("run").exists(),
        "no run directory for a refused setup"
    );
}
