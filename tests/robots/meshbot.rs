//! A small humanoid of our own writing in a ROS-like package layout
//! (`ws/src/meshbot_description/{package.xml, urdf/, meshes/}`): every link's collision shape a
//! binary STL behind a `package://` path, one Collada visual, and a profile without `posture`.

use std::path::{Path, PathBuf};

/// A binary STL of convex `triangles` [m], each turned to face away from `inside`.
pub fn stl(triangles: &[[[f64; 3]; 3]], inside: [f64; 3]) -> Vec<u8> {
    let mut out = vec![0u8; 80];
    out.extend((triangles.len() as u32).to_le_bytes());
    for t in triangles {
        let sub = |a: [f64; 3], b: [f64; 3]| [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
        let (u, w, c) = (sub(t[1], t[0]), sub(t[2], t[0]), sub(t[0], inside));
        let n = [
            u[1] * w[2] - u[2] * w[1],
            u[2] * w[0] - u[0] * w[2],
            u[0] * w[1] - u[1] * w[0],
        ];
        let outward = n[0] * c[0] + n[1] * c[1] + n[2] * c[2] > 0.0;
        let order = if outward { [0, 1, 2] } else { [0, 2, 1] };
        out.extend([0u8; 12]);
        for k in order {
            for x in t[k] {
                out.extend((x as f32).to_le_bytes());
            }
        }
        out.extend([0u8; 2]);
    }
    out
}

/// The 12 triangles of the box `half` [m] centred at `centre`.
pub fn box_triangles(half: [f64; 3], centre: [f64; 3]) -> Vec<[[f64; 3]; 3]> {
    let corner = |k: usize| {
        std::array::from_fn(|i| centre[i] + if k & (1 << i) != 0 { half[i] } else { -half[i] })
    };
    let faces = [
        [0, 1, 3, 2],
        [4, 5, 7, 6],
        [0, 1, 5, 4],
        [2, 3, 7, 6],
        [0, 2, 6, 4],
        [1, 3, 7, 5],
    ];
    faces
        .iter()
        .flat_map(|f| {
            [
                [corner(f[0]), corner(f[1]), corner(f[2])],
                [corner(f[0]), corner(f[2]), corner(f[3])],
            ]
        })
        .collect()
}

/// The 8 triangles of the octahedron with semi-axes `half` [m] about the origin.
pub fn octahedron_triangles(half: [f64; 3]) -> Vec<[[f64; 3]; 3]> {
    let mut out = Vec::new();
    for sx in [-1.0, 1.0] {
        for sy in [-1.0, 1.0] {
            for sz in [-1.0, 1.0] {
                out.push([
                    [sx * half[0], 0.0, 0.0],
                    [0.0, sy * half[1], 0.0],
                    [0.0, 0.0, sz * half[2]],
                ]);
            }
        }
    }
    out
}

/// The links: name, parent, joint (name, axis, origin in the parent, range), collision box
/// half-extents and centre in the link [m], mass [kg].
#[allow(clippy::type_complexity)]
const LINKS: &[(
    &str,
    &str,
    &str,
    [f64; 3],
    [f64; 3],
    [f64; 2],
    [f64; 3],
    [f64; 3],
    f64,
)] = &[
    (
        "pelvis",
        "",
        "",
        [0.0; 3],
        [0.0; 3],
        [0.0; 2],
        [0.1, 0.12, 0.05],
        [0.0; 3],
        4.0,
    ),
    (
        "torso",
        "pelvis",
        "waist_yaw",
        [0.0, 0.0, 1.0],
        [0.0, 0.0, 0.07],
        [-0.7, 0.7],
        [0.09, 0.13, 0.16],
        [0.0, 0.0, 0.17],
        6.0,
    ),
    (
        "head",
        "torso",
        "neck_pitch",
        [0.0, 1.0, 0.0],
        [0.0, 0.0, 0.35],
        [-0.3, 0.3],
        [0.07, 0.07, 0.08],
        [0.0, 0.0, 0.09],
        1.5,
    ),
    (
        "uarm_l",
        "torso",
        "shoulder_l",
        [0.0, 1.0, 0.0],
        [0.0, 0.19, 0.28],
        [-2.0, 1.0],
        [0.035, 0.035, 0.11],
        [0.0, 0.0, -0.12],
        0.8,
    ),
    (
        "larm_l",
        "uarm_l",
        "elbow_l",
        [0.0, 1.0, 0.0],
        [0.0, 0.0, -0.25],
        [-2.0, 0.0],
        [0.03, 0.03, 0.1],
        [0.0, 0.0, -0.11],
        0.5,
    ),
    (
        "uarm_r",
        "torso",
        "shoulder_r",
        [0.0, 1.0, 0.0],
        [0.0, -0.19, 0.28],
        [-2.0, 1.0],
        [0.035, 0.035, 0.11],
        [0.0, 0.0, -0.12],
        0.8,
    ),
    (
        "larm_r",
        "uarm_r",
        "elbow_r",
        [0.0, 1.0, 0.0],
        [0.0, 0.0, -0.25],
        [-2.0, 0.0],
        [0.03, 0.03, 0.1],
        [0.0, 0.0, -0.11],
        0.5,
    ),
    (
        "thigh_l",
        "pelvis",
        "hip_l",
        [0.0, 1.0, 0.0],
        [0.0, 0.07, -0.07],
        [-1.5, 0.5],
        [0.045, 0.045, 0.15],
        [0.0, 0.0, -0.17],
        2.0,
    ),
    (
        "shin_l",
        "thigh_l",
        "knee_l",
        [0.0, 1.0, 0.0],
        [0.0, 0.0, -0.35],
        [0.0, 2.0],
        [0.04, 0.04, 0.14],
        [0.0, 0.0, -0.16],
        1.2,
    ),
    (
        "foot_l",
        "shin_l",
        "ankle_l",
        [0.0, 1.0, 0.0],
        [0.0, 0.0, -0.34],
        [-0.6, 0.6],
        [0.08, 0.04, 0.02],
        [0.03, 0.0, -0.03],
        0.5,
    ),
    (
        "thigh_r",
        "pelvis",
        "hip_r",
        [0.0, 1.0, 0.0],
        [0.0, -0.07, -0.07],
        [-1.5, 0.5],
        [0.045, 0.045, 0.15],
        [0.0, 0.0, -0.17],
        2.0,
    ),
    (
        "shin_r",
        "thigh_r",
        "knee_r",
        [0.0, 1.0, 0.0],
        [0.0, 0.0, -0.35],
        [0.0, 2.0],
        [0.04, 0.04, 0.14],
        [0.0, 0.0, -0.16],
        1.2,
    ),
    (
        "foot_r",
        "shin_r",
        "ankle_r",
        [0.0, 1.0, 0.0],
        [0.0, 0.0, -0.34],
        [-0.6, 0.6],
        [0.08, 0.04, 0.02],
        [0.03, 0.0, -0.03],
        0.5,
    ),
];

/// Writes the package under `ws/src/meshbot_description` of `root` and a profile beside it;
/// returns (profile, URDF, package directory).
pub fn write(root: &Path) -> (PathBuf, PathBuf, PathBuf) {
    let pkg = root.join("ws/src/meshbot_description");
    std::fs::create_dir_all(pkg.join("meshes")).unwrap();
    std::fs::create_dir_all(pkg.join("urdf")).unwrap();
    std::fs::write(
        pkg.join("package.xml"),
        "<package format=\"2\"><name>meshbot_description</name><version>0.0.1</version><description>test robot</description><maintainer email=\"x@example.org\">x</maintainer><license>BSD</license></package>\n",
    )
    .unwrap();
    let mut urdf = String::from("<?xml version=\"1.0\"?>\n<robot name=\"meshbot\">\n");
    for (name, parent, joint, axis, origin, range, half, centre, mass) in LINKS {
        std::fs::write(
            pkg.join(format!("meshes/{name}.STL")),
            stl(&box_triangles(*half, *centre), *centre),
        )
        .unwrap();
        let (a, b, c) = (2.0 * half[0], 2.0 * half[1], 2.0 * half[2]);
        let i = |p: f64, q: f64| mass * (p * p + q * q) / 12.0;
        let visual = if *name == "head" {
            // A Collada visual, as some public humanoids ship: MuJoCo 2.2 cannot read it.
            "<visual><geometry><mesh filename=\"package://meshbot_description/meshes/head.dae\"/></geometry></visual>".to_string()
        } else {
            format!("<visual><geometry><mesh filename=\"package://meshbot_description/meshes/{name}.STL\"/></geometry></visual>")
        };
        urdf.push_str(&format!(
            "  <link name=\"{name}\">\n    <inertial><origin xyz=\"{} {} {}\"/><mass value=\"{mass}\"/><inertia ixx=\"{}\" iyy=\"{}\" izz=\"{}\" ixy=\"0\" ixz=\"0\" iyz=\"0\"/></inertial>\n    {visual}\n    <collision><geometry><mesh filename=\"package://meshbot_description/meshes/{name}.STL\"/></geometry></collision>\n  </link>\n",
            centre[0], centre[1], centre[2], i(b, c), i(a, c), i(a, b)
        ));
        if !parent.is_empty() {
            urdf.push_str(&format!(
                "  <joint name=\"{joint}\" type=\"revolute\"><parent link=\"{parent}\"/><child link=\"{name}\"/><origin xyz=\"{} {} {}\"/><axis xyz=\"{} {} {}\"/><limit lower=\"{}\" upper=\"{}\" effort=\"50\" velocity=\"5\"/></joint>\n",
                origin[0], origin[1], origin[2], axis[0], axis[1], axis[2], range[0], range[1]
            ));
        }
    }
    urdf.push_str("</robot>\n");
    std::fs::write(
        pkg.join("meshes/head.dae"),
        "<?xml version=\"1.0\"?><COLLADA xmlns=\"http://www.collada.org/2005/11/COLLADASchema\" version=\"1.4.1\"/>\n",
    )
    .unwrap();
    let urdf_path = pkg.join("urdf/meshbot.urdf");
    std::fs::write(&urdf_path, urdf).unwrap();
    // No posture: the rest configuration (qpos0), the arms and legs straight.
    let profile = format!(
        r#"model = "{}"
base_body = "pelvis"
feet = ["foot_l", "foot_r"]
reported_joint = "waist_yaw"

[packages]
meshbot_description = "ws/src/meshbot_description"

[camera]
body = "head"
pos = [0.08, 0.0, 0.09]
quat = [0.5, 0.5, -0.5, -0.5]
fovy = 50.0

[servo]
kp = 30.0
kv = 0.6
"#,
        urdf_path.strip_prefix(root).unwrap().display()
    );
    let profile_path = root.join("meshbot.toml");
    std::fs::write(&profile_path, profile).unwrap();
    (profile_path, urdf_path, pkg)
}
