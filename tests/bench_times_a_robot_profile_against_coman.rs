//! `floatsim bench --robot PROFILE` times a mesh robot's control tick with SCA against COMAN's
//! and prints the ratio; a profile that cannot be read is named in the error.

mod common;

#[allow(dead_code)]
#[path = "robots/meshbot.rs"]
mod meshbot;

use std::process::Command;

fn bench(args: &[&str]) -> std::process::Output {
    let o = Command::new(env!("CARGO_BIN_EXE_floatsim"))
        .arg("bench")
        .args(args)
        .output()
        .unwrap();
    assert!(
        !common::stderr(&o).contains("panicked"),
        "{}",
        common::stderr(&o)
    );
    o
}

#[test]
fn the_mesh_robots_sca_tick_is_timed_against_comans_as_a_ratio() {
    let tmp = common::tempdir();
    let (profile, _, _) = meshbot::write(tmp.path());
    let p = profile.to_str().unwrap();
    let o = bench(&["--robot", p, "--samples", "10"]);
    assert!(o.status.success(), "{}", common::stderr(&o));
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(text.contains("(VS / P) << (CMC + JOINTS + SCA)"), "{text}");
    assert!(text.contains(&format!("{p} (nv 18)")), "{text}");
    let ratio: f64 = text
        .lines()
        .find_map(|l| l.strip_prefix("robot over COMAN: "))
        .unwrap_or_else(|| panic!("no ratio in {text}"))
        .parse()
        .unwrap();
    assert!(ratio.is_finite() && ratio > 0.0, "{ratio}");

    let o = bench(&["--robot", p, "--samples", "10", "--json"]);
    assert!(o.status.success(), "{}", common::stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let (robot, coman) = (
        v["robot"]["median_us"].as_f64().unwrap(),
        v["coman"]["median_us"].as_f64().unwrap(),
    );
    assert!(robot > 0.0 && coman > 0.0, "{v}");
    assert_eq!(
        v["robot_over_coman"].as_f64().unwrap(),
        robot / coman,
        "{v}"
    );
    assert_eq!(v["nv"], 18, "{v}");
}

#[test]
fn a_missing_profile_is_named() {
    let o = bench(&["--robot", "/nonexistent/robot.toml", "--samples", "10"]);
    assert_eq!(common::exit_code(&o), 1);
    let e = common::stderr(&o);
    assert!(e.contains("/nonexistent/robot.toml"), "{e}");
}
