//! Smaller wrong answers, each right now: a continuous hinge has no position limit (no ±π
//! JOINTS bound, no excess reported), and a profile whose posture keyframe sits beside meshes in
//! a relative `meshdir` loads from any working directory.

mod common;

use std::path::Path;

fn minibot_variant(
    dir: &Path,
    edit: impl Fn(String) -> String,
    profile_extra: &str,
) -> std::path::PathBuf {
    let text = std::fs::read_to_string(common::repo("tests/robots/minibot.xml")).unwrap();
    std::fs::write(dir.join("bot.xml"), edit(text)).unwrap();
    let profile = dir.join("bot.toml");
    std::fs::write(
        &profile,
        format!("model = \"bot.xml\"\nbase_body = \"pelvis\"\ncamera = \"head_cam\"\nfeet = [\"foot_l\", \"foot_r\"]\nreported_joint = \"waist_yaw\"\n{profile_extra}[servo]\nkp = 20.0\nkv = 0.4\n"),
    )
    .unwrap();
    profile
}

#[test]
fn a_continuous_hinge_is_held_beyond_half_a_turn_with_no_limit_excess() {
    let tmp = common::tempdir();
    let profile = minibot_variant(
        tmp.path(),
        |t| {
            t.replacen(
                "<joint name=\"shoulder_l\" axis=\"0 1 0\" range=\"-90 90\" armature=\"0.001\"/>",
                "<joint name=\"shoulder_l\" axis=\"0 1 0\" limited=\"false\" armature=\"0.001\"/>",
                1,
            )
        },
        "posture = { shoulder_l = 4.0 }\n",
    );
    let out = tmp.path().join("run");
    let o = common::floatsim(&[
        "run",
        "--robot",
        profile.to_str().unwrap(),
        "--stack",
        "P << (CMC + JOINTS)",
        "--duration",
        "1",
        "--self-collision",
        "detect",
        "--no-images",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", common::stderr(&o));
    let s = common::summary(&out);
    assert_eq!(
        s["max_joint_limit_excess_rad"], 0.0,
        "{}",
        s["max_joint_limit_excess_rad"]
    );
    let mut csv = csv::Reader::from_path(out.join("timeseries.csv")).unwrap();
    let header = csv.headers().unwrap().clone();
    let col = header
        .iter()
        .position(|h| h == "commanded_shoulder_l_rad")
        .unwrap();
    let last = csv.records().last().unwrap().unwrap();
    let q: f64 = last[col].parse().unwrap();
    // ±π bounds would have driven it back to π (0.86 rad of "excess").
    assert!((q - 4.0).abs() < 1e-3, "{q}");
    let m = common::floatsim(&["model", "--robot", profile.to_str().unwrap(), "--json"]);
    let v: serde_json::Value = serde_json::from_str(&common::stdout(&m)).unwrap();
    let servo = v["robot"]["servos"]
        .as_array()
        .unwrap()
        .iter()
        .find(|s| s["joint"] == "shoulder_l")
        .unwrap()
        .clone();
    assert!(
        servo["ctrlrange"].is_null(),
        "an unlimited hinge gets an unlimited servo: {servo}"
    );
}

/// A binary STL tetrahedron of side `s` [m].
fn tetrahedron_stl(s: f32) -> Vec<u8> {
    let v = [[0.0, 0.0, 0.0], [s, 0.0, 0.0], [0.0, s, 0.0], [0.0, 0.0, s]];
    let faces = [[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]];
    let mut out = vec![0u8; 80];
    out.extend_from_slice(&(faces.len() as u32).to_le_bytes());
    for f in faces {
        out.extend_from_slice(&[0u8; 12]);
        for i in f {
            for c in v[i] {
                out.extend_from_slice(&(c as f32).to_le_bytes());
            }
        }
        out.extend_from_slice(&[0u8; 2]);
    }
    out
}

#[test]
fn a_keyframe_posture_beside_relative_meshes_loads_from_any_directory() {
    let tmp = common::tempdir();
    let robot = tmp.path().join("robot");
    std::fs::create_dir_all(robot.join("meshes")).unwrap();
    std::fs::write(robot.join("meshes/visor.stl"), tetrahedron_stl(0.03)).unwrap();
    let profile = minibot_variant(
        &robot,
        |t| {
            t
            .replacen("<compiler angle=\"degree\" inertiafromgeom=\"true\"/>", "<compiler angle=\"degree\" inertiafromgeom=\"true\" meshdir=\"meshes\"/>\n  <asset><mesh name=\"visor\" file=\"visor.stl\"/></asset>", 1)
            .replacen("<geom name=\"visor\" type=\"box\" pos=\"0.05 0 0.06\" size=\"0.01 0.04 0.015\" contype=\"0\" conaffinity=\"0\"/>", "<geom name=\"visor\" type=\"mesh\" mesh=\"visor\" pos=\"0.05 0 0.06\" contype=\"0\" conaffinity=\"0\" mass=\"0.01\"/>", 1)
        },
        "posture = \"home\"\n",
    );
    // From another working directory, so that nothing resolves against it by chance.
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_floatsim"))
        .args(["model", "--robot", profile.to_str().unwrap(), "--json"])
        .current_dir(tmp.path())
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", common::stderr(&o));
    let v: serde_json::Value = serde_json::from_str(&common::stdout(&o)).unwrap();
    assert_eq!(v["robot"]["names"]["base"], "pelvis");
}
