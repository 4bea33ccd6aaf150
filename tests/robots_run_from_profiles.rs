//! Any floating humanoid runs from a profile: the built-in COMAN is unchanged by it; the public
//! COMAN URDF converges through MuJoCo's URDF import; a COMAN MJCF with every name changed and
//! motors for servos gives the built-in figures to 1e-9; a small humanoid of our own (armature,
//! stiffness, damping, a tendon, several geoms per body, a head camera, masses from geoms) runs
//! every stack of reproduce with CMC holding and its CMM equal to MuJoCo's momentum; and what
//! floatsim cannot model is refused by name.

mod common;

use std::path::Path;

use floatsim::mujoco::Data;
use floatsim::robot::centroidal::{subtree_momentum, CentroidalMomentum};
use floatsim::robot::configuration::Configuration;
use floatsim::robot::parts::Robot;
use floatsim::robot::profile::Profile;
use floatsim::scene::compose::compose;
use nalgebra::DVector;
use rand::{Rng, SeedableRng};
use serde_json::Value;

fn summary(dir: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap()
}

fn run(args: &[&str], out: &Path) -> Value {
    let mut all = vec!["run", "--no-images", "--out", out.to_str().unwrap()];
    all.extend_from_slice(args);
    let o = common::floatsim(&all);
    assert!(o.status.success(), "{:?}: {}", args, common::stderr(&o));
    summary(out)
}

/// Every number of two summaries agrees to `tol` (relative to 1 or the value).
fn same_numbers(a: &Value, b: &Value, tol: f64, path: &str) {
    match (a, b) {
        (Value::Number(x), Value::Number(y)) => {
            let (x, y) = (x.as_f64().unwrap(), y.as_f64().unwrap());
            assert!(
                (x - y).abs() <= tol * x.abs().max(1.0),
                "{path}: {x} vs {y}"
            );
        }
        (Value::Object(x), Value::Object(y)) => {
            for (k, v) in x {
                // Names differ on purpose (renamed links); numbers must not.
                if k == "pairs" || k == "events" || k == "stack" {
                    continue;
                }
                same_numbers(v, &y[k], tol, &format!("{path}.{k}"));
            }
        }
        _ => {}
    }
}

#[test]
fn the_builtin_profile_is_todays_coman_byte_for_byte() {
    let tmp = common::tempdir();
    let args = ["--duration", "3", "--stack", "VS << (CMC + JOINTS)"];
    let a = tmp.path().join("a");
    let b = tmp.path().join("b");
    run(&args, &a);
    let mut with = args.to_vec();
    with.extend(["--robot", "coman"]);
    run(&with, &b);
    assert_eq!(
        std::fs::read(a.join("summary.json")).unwrap(),
        std::fs::read(b.join("summary.json")).unwrap()
    );
    assert_eq!(
        std::fs::read(a.join("config.toml")).unwrap(),
        std::fs::read(b.join("config.toml")).unwrap(),
        "--robot coman is what no profile means"
    );
}

/// The profile of the public COMAN URDF: no collision geometry; the camera on DWYTorso.
fn urdf_profile(dir: &Path) -> std::path::PathBuf {
    // The public COMAN URDF beside the checkout (never copied into the project).
    let urdf = [
        common::repo("../shared/reference/coman.urdf"),
        "/work/shared/reference/coman.urdf".into(),
    ]
    .into_iter()
    .find(|p| p.exists())
    .expect("../shared/reference/coman.urdf beside the checkout (the public COMAN URDF)");
    let profile = format!(
        r#"model = "{}"
base_body = "base_link"
reported_joint = "WaistYaw"
feet = ["LFoot", "RFoot"]
[camera]
body = "DWYTorso"
pos = [0.071, 0.0, 0.591]
quat = [0.499999841, 0.500398163, -0.499999841, -0.499601837]
fovy = 45.0
[posture]
RHipSag = -0.9
RHipLat = -0.12
RKneeSag = 0.9
RAnkSag = -0.2
LHipSag = -0.9
LHipLat = 0.12
LKneeSag = 0.9
LAnkSag = -0.2
RShSag = -0.6
RShLat = -0.35
RElbj = -1.4
LShSag = -0.6
LShLat = 0.35
LElbj = -1.4
[servo]
kp = 75.0
kv = 1.5
[servo.joints]
RHipYaw = {{ kp = 30.0, kv = 0.6 }}
LHipYaw = {{ kp = 30.0, kv = 0.6 }}
RShYaw = {{ kp = 30.0, kv = 0.6 }}
LShYaw = {{ kp = 30.0, kv = 0.6 }}
RElbj = {{ kp = 30.0, kv = 0.6 }}
LElbj = {{ kp = 30.0, kv = 0.6 }}
"#,
        urdf.display()
    );
    let p = dir.join("coman_urdf.toml");
    std::fs::write(&p, profile).unwrap();
    p
}

#[test]
fn the_public_coman_urdf_converges_as_the_mjcf_does() {
    let tmp = common::tempdir();
    let profile = urdf_profile(tmp.path());
    let model = common::floatsim(&["model", "--robot", profile.to_str().unwrap(), "--json"]);
    assert!(model.status.success(), "{}", common::stderr(&model));
    let m: Value = serde_json::from_slice(&model.stdout).unwrap();
    assert!((m["total_mass"].as_f64().unwrap() - 32.053860196).abs() < 1e-5);
    assert_eq!(m["robot"]["servos"].as_array().unwrap().len(), 29);
    assert_eq!(
        m["robot"]["self_collision_pairs"].as_array().unwrap().len(),
        0,
        "no collision geometry"
    );
    let s = run(
        &[
            "--robot",
            profile.to_str().unwrap(),
            "--stack",
            "VS << (CMC + JOINTS)",
            "--duration",
            "35",
        ],
        &tmp.path().join("run"),
    );
    assert!(s["final_visual_error_px"].as_f64().unwrap() < 1.0, "{s}");
    assert!(s["max_base_yaw_error_deg"].as_f64().unwrap() < 1.0, "{s}");
    assert!(s["max_commanded_momentum"].as_f64().unwrap() < 1e-8, "{s}");
}

/// COMAN's MJCF with every name prefixed, motors instead of servos, its posture as a keyframe
/// `home`, as one file.
fn renamed_coman(dir: &Path) -> std::path::PathBuf {
    let coman = std::fs::read_to_string(common::repo("mjcf/coman.xml")).unwrap();
    let names: Vec<String> = regex_names(&coman);
    let mut text = coman.clone();
    for n in &names {
        text = text.replace(&format!("\"{n}\""), &format!("\"my_{n}\""));
    }
    let posture = std::fs::read_to_string(common::repo("mjcf/initial_posture.xml")).unwrap();
    let qpos = posture
        .split("qpos=\"")
        .nth(1)
        .unwrap()
        .split('"')
        .next()
        .unwrap();
    let hinges: Vec<&String> = names
        .iter()
        .filter(|n| text.contains(&format!("<joint name=\"my_{n}\"")))
        .collect();
    let motors: String = hinges
        .iter()
        .map(|h| format!("    <motor name=\"motor_{h}\" joint=\"my_{h}\" gear=\"100\"/>\n"))
        .collect();
    let end = text.rfind("</mujoco>").unwrap();
    text.replace_range(
        end..,
        &format!("  <actuator>\n{motors}  </actuator>\n  <keyframe><key name=\"home\" qpos=\"{qpos}\"/></keyframe>\n</mujoco>\n"),
    );
    std::fs::write(dir.join("my_coman.xml"), &text).unwrap();
    // The servos and the pattern as in the built-in scene.
    let servos = std::fs::read_to_string(common::repo("mjcf/coman_servos.xml")).unwrap();
    let mut per_joint = String::new();
    for line in servos.lines().filter(|l| l.contains("<general name=")) {
        let joint = line
            .split("joint=\"")
            .nth(1)
            .unwrap()
            .split('"')
            .next()
            .unwrap();
        let (kp, kv) = if line.contains("servo_heavy") {
            (75.0, 1.5)
        } else if line.contains("servo_mid") {
            (30.0, 0.6)
        } else {
            (4.5, 0.09)
        };
        per_joint.push_str(&format!("my_{joint} = {{ kp = {kp}, kv = {kv} }}\n"));
    }
    let profile = format!(
        r#"model = "my_coman.xml"
base_body = "my_Waist"
camera = "my_xtion"
posture = "home"
feet = ["my_LFoot", "my_RFoot"]
reported_joint = "my_WaistYaw"
[pattern]
pos = [1.849554, 0.783837, 0.670416]
xyaxes = [0.390151, -0.920751, 0.0, 0.0, 0.0, 1.0]
[servo]
kp = 75.0
kv = 1.5
[servo.joints]
{per_joint}"#
    );
    let p = dir.join("my_coman.toml");
    std::fs::write(&p, profile).unwrap();
    p
}

/// The values of every `name="…"` attribute.
fn regex_names(text: &str) -> Vec<String> {
    let mut out: Vec<String> = text
        .split(" name=\"")
        .skip(1)
        .map(|s| s.split('"').next().unwrap().to_string())
        .collect();
    out.sort();
    out.dedup();
    // Longest first, so that no name is replaced inside a longer one.
    out.sort_by_key(|n| std::cmp::Reverse(n.len()));
    out
}

#[test]
fn a_renamed_coman_with_motors_gives_the_builtin_figures() {
    let tmp = common::tempdir();
    let profile = renamed_coman(tmp.path());
    let args = [
        "--stack",
        "(VS / P) << (CMC + JOINTS + SCA)",
        "--duration",
        "4",
    ];
    let builtin = run(&args, &tmp.path().join("builtin"));
    let mut with = args.to_vec();
    with.extend(["--robot", profile.to_str().unwrap()]);
    let renamed = run(&with, &tmp.path().join("renamed"));
    same_numbers(&builtin, &renamed, 1e-9, "summary");
    assert!(builtin["initial_visual_error_px"].as_f64().unwrap() > 400.0);
}

fn minibot() -> std::path::PathBuf {
    common::repo("tests/robots/minibot.toml")
}

#[test]
fn a_small_humanoid_of_our_own_runs_every_stack_with_cmc_holding() {
    let tmp = common::tempdir();
    let out = tmp.path().join("rep");
    let o = common::floatsim(&[
        "reproduce",
        "--robot",
        minibot().to_str().unwrap(),
        "--duration",
        "8",
        "--no-images",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", common::stderr(&o));
    let runs = &summary(&out)["runs"];
    for name in ["S_VS-CMC", "S_VS-P-CMC", "S_VS-CMC-SCA", "S_VS-P-CMC-SCA"] {
        let r = &runs[name];
        assert!(
            r["max_commanded_momentum"].as_f64().unwrap() < 1e-8,
            "{name}: {r}"
        );
        assert!(
            r["max_base_yaw_error_deg"].as_f64().unwrap() < 1.0,
            "{name}: {r}"
        );
        assert!(r["qp_failures"] == 0, "{name}");
        // Armature does not break MuJoCo's body momentum: it is joint-space inertia only.
        assert!(
            r["max_angular_momentum"].as_f64().unwrap() < 1e-6,
            "{name}: {r}"
        );
    }
    let cont = &runs["S_VS-CONT"];
    assert!(cont["feet_drift_mm"].as_f64().unwrap() < 2.0, "{cont}");
    assert!(
        cont["final_visual_error_px"].as_f64().unwrap()
            < cont["initial_visual_error_px"].as_f64().unwrap()
    );
    let s_vs = &runs["S_VS"];
    assert!(
        s_vs["max_base_yaw_error_deg"].as_f64().unwrap() > 10.0,
        "without CMC the base does not do what is commanded"
    );
}

#[test]
fn the_small_humanoids_cmm_equals_mujocos_momentum() {
    let profile = Profile::read(&minibot()).unwrap();
    let scene = compose(&profile, false, 0.001).unwrap();
    let model = std::sync::Arc::new(scene.load().unwrap());
    let robot = Robot::new(model.clone(), &scene.names).unwrap();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(15);
    let mut cmm = CentroidalMomentum::new(robot.base);
    let mut data = Data::new(model.clone());
    for _ in 0..200 {
        let mut q = vec![0.0; model.nq()];
        for v in q.iter_mut().take(3) {
            *v = rng.gen_range(-1.0..1.0);
        }
        let quat: Vec<f64> = (0..4).map(|_| rng.gen_range(-1.0..1.0)).collect();
        let n = quat.iter().map(|x| x * x).sum::<f64>().sqrt();
        for i in 0..4 {
            q[3 + i] = quat[i] / n;
        }
        for h in &robot.hinges {
            q[h.qpos] = rng.gen_range(h.range.0..=h.range.1);
        }
        let qdot = DVector::from_fn(model.nv(), |_, _| rng.gen_range(-2.0..2.0));
        let cfg = Configuration::new(model.clone(), &q).unwrap();
        let h = cmm.compute(&cfg).momentum(&qdot);
        data.qpos_mut().copy_from_slice(&q);
        data.qvel_mut().copy_from_slice(qdot.as_slice());
        data.forward();
        data.subtree_vel();
        let truth = subtree_momentum(&data, robot.base);
        let scale = truth.iter().map(|v| v * v).sum::<f64>().sqrt();
        for i in 0..6 {
            assert!(
                (h[i] - truth[i]).abs() <= 1e-9 * scale,
                "row {i}: {} vs {}",
                h[i],
                truth[i]
            );
        }
    }
}

#[test]
fn model_prints_what_the_profile_resolved_to() {
    let o = common::floatsim(&["model", "--robot", minibot().to_str().unwrap(), "--json"]);
    assert!(o.status.success(), "{}", common::stderr(&o));
    let m: Value = serde_json::from_slice(&o.stdout).unwrap();
    let r = &m["robot"];
    assert_eq!(r["names"]["base"], "pelvis");
    assert_eq!(r["names"]["camera"], "head_cam");
    assert_eq!(r["names"]["feet"], serde_json::json!(["foot_l", "foot_r"]));
    let servos = r["servos"].as_array().unwrap();
    assert_eq!(servos.len(), 16);
    let neck = servos.iter().find(|s| s["joint"] == "neck_pitch").unwrap();
    assert_eq!(
        (neck["kp"].as_f64(), neck["kv"].as_f64()),
        (Some(5.0), Some(0.1))
    );
    assert!(!r["self_collision_pairs"].as_array().unwrap().is_empty());
    let cam = m["cameras"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["name"] == "head_cam")
        .unwrap();
    let f = cam["intrinsics"]["f"].as_f64().unwrap();
    assert!(
        (f - 240.0 / 25f64.to_radians().tan()).abs() < 1e-9,
        "fovy 50: f = {f}"
    );
    assert_eq!(
        m["gravity"],
        serde_json::json!([0.0, 0.0, 0.0]),
        "zero gravity whatever the file says"
    );
}

#[test]
fn what_floatsim_cannot_model_is_refused_by_name() {
    let base = std::fs::read_to_string(common::repo("tests/robots/minibot.xml")).unwrap();
    let profile = std::fs::read_to_string(minibot()).unwrap();
    let cases: &[(&str, &str, &str, &str)] = &[
        (
            "a ball joint",
            "<joint name=\"neck_pitch\" axis=\"0 1 0\" range=\"-20 20\" stiffness=\"0.5\"/>",
            "<joint name=\"neck_ball\" type=\"ball\"/>",
            "joint 'neck_ball' of body 'head' is a ball joint",
        ),
        (
            "a slide joint",
            "<joint name=\"neck_pitch\" axis=\"0 1 0\" range=\"-20 20\" stiffness=\"0.5\"/>",
            "<joint name=\"neck_slide\" type=\"slide\" axis=\"0 0 1\" range=\"0 0.1\"/>",
            "joint 'neck_slide' of body 'head' is a slide joint",
        ),
        (
            // MuJoCo allows free joints on top-level bodies only: a second floating body.
            "a second free joint",
            "<body name=\"pelvis\" pos=\"0 0 0\">",
            "<body name=\"debris\" pos=\"1 0 0\"><freejoint name=\"loose\"/><geom size=\"0.1\"/></body><body name=\"pelvis\" pos=\"0 0 0\">",
            "body 'debris' at line",
        ),
        (
            "an equality constraint",
            "<tendon>",
            "<equality><joint name=\"couple\" joint1=\"hip_l\" joint2=\"hip_r\"/></equality><tendon>",
            "equality constraint <joint name=\"couple\"> at line",
        ),
        (
            "a second body at the world level",
            "<body name=\"pelvis\" pos=\"0 0 0\">",
            "<body name=\"box\" pos=\"1 0 0\"><geom size=\"0.1\"/></body><body name=\"pelvis\" pos=\"0 0 0\">",
            "body 'box' at line",
        ),
        (
            "an include",
            "<tendon>",
            "<include file=\"other.xml\"/><tendon>",
            "<include> at line",
        ),
    ];
    let tmp = common::tempdir();
    std::fs::write(tmp.path().join("other.xml"), "<mujoco/>").unwrap();
    for (what, from, to, expected) in cases {
        assert!(
            base.contains(from),
            "{what}: the case edits something that exists"
        );
        std::fs::write(tmp.path().join("minibot.xml"), base.replace(from, to)).unwrap();
        let p = tmp.path().join("minibot.toml");
        // The file's keyframe no longer fits its joints: the posture as a table instead.
        std::fs::write(
            &p,
            profile.replace(
                "posture = \"home\"",
                "posture = { knee_l = 0.9, knee_r = 0.9 }",
            ),
        )
        .unwrap();
        let o = common::floatsim(&["model", "--robot", p.to_str().unwrap()]);
        assert_eq!(common::exit_code(&o), 1, "{what}");
        let e = common::stderr(&o);
        assert!(e.contains(expected), "{what}: {e}");
        assert!(!e.contains("panicked"), "{what}: {e}");
    }
    // Profile keys that do not fit the model.
    std::fs::write(tmp.path().join("minibot.xml"), &base).unwrap();
    let profile_cases: &[(&str, &str, &str)] = &[
        (
            "camera = \"head_cam\"",
            "camera = \"eye\"",
            "camera 'eye' is not in the model (cameras: head_cam)",
        ),
        (
            "base_body = \"pelvis\"",
            "base_body = \"hips\"",
            "base_body 'hips' is not a body at the world level",
        ),
        (
            "posture = \"home\"",
            "posture = \"away\"",
            "[posture] keyframe 'away' is not in the model (keyframes: home)",
        ),
        (
            "reported_joint = \"waist_yaw\"",
            "reported_joint = \"spine\"",
            "reported_joint 'spine' is not a hinge",
        ),
        (
            "model = \"minibot.xml\"",
            "model = \"minibot.xml\"\njoints = [\"hip_l\"]",
            "floatsim controls every hinge",
        ),
        ("kp = 20.0", "kp = -1.0", "[servo] of all joints: kp = -1"),
        (
            "feet = [\"foot_l\", \"foot_r\"]",
            "feet = [\"paw\"]",
            "foot 'paw' is not a body of the model",
        ),
    ];
    for (from, to, expected) in profile_cases {
        assert!(profile.contains(from), "{from}");
        let p = tmp.path().join("bad.toml");
        std::fs::write(&p, profile.replace(from, to)).unwrap();
        let o = common::floatsim(&["model", "--robot", p.to_str().unwrap()]);
        assert_eq!(common::exit_code(&o), 1, "{to}");
        let e = common::stderr(&o);
        assert!(e.contains(expected), "{to}: {e}");
    }
    // CONT needs feet.
    let p = tmp.path().join("nofeet.toml");
    std::fs::write(&p, profile.replace("feet = [\"foot_l\", \"foot_r\"]", "")).unwrap();
    let out = tmp.path().join("cont");
    let o = common::floatsim(&[
        "run",
        "--robot",
        p.to_str().unwrap(),
        "--stack",
        "VS << (CONT + JOINTS)",
        "--duration",
        "0.1",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(common::exit_code(&o), 1);
    assert!(
        common::stderr(&o).contains("CONT holds the feet, and the profile names none"),
        "{}",
        common::stderr(&o)
    );
    assert!(!out.exists(), "a failed setup leaves no directory");
}
