//! Issue 24, class 8: an error about a robot names the user's file, its line, and the user's
//! problem, never a line of the scene text floatsim wrote around it. A robot with 1000 hinges
//! (beyond what an MJCF keyframe attribute holds) loads; a robot without a hinge, or with only
//! slide joints, is refused for what it lacks; a body named like the cabin's pattern is refused
//! by its own line; a joint named like the base (floatsim names its free joint so) is fine; and
//! a defect MuJoCo finds is reported at the line of the user's file.

mod common;

use std::path::Path;

/// Writes `NAME.xml` (a base box with a camera, then `inner`, one element a line) and its
/// profile `NAME.toml` into `dir`.
fn robot(dir: &Path, name: &str, inner: &[String]) {
    let mut lines = vec![
        format!("<mujoco model=\"{name}\">"),
        "  <worldbody>".to_string(),
        "    <body name=\"base\">".to_string(),
        "      <geom type=\"box\" size=\"0.1 0.1 0.1\" mass=\"5\"/>".to_string(),
        "      <camera name=\"eye\" pos=\"0.1 0 0\" xyaxes=\"0 -1 0 0 0 1\"/>".to_string(),
    ];
    lines.extend(inner.iter().map(|l| format!("      {l}")));
    lines.extend(["    </body>", "  </worldbody>", "</mujoco>"].map(String::from));
    std::fs::write(dir.join(format!("{name}.xml")), lines.join("\n") + "\n").unwrap();
    std::fs::write(
        dir.join(format!("{name}.toml")),
        format!(
            "model = \"{name}.xml\"\nbase_body = \"base\"\ncamera = \"eye\"\n\n[servo]\nkp = 20.0\nkv = 0.4\n"
        ),
    )
    .unwrap();
}

/// A child body of the base on one line, with a joint of `kind` named `joint`.
fn limb(body: &str, joint: &str, kind: &str) -> String {
    format!(
        "<body name=\"{body}\" pos=\"0 0 0.2\"><joint name=\"{joint}\" type=\"{kind}\" axis=\"0 0 1\"/><geom type=\"sphere\" size=\"0.02\" mass=\"0.1\" contype=\"0\" conaffinity=\"0\"/></body>"
    )
}

/// `floatsim model --robot NAME.toml` in `dir`: exit status, stdout and stderr.
fn model(dir: &Path, name: &str) -> (i32, String, String) {
    let o = common::floatsim_in(dir, &["model", "--robot", &format!("{name}.toml")]);
    (
        common::exit_code(&o),
        common::stdout(&o),
        common::stderr(&o),
    )
}

#[test]
fn a_robot_with_a_thousand_hinges_loads() {
    let tmp = common::tempdir();
    let limbs: Vec<String> = (0..1000)
        .map(|i| limb(&format!("b{i}"), &format!("j{i}"), "hinge"))
        .collect();
    robot(tmp.path(), "many", &limbs);
    let (code, out, err) = model(tmp.path(), "many");
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("nq = 1007, nv = 1006, nu = 1000"), "{out}");
    assert!(
        out.contains("  j999: kp 20 N·m/rad, kv 0.4 N·m·s/rad"),
        "{out}"
    );
}

#[test]
fn a_robot_without_a_hinge_is_refused_for_it() {
    let tmp = common::tempdir();
    robot(tmp.path(), "rigid", &[]);
    let (code, _, err) = model(tmp.path(), "rigid");
    assert_eq!(code, 1);
    assert_eq!(
        err.trim(),
        "floatsim: error: robot 'rigid.xml': the robot has no hinge for the controller to move (floatsim turns a floating robot by moving its hinges; base_body 'base' has only its free joint)"
    );
}

#[test]
fn a_robot_with_only_slide_joints_is_refused_by_joint() {
    let tmp = common::tempdir();
    robot(tmp.path(), "slides", &[limb("carriage", "rail", "slide")]);
    let (code, _, err) = model(tmp.path(), "slides");
    assert_eq!(code, 1);
    assert_eq!(
        err.trim(),
        "floatsim: error: robot 'slides.xml': joint 'rail' of body 'carriage' is a slide joint: floatsim's controller handles hinges only"
    );
}

#[test]
fn a_body_named_like_the_cabins_pattern_is_refused_at_its_line() {
    let tmp = common::tempdir();
    robot(
        tmp.path(),
        "clash",
        &[
            limb("arm", "shoulder", "hinge"),
            limb("pattern", "wrist", "hinge"),
        ],
    );
    let (code, _, err) = model(tmp.path(), "clash");
    assert_eq!(code, 1);
    assert_eq!(
        err.trim(),
        "floatsim: error: robot 'clash.xml': body 'pattern' at line 7 has the name of a body of floatsim's cabin (its names: pattern): rename it"
    );
}

#[test]
fn a_joint_named_like_the_base_is_no_clash() {
    let tmp = common::tempdir();
    robot(tmp.path(), "named", &[limb("arm", "base", "hinge")]);
    let (code, out, err) = model(tmp.path(), "named");
    assert_eq!(code, 0, "{err}");
    assert!(
        out.contains("  base: kp 20 N·m/rad, kv 0.4 N·m·s/rad"),
        "{out}"
    );
}

#[test]
fn a_defect_mujoco_finds_is_reported_at_the_users_line() {
    let tmp = common::tempdir();
    robot(
        tmp.path(),
        "defect",
        &[
            limb("arm", "shoulder", "hinge"),
            "<geom type=\"capsule\" size=\"0.02\" fromto=\"0 0 0\"/>".into(),
        ],
    );
    let (code, _, err) = model(tmp.path(), "defect");
    assert_eq!(code, 1);
    assert_eq!(
        err.trim(),
        "floatsim: error: MuJoCo could not load 'defect.xml': XML Error: attribute 'fromto' does not have enough data\nElement 'geom', line 7"
    );
}
