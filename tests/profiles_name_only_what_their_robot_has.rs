//! A robot profile names only what its robot has, with values that mean something there: a
//! `[servo.joints]` entry for a joint that is not a hinge (its gains would drive nothing), a
//! posture angle outside its joint's range (from a table or from the keyframe it names), the
//! base among the feet, a foot twice, a foot that is not a body of the robot, a camera mounted
//! on a body that does not exist, and servo gains that are zero or NaN are each refused, exit 1,
//! with the file, the table, the key and the value named.

mod common;

const HINGES: &str = "waist_yaw, neck_pitch, shoulder_l, shoulder_roll_l, elbow_l, shoulder_r, shoulder_roll_r, elbow_r, hip_l, hip_roll_l, knee_l, ankle_l, hip_r, hip_roll_r, knee_r, ankle_r";

/// `floatsim model --robot` of minibot's profile and file with `edits` (from, to) applied to
/// the profile and `xml_edits` to the robot's file: exit 1 and exactly `message` on stderr,
/// `{profile}` and `{robot}` standing for the two paths.
fn refused(edits: &[(&str, &str)], xml_edits: &[(&str, &str)], message: &str) {
    let tmp = common::tempdir();
    let mut profile = std::fs::read_to_string(common::repo("tests/robots/minibot.toml")).unwrap();
    let mut xml = std::fs::read_to_string(common::repo("tests/robots/minibot.xml")).unwrap();
    for (from, to) in edits {
        assert!(profile.contains(from), "{from}");
        profile = profile.replacen(from, to, 1);
    }
    for (from, to) in xml_edits {
        assert!(xml.contains(from), "{from}");
        xml = xml.replacen(from, to, 1);
    }
    let p = tmp.path().join("minibot.toml");
    let robot = tmp.path().join("minibot.xml");
    std::fs::write(&p, profile).unwrap();
    std::fs::write(&robot, xml).unwrap();
    let o = common::floatsim(&["model", "--robot", p.to_str().unwrap()]);
    let expected = message
        .replace("{profile}", &p.display().to_string())
        .replace("{robot}", &robot.display().to_string());
    assert_eq!(
        common::stderr(&o),
        format!("floatsim: error: {expected}\n"),
        "{edits:?} {xml_edits:?}"
    );
    assert_eq!(common::exit_code(&o), 1);
    assert_eq!(common::stdout(&o), "");
}

#[test]
fn servo_gains_for_a_joint_that_is_not_a_hinge_are_refused() {
    refused(
        &[("[servo.joints]\n", "[servo.joints]\nwrist_l = { kp = 5.0, kv = 0.1 }\n")],
        &[],
        &format!("robot profile '{{profile}}': [servo.joints] wrist_l: not a hinge of the model, so its gains would drive nothing (hinges: {HINGES})"),
    );
}

#[test]
fn a_posture_outside_a_joints_range_is_refused_from_a_table_or_a_keyframe() {
    refused(
        &[("posture = \"home\"", "posture = { knee_l = -0.5, hip_l = 0.1 }")],
        &[],
        "robot profile '{profile}': [posture] knee_l = -0.5: outside the joint's range [0, 2.0943951023931953] rad, so the run would start where the robot cannot be",
    );
    // The keyframe bends the left knee by 0.9 rad; the file's range stops it at 30°.
    refused(
        &[],
        &[("<joint name=\"knee_l\" axis=\"0 1 0\" range=\"0 120\"/>", "<joint name=\"knee_l\" axis=\"0 1 0\" range=\"0 30\"/>")],
        "robot profile '{profile}': [posture] keyframe 'home': knee_l = 0.9: outside the joint's range [0, 0.5235987755982988] rad, so the run would start where the robot cannot be",
    );
}

#[test]
fn feet_are_distinct_bodies_of_the_robot_other_than_the_base() {
    refused(
        &[("feet = [\"foot_l\", \"foot_r\"]", "feet = [\"pelvis\", \"foot_r\"]")],
        &[],
        "robot profile '{profile}': feet: 'pelvis' is base_body: CONT would weld the floating base to the cabin; list the bodies of the feet",
    );
    refused(
        &[(
            "feet = [\"foot_l\", \"foot_r\"]",
            "feet = [\"foot_l\", \"foot_l\"]",
        )],
        &[],
        "robot profile '{profile}': feet: 'foot_l' is listed twice: each foot is a body of its own",
    );
    refused(
        &[("feet = [\"foot_l\", \"foot_r\"]", "feet = [\"foot_l\", \"world\"]")],
        &[],
        "robot profile '{profile}': feet: 'world' is not a body of the robot (under base_body 'pelvis')",
    );
    refused(
        &[(
            "feet = [\"foot_l\", \"foot_r\"]",
            "feet = [\"foot_l\", \"toe_r\"]",
        )],
        &[],
        "robot '{robot}': foot 'toe_r' is not a body of the model",
    );
}

#[test]
fn a_camera_mounted_on_a_body_that_does_not_exist_is_refused() {
    refused(
        &[(
            "camera = \"head_cam\"",
            "camera = { body = \"helmet\", pos = [0.1, 0.0, 0.0] }",
        )],
        &[],
        "robot '{robot}': [camera] body 'helmet' is not a body of the model",
    );
}

#[test]
fn servo_gains_of_zero_or_nan_are_refused() {
    refused(
        &[("kp = 20.0", "kp = 0.0")],
        &[],
        "robot profile '{profile}': [servo] of all joints: kp = 0 and kv = 0.4 must be 0 < kp ≤ 1e6 [N·m/rad] and 0 ≤ kv ≤ 1e5 [N·m·s/rad]",
    );
    refused(
        &[("neck_pitch = { kp = 5.0, kv = 0.1 }", "neck_pitch = { kp = 5.0, kv = nan }")],
        &[],
        "robot profile '{profile}': [servo] of neck_pitch: kp = 5 and kv = NaN must be 0 < kp ≤ 1e6 [N·m/rad] and 0 ≤ kv ≤ 1e5 [N·m·s/rad]",
    );
}
