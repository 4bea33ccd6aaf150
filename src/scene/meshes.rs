//! A robot's mesh files found and checked before MuJoCo reads them: every reference resolved
//! (`package://`, `file://`, relative to the file or its `meshdir`), checked against the input
//! budget and for a format MuJoCo reads; a visual-only mesh MuJoCo cannot read is left out of the
//! physics and the camera with a note, a collision mesh that cannot be read is an error naming
//! it, and a missing one names the element, its line and every path tried.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use crate::input::mesh_file::{self, MeshFileError};
use crate::input::mesh_uri::{resolve, PackageDirs};
use crate::scene::xml::Element;

/// A mesh that stops the robot from being built: what, where, why.
#[derive(Debug, Clone, PartialEq)]
pub struct MeshProblem {
    /// The element and its line, e.g. `<collision> of link 'pelvis' (line 12)`.
    pub element: String,
    /// Why.
    pub message: String,
}

impl std::fmt::Display for MeshProblem {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}: {}", self.element, self.message)
    }
}

/// The URDF's meshes, resolved: the file names MuJoCo's import sees (it keeps only a file's
/// name, so each distinct file gets a distinct one) and where they are on disk.
#[derive(Debug, Default, Clone, PartialEq)]
pub struct UrdfMeshes {
    /// Name in the import's VFS → the file on disk.
    pub files: BTreeMap<String, PathBuf>,
}

/// Resolves every `<mesh filename>` of the URDF tree `robot` against `dir` (the URDF's own
/// directory), renaming each to its VFS name; a `<visual>` whose mesh is missing or cannot be
/// read is removed, with a note. A mesh not found otherwise is looked for by its file name in
/// `meshdir` (the URDF's own `<mujoco><compiler meshdir>`, relative to `dir`), as MuJoCo would.
pub fn prepare_urdf(
    robot: &mut Element,
    dir: &Path,
    meshdir: Option<&Path>,
    packages: &PackageDirs,
    notes: &mut Vec<String>,
) -> Result<UrdfMeshes, MeshProblem> {
    let mut out = UrdfMeshes::default();
    // (file, scale) → VFS name: the import shares a mesh between every use of one name.
    let mut names: BTreeMap<(PathBuf, String), String> = BTreeMap::new();
    for link in robot.elements_mut().filter(|e| e.name == "link") {
        let link_name = link.attr("name").unwrap_or("").to_string();
        let mut dropped = Vec::new();
        for (index, part) in link
            .elements_mut()
            .filter(|e| e.name == "visual" || e.name == "collision")
            .enumerate()
        {
            let element = format!("<{}> of link '{link_name}' (line {})", part.name, part.line);
            let visual = part.name == "visual";
            let Some(mesh) = part
                .elements_mut()
                .filter(|e| e.name == "geometry")
                .flat_map(|g| g.elements_mut())
                .find(|e| e.name == "mesh")
            else {
                continue;
            };
            let Some(reference) = mesh.attr("filename").map(str::to_string) else {
                continue;
            };
            let found = resolve(&reference, dir, packages)
                .or_else(|mut e| {
                    let Some(md) = meshdir else { return Err(e) };
                    let name = reference.rsplit('/').next().unwrap_or(&reference);
                    let p = dir.join(md).join(name);
                    if p.is_file() {
                        return Ok(p);
                    }
                    e.tried.push(p);
                    Err(e)
                })
                .map_err(|e| format!("mesh '{reference}': {e}"))
                .and_then(|p| {
                    mesh_file::check(&p)
                        .map(|_| p)
                        .map_err(|e| describe(&e, &reference))
                });
            let path = match found {
                Ok(p) => p,
                Err(message) if visual => {
                    notes.push(format!(
                        "{element} left out of the physics and the camera: {message}"
                    ));
                    dropped.push(index);
                    continue;
                }
                Err(message) => return Err(MeshProblem { element, message }),
            };
            let scale = mesh.attr("scale").unwrap_or("1 1 1").to_string();
            let taken = names.len();
            let name = names
                .entry((path.clone(), scale))
                .or_insert_with(|| vfs_name(&path, taken, &out.files))
                .clone();
            out.files.insert(name.clone(), path);
            mesh.attributes.retain(|(k, _)| k != "filename");
            mesh.attributes.push(("filename".into(), name));
        }
        let mut k = 0;
        link.children.retain(|c| match c {
            crate::scene::xml::Node::Element(e) if e.name == "visual" || e.name == "collision" => {
                k += 1;
                !dropped.contains(&(k - 1))
            }
            _ => true,
        });
    }
    Ok(out)
}

/// The file name MuJoCo's import sees for `path`: its own when no other file has it, else
/// with a number (MuJoCo names the mesh by it, so two `pelvis.STL` must differ).
fn vfs_name(path: &Path, taken: usize, files: &BTreeMap<String, PathBuf>) -> String {
    let own = path
        .file_name()
        .map(|n| n.to_string_lossy().to_string())
        .unwrap_or_else(|| "mesh.stl".into());
    if !files.contains_key(&own) {
        return own;
    }
    let stem = path
        .file_stem()
        .map(|n| n.to_string_lossy().to_string())
        .unwrap_or_default();
    let ext = path
        .extension()
        .map(|n| n.to_string_lossy().to_string())
        .unwrap_or_default();
    format!("{stem}_{taken}.{ext}")
}

fn describe(e: &MeshFileError, reference: &str) -> String {
    format!("mesh '{reference}': {e}")
}

/// Points the converted MJCF's `<mesh file>`s at the files on disk.
pub fn point_urdf_meshes_at_disk(mjcf: &mut Element, meshes: &UrdfMeshes) {
    for asset in mjcf.elements_mut().filter(|e| e.name == "asset") {
        for mesh in asset.elements_mut().filter(|e| e.name == "mesh") {
            let Some(file) = mesh.attr("file") else {
                continue;
            };
            let name = Path::new(file)
                .file_name()
                .map(|n| n.to_string_lossy().to_string())
                .unwrap_or_default();
            if let Some(path) = meshes.files.get(&name) {
                let path = path.display().to_string();
                mesh.attributes.retain(|(k, _)| k != "file");
                mesh.attributes.push(("file".into(), path));
            }
        }
    }
}

/// Resolves every `<mesh file>` of the MJCF tree `root` (relative to `dir`, the file's
/// directory, through its `meshdir` or `assetdir`) to an absolute path; a mesh MuJoCo cannot
/// read, used only by geoms that do not collide, is removed with those geoms and a note.
pub fn prepare_mjcf(
    root: &mut Element,
    dir: &Path,
    packages: &PackageDirs,
    notes: &mut Vec<String>,
) -> Result<(), MeshProblem> {
    let compiler = root.elements().find(|e| e.name == "compiler");
    let meshdir = compiler
        .and_then(|c| c.attr("meshdir").or(c.attr("assetdir")))
        .map(|d| dir.join(d))
        .unwrap_or_else(|| dir.to_path_buf());
    let collision = colliding_meshes(root);
    let mut unreadable = Vec::new();
    for asset in root.elements_mut().filter(|e| e.name == "asset") {
        for mesh in asset.elements_mut().filter(|e| e.name == "mesh") {
            let Some(reference) = mesh.attr("file").map(str::to_string) else {
                continue;
            };
            let name = mesh.attr("name").map(str::to_string).unwrap_or_else(|| {
                Path::new(&reference)
                    .file_stem()
                    .map(|s| s.to_string_lossy().to_string())
                    .unwrap_or_default()
            });
            let element = format!("<mesh name=\"{name}\"> (line {})", mesh.line);
            let path = resolve(&reference, &meshdir, packages).map_err(|e| MeshProblem {
                element: element.clone(),
                message: format!("file '{reference}': {e}"),
            })?;
            match mesh_file::check(&path) {
                Ok(()) => {}
                Err(e @ MeshFileError::Input(_)) => {
                    return Err(MeshProblem {
                        element,
                        message: e.to_string(),
                    })
                }
                Err(e) => {
                    if let Some(geom) = collision.get(&name) {
                        return Err(MeshProblem {
                            element,
                            message: format!(
                                "{e}; geom {geom} collides with it (a collision mesh must be readable)"
                            ),
                        });
                    }
                    notes.push(format!(
                        "{element} and the geoms that show it left out of the physics and the camera: {e}"
                    ));
                    unreadable.push(name);
                    continue;
                }
            }
            mesh.attributes.retain(|(k, _)| k != "file");
            mesh.attributes
                .push(("file".into(), path.display().to_string()));
        }
        asset.remove_children(|e| {
            e.name == "mesh"
                && e.attr("file").is_some()
                && unreadable.iter().any(|n| {
                    e.attr("name") == Some(n.as_str())
                        || (e.attr("name").is_none()
                            && e.attr("file").is_some_and(|f| {
                                Path::new(f).file_stem().is_some_and(|s| s == n.as_str())
                            }))
                })
        });
    }
    if !unreadable.is_empty() {
        remove_geoms_of(root, &unreadable);
    }
    Ok(())
}

/// Removes every geom that shows one of `meshes`.
fn remove_geoms_of(e: &mut Element, meshes: &[String]) {
    e.remove_children(|c| {
        c.name == "geom"
            && c.attr("mesh")
                .is_some_and(|m| meshes.iter().any(|n| n == m))
    });
    for c in e.elements_mut() {
        remove_geoms_of(c, meshes);
    }
}

/// Mesh name → a geom that collides with it (its name or line), with `contype`/`conaffinity`
/// taken from the geom, else its class (or the nearest `childclass`) and that class's parents.
fn colliding_meshes(root: &Element) -> BTreeMap<String, String> {
    // Class → (contype, conaffinity, parent class) of its <geom> default.
    let mut classes: BTreeMap<String, (Option<String>, Option<String>, Option<String>)> =
        BTreeMap::new();
    fn defaults(
        e: &Element,
        parent: Option<String>,
        out: &mut BTreeMap<String, (Option<String>, Option<String>, Option<String>)>,
    ) {
        let class = e.attr("class").unwrap_or("main").to_string();
        let geom = e.elements().find(|c| c.name == "geom");
        out.insert(
            class.clone(),
            (
                geom.and_then(|g| g.attr("contype")).map(str::to_string),
                geom.and_then(|g| g.attr("conaffinity")).map(str::to_string),
                parent,
            ),
        );
        for d in e.elements().filter(|c| c.name == "default") {
            defaults(d, Some(class.clone()), out);
        }
    }
    for d in root.elements().filter(|c| c.name == "default") {
        defaults(d, None, &mut classes);
    }
    let lookup = |class: &str, which: usize| -> Option<String> {
        let mut at = Some(class.to_string());
        while let Some(c) = at {
            let (t, a, parent) = classes.get(&c)?;
            let v = if which == 0 { t } else { a };
            if v.is_some() {
                return v.clone();
            }
            at = parent.clone();
        }
        None
    };
    let mut out = BTreeMap::new();
    fn walk(
        e: &Element,
        childclass: &str,
        lookup: &dyn Fn(&str, usize) -> Option<String>,
        out: &mut BTreeMap<String, String>,
    ) {
        let childclass = e.attr("childclass").unwrap_or(childclass);
        for c in e.elements() {
            if c.name == "geom" {
                if let Some(mesh) = c.attr("mesh") {
                    let class = c.attr("class").unwrap_or(childclass);
                    let bit = |key: &str, which| {
                        c.attr(key)
                            .map(str::to_string)
                            .or_else(|| lookup(class, which))
                            .and_then(|v| v.trim().parse::<i64>().ok())
                            .unwrap_or(1)
                    };
                    if bit("contype", 0) != 0 || bit("conaffinity", 1) != 0 {
                        out.entry(mesh.to_string())
                            .or_insert_with(|| match c.attr("name") {
                                Some(n) => format!("'{n}' (line {})", c.line),
                                None => format!("at line {}", c.line),
                            });
                    }
                }
            } else {
                walk(c, childclass, lookup, out);
            }
        }
    }
    for w in root.elements().filter(|c| c.name == "worldbody") {
        walk(w, "main", &lookup, &mut out);
    }
    out
}
