//! Real robots' files: a URDF humanoid of our own in a ROS-like package, its links STL meshes
//! behind `package://` paths (resolved through the profile's `packages` table or
//! `ROS_PACKAGE_PATH`), a Collada visual (left out with a note), its own `<mujoco>` element
//! (accepted, the keys floatsim overrides noted), a missing mesh (element, line, every path
//! tried), a malformed one (the file named), an MJCF whose Collada mesh only shows (left out)
//! or collides (refused), and a profile without `posture` (the model's qpos0).

mod common;

#[path = "robots/meshbot.rs"]
mod meshbot;

use std::path::Path;
use std::process::Command;

use serde_json::Value;

fn model_json(profile: &Path, env: &[(&str, &Path)]) -> Result<Value, String> {
    let mut c = Command::new(env!("CARGO_BIN_EXE_floatsim"));
    c.args(["model", "--robot", profile.to_str().unwrap(), "--json"]);
    c.env_remove("ROS_PACKAGE_PATH");
    for (k, v) in env {
        c.env(k, v);
    }
    let o = c.output().unwrap();
    let e = common::stderr(&o);
    assert!(!e.contains("panicked"), "{e}");
    if o.status.success() {
        Ok(serde_json::from_slice(&o.stdout).unwrap())
    } else {
        assert_eq!(common::exit_code(&o), 1, "{e}");
        Err(e)
    }
}

fn notes(m: &Value) -> Vec<String> {
    m["notes"]
        .as_array()
        .map(|a| a.iter().map(|n| n.as_str().unwrap().to_string()).collect())
        .unwrap_or_default()
}

#[test]
fn package_paths_resolve_through_the_profile_table_and_ros_package_path() {
    let tmp = common::tempdir();
    let (profile, _, _) = meshbot::write(tmp.path());
    let m = model_json(&profile, &[]).unwrap();
    assert_eq!(m["robot"]["servos"].as_array().unwrap().len(), 12);
    let total: f64 = meshbot_mass();
    assert!(
        (m["total_mass"].as_f64().unwrap() - total).abs() < 1e-6,
        "{} vs {total}",
        m["total_mass"]
    );
    // Every link's STL collides: adjacent links are filtered, the legs and arms pair up.
    let pairs = m["robot"]["self_collision_pairs"].as_array().unwrap();
    assert!(pairs.iter().any(|p| p == "shin_l|shin_r"), "{pairs:?}");
    assert!(m["robot"]["self_distances"]
        .as_str()
        .unwrap()
        .contains("GJK/EPA"));
    let n = notes(&m);
    assert!(
        n.iter().any(|n| n.contains("<visual> of link 'head'")
            && n.contains("left out of the physics and the camera")
            && n.contains("Collada (.dae)")),
        "{n:?}"
    );
    // Without the table, through ROS_PACKAGE_PATH (a workspace's src directory).
    let text = std::fs::read_to_string(&profile).unwrap();
    let bare = tmp.path().join("bare.toml");
    std::fs::write(
        &bare,
        text.replace(
            "[packages]\nmeshbot_description = \"ws/src/meshbot_description\"\n",
            "",
        ),
    )
    .unwrap();
    let ws = tmp.path().join("ws/src");
    let via_env = model_json(&bare, &[("ROS_PACKAGE_PATH", &ws)]).unwrap();
    assert_eq!(via_env["total_mass"], m["total_mass"]);
    // Neither: the package is named, with the element and its line.
    let e = model_json(&bare, &[]).unwrap_err();
    assert!(
        e.contains("<collision> of link 'pelvis' (line 6)")
            && e.contains("package 'meshbot_description' is neither in the profile's packages table nor under ROS_PACKAGE_PATH"),
        "{e}"
    );
}

fn meshbot_mass() -> f64 {
    [
        4.0, 6.0, 1.5, 0.8, 0.5, 0.8, 0.5, 2.0, 1.2, 0.5, 2.0, 1.2, 0.5,
    ]
    .iter()
    .sum()
}

#[test]
fn a_missing_mesh_is_named_with_its_element_line_and_every_path_tried() {
    let tmp = common::tempdir();
    let (profile, _, pkg) = meshbot::write(tmp.path());
    std::fs::remove_file(pkg.join("meshes/shin_l.STL")).unwrap();
    let ws = tmp.path().join("ws/src");
    let e = model_json(&profile, &[("ROS_PACKAGE_PATH", &ws)]).unwrap_err();
    let table = pkg.join("meshes/shin_l.STL");
    let env = ws.join("meshbot_description/meshes/shin_l.STL");
    assert!(
        e.contains("<collision> of link 'shin_l' (line ")
            && e.contains(&format!(
                "no such file (tried '{}', '{}')",
                table.display(),
                env.display()
            )),
        "{e}"
    );
}

#[test]
fn a_malformed_collision_mesh_is_an_error_naming_the_file() {
    let tmp = common::tempdir();
    let (profile, _, pkg) = meshbot::write(tmp.path());
    let foot = pkg.join("meshes/foot_r.STL");
    let bytes = std::fs::read(&foot).unwrap();
    std::fs::write(&foot, &bytes[..bytes.len() - 7]).unwrap();
    let e = model_json(&profile, &[]).unwrap_err();
    assert!(
        e.contains("<collision> of link 'foot_r' (line ")
            && e.contains(&format!("mesh file '{}' is malformed", foot.display()))
            && e.contains("the file has"),
        "{e}"
    );
    // An ASCII STL is named as one (MuJoCo 2.2 reads binary STL only).
    std::fs::write(&foot, "solid foot\nendsolid foot\n").unwrap();
    let e = model_json(&profile, &[]).unwrap_err();
    assert!(e.contains("an ASCII STL"), "{e}");
}

#[test]
fn a_urdf_with_its_own_mujoco_element_is_accepted_and_the_overridden_keys_noted() {
    let tmp = common::tempdir();
    let (profile, urdf, _) = meshbot::write(tmp.path());
    let reference = model_json(&profile, &[]).unwrap();
    // As a user pointing MuJoCo at the meshes would write it: bare file names and a meshdir.
    let text = std::fs::read_to_string(&urdf).unwrap();
    let own = text
        .replace(
            "<robot name=\"meshbot\">",
            "<robot name=\"meshbot\">\n  <mujoco><compiler meshdir=\"../meshes/\" fusestatic=\"true\" discardvisual=\"true\"/><option gravity=\"0 0 -9.81\"/></mujoco>",
        )
        .replace("package://meshbot_description/meshes/", "");
    std::fs::write(&urdf, own).unwrap();
    let m = model_json(&profile, &[]).unwrap();
    assert_eq!(m["total_mass"], reference["total_mass"]);
    assert_eq!(
        m["robot"]["self_collision_pairs"],
        reference["robot"]["self_collision_pairs"]
    );
    assert_eq!(m["gravity"], serde_json::json!([0.0, 0.0, 0.0]));
    let n = notes(&m).join("\n");
    for key in ["fusestatic=\"true\"", "meshdir=\"../meshes/\"", "<option>"] {
        assert!(
            n.contains(&format!(
                "the URDF's <mujoco><{}",
                key.trim_start_matches('<')
            )) || n.contains(&format!("<compiler {key}>")),
            "{key}: {n}"
        );
    }
    assert!(n.contains("(gravity)"), "{n}");
}

#[test]
fn an_mjcf_mesh_that_only_shows_is_left_out_and_one_that_collides_is_refused() {
    let tmp = common::tempdir();
    let minibot = std::fs::read_to_string(common::repo("tests/robots/minibot.xml")).unwrap();
    std::fs::create_dir_all(tmp.path().join("assets")).unwrap();
    std::fs::write(tmp.path().join("assets/visor.dae"), "<COLLADA/>").unwrap();
    std::fs::write(
        tmp.path().join("assets/skull.stl"),
        meshbot::stl(&meshbot::octahedron_triangles([0.05, 0.05, 0.06]), [0.0; 3]),
    )
    .unwrap();
    let with = |geom: &str| {
        minibot
            .replace(
                "<compiler angle=\"degree\" inertiafromgeom=\"true\"/>",
                "<compiler angle=\"degree\" inertiafromgeom=\"true\" meshdir=\"assets\"/>\n  <asset><mesh name=\"visor_mesh\" file=\"visor.dae\"/><mesh file=\"skull.stl\"/></asset>\n  <default><default class=\"visual\"><geom contype=\"0\" conaffinity=\"0\"/></default></default>",
            )
            .replace(
                "<geom name=\"skull\" type=\"sphere\" pos=\"0 0 0.06\" size=\"0.06\"/>",
                &format!("<geom name=\"skull\" type=\"mesh\" mesh=\"skull\" pos=\"0 0 0.06\"/>{geom}"),
            )
    };
    let profile = std::fs::read_to_string(common::repo("tests/robots/minibot.toml")).unwrap();
    let p = tmp.path().join("minibot.toml");
    std::fs::write(&p, &profile).unwrap();
    std::fs::write(
        tmp.path().join("minibot.xml"),
        with("<geom name=\"visor_show\" class=\"visual\" type=\"mesh\" mesh=\"visor_mesh\"/>"),
    )
    .unwrap();
    let m = model_json(&p, &[]).unwrap();
    let n = notes(&m).join("\n");
    assert!(
        n.contains("<mesh name=\"visor_mesh\">")
            && n.contains("left out of the physics and the camera"),
        "{n}"
    );
    assert!(m["robot"]["self_distances"].as_str().is_some());
    std::fs::write(
        tmp.path().join("minibot.xml"),
        with("<geom name=\"visor_hit\" type=\"mesh\" mesh=\"visor_mesh\"/>"),
    )
    .unwrap();
    let e = model_json(&p, &[]).unwrap_err();
    assert!(
        e.contains("<mesh name=\"visor_mesh\">")
            && e.contains("visor.dae' is Collada (.dae), which MuJoCo 2.2 does not read")
            && e.contains("geom 'visor_hit'"),
        "{e}"
    );
    // A missing MJCF mesh: the element, its line, the path tried through meshdir.
    std::fs::write(
        tmp.path().join("minibot.xml"),
        with("<geom name=\"visor_show\" class=\"visual\" type=\"mesh\" mesh=\"visor_mesh\"/>"),
    )
    .unwrap();
    std::fs::remove_file(tmp.path().join("assets/skull.stl")).unwrap();
    let e = model_json(&p, &[]).unwrap_err();
    assert!(
        e.contains("<mesh name=\"skull\"> (line ")
            && e.contains(&format!(
                "no such file (tried '{}')",
                tmp.path().join("assets/skull.stl").display()
            )),
        "{e}"
    );
}

#[test]
fn the_mesh_humanoid_runs_the_sca_stacks_with_cmc_holding_and_no_self_contact() {
    let tmp = common::tempdir();
    let (profile, _, _) = meshbot::write(tmp.path());
    for stack in [
        "VS << (CMC + JOINTS + SCA)",
        "(VS / P) << (CMC + JOINTS + SCA)",
    ] {
        let out = tmp.path().join(stack.len().to_string());
        let o = common::floatsim(&[
            "run",
            "--robot",
            profile.to_str().unwrap(),
            "--stack",
            stack,
            "--duration",
            "6",
            "--no-images",
            "--out",
            out.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{stack}: {}", common::stderr(&o));
        let s: Value =
            serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap())
                .unwrap();
        assert!(s["max_commanded_momentum"].as_f64().unwrap() < 1e-8, "{s}");
        assert_eq!(s["self_collisions"]["ticks"], 0, "{stack}: {s}");
        assert!(
            s["self_collisions"]["distances"]
                .as_str()
                .unwrap()
                .contains("convex hulls"),
            "{s}"
        );
        assert!(s["qp_failures"] == 0, "{stack}: {s}");
        assert!(
            s["final_visual_error_px"].as_f64().unwrap()
                < s["initial_visual_error_px"].as_f64().unwrap(),
            "{s}"
        );
    }
}
