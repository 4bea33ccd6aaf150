//! A URDF's own `<mujoco>` element (MuJoCo's URDF import options): read, with floatsim's own
//! keys overriding it and each overridden key listed in the notes.

use std::path::PathBuf;

use crate::scene::xml::Element;

/// Compiler keys floatsim sets, and why.
const OVERRIDDEN: &[(&str, &str)] = &[
    (
        "fusestatic",
        "floatsim keeps every link a body of its own (fusestatic=\"false\"), the root for the free joint",
    ),
    (
        "meshdir",
        "floatsim finds the meshes itself (this directory is searched for a mesh not found otherwise)",
    ),
    ("assetdir", "floatsim finds the meshes itself"),
    ("texturedir", "floatsim finds the files itself"),
    ("strippath", "floatsim finds the meshes itself"),
];

/// What the URDF's `<mujoco>` says that floatsim keeps.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct UrdfOptions {
    /// `<compiler>` attributes kept (`discardvisual`, `balanceinertia`, `angle`, …).
    pub compiler: Vec<(String, String)>,
    /// Its `meshdir` (or `assetdir`), relative to the URDF: where a mesh not found otherwise
    /// is looked for by its file name, as MuJoCo would.
    pub meshdir: Option<PathBuf>,
}

/// Removes the URDF's `<mujoco>` element from `robot`, noting every key floatsim overrides.
pub fn take(robot: &mut Element, notes: &mut Vec<String>) -> UrdfOptions {
    let mut out = UrdfOptions::default();
    for own in robot.remove_children(|e| e.name == "mujoco") {
        for child in own.elements() {
            if child.name != "compiler" {
                let keys: Vec<&str> = child.attributes.iter().map(|(k, _)| k.as_str()).collect();
                notes.push(format!(
                    "the URDF's <mujoco><{}> (line {}) is overridden: floatsim sets zero gravity, RK4, its step and its servos itself ({})",
                    child.name,
                    child.line,
                    if keys.is_empty() { "no keys".to_string() } else { keys.join(", ") }
                ));
                continue;
            }
            for (key, value) in &child.attributes {
                if key == "meshdir" || (key == "assetdir" && out.meshdir.is_none()) {
                    out.meshdir = Some(PathBuf::from(value));
                }
                match OVERRIDDEN.iter().find(|(k, _)| k == key) {
                    Some((_, why)) => notes.push(format!(
                        "the URDF's <mujoco><compiler {key}=\"{value}\"> (line {}) is overridden: {why}",
                        child.line
                    )),
                    None => out.compiler.push((key.clone(), value.clone())),
                }
            }
        }
    }
    out
}

/// The `<mujoco><compiler …/></mujoco>` floatsim gives MuJoCo's import: the URDF's own keys
/// that floatsim keeps, `fusestatic="false"`, and `balanceinertia="true"` if `balance`.
pub fn element(options: &UrdfOptions, balance: bool) -> Element {
    let mut compiler = Element::new("compiler", &[("fusestatic", "false".into())]);
    for (k, v) in &options.compiler {
        if !(balance && k == "balanceinertia") {
            compiler.attributes.push((k.clone(), v.clone()));
        }
    }
    if balance {
        compiler
            .attributes
            .push(("balanceinertia".into(), "true".into()));
    }
    let mut mujoco = Element::new("mujoco", &[]);
    mujoco
        .children
        .push(crate::scene::xml::Node::Element(compiler));
    mujoco
}
