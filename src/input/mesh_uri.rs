//! Mesh references resolved the way ROS users expect: `package://NAME/rest` through a profile's
//! `packages` table and then `ROS_PACKAGE_PATH`, `file://` URIs, absolute paths, and relative
//! paths against the directory of the file that names them (or an MJCF's `meshdir`).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Where packages are: the profile's table first (relative to the profile), then every
/// directory of `ROS_PACKAGE_PATH` (a package is a sub-directory named as the package, or
/// the directory itself when its name is the package's, as catkin lays them out).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct PackageDirs {
    /// Package name → its directory, from the profile.
    pub table: BTreeMap<String, PathBuf>,
    /// The directories of `ROS_PACKAGE_PATH`, in order.
    pub search: Vec<PathBuf>,
}

impl PackageDirs {
    /// The profile's table with `ROS_PACKAGE_PATH` from the environment.
    pub fn with_environment(table: BTreeMap<String, PathBuf>) -> Self {
        let search = std::env::var_os("ROS_PACKAGE_PATH")
            .map(|v| {
                std::env::split_paths(&v)
                    .filter(|p| !p.as_os_str().is_empty())
                    .collect()
            })
            .unwrap_or_default();
        PackageDirs { table, search }
    }

    /// Candidate directories of package `name`, in the order they are tried.
    fn candidates(&self, name: &str) -> Vec<PathBuf> {
        let mut out: Vec<PathBuf> = self.table.get(name).cloned().into_iter().collect();
        for dir in &self.search {
            out.push(dir.join(name));
            if dir.file_name().is_some_and(|n| n == name) {
                out.push(dir.clone());
            }
        }
        out
    }
}

/// A mesh reference that names no existing file: every path tried, in order.
#[derive(Debug, Clone, PartialEq)]
pub struct NotFound {
    /// The paths tried.
    pub tried: Vec<PathBuf>,
    /// Why nothing could be tried (a package nobody says where it is), if so.
    pub reason: Option<String>,
}

/// The file `reference` names, relative paths taken against `base` (the directory of the file
/// that names it, or its `meshdir`).
pub fn resolve(reference: &str, base: &Path, packages: &PackageDirs) -> Result<PathBuf, NotFound> {
    let candidates: Vec<PathBuf> = if let Some(rest) = reference.strip_prefix("package://") {
        let (name, inner) = rest.split_once('/').unwrap_or((rest, ""));
        let dirs = packages.candidates(name);
        if dirs.is_empty() {
            return Err(NotFound {
                tried: Vec::new(),
                reason: Some(format!(
                    "package '{name}' is neither in the profile's packages table nor under ROS_PACKAGE_PATH (add packages = {{ {name} = \"DIR\" }})"
                )),
            });
        }
        dirs.into_iter().map(|d| d.join(inner)).collect()
    } else if let Some(rest) = reference.strip_prefix("file://") {
        // file:///abs/path, or file://relative as some exporters write it.
        vec![base.join(rest)]
    } else {
        vec![base.join(reference)]
    };
    match candidates.iter().find(|p| p.is_file()) {
        // Absolute: the scene MuJoCo compiles lives in memory, not beside the file.
        Some(p) => Ok(std::path::absolute(p).unwrap_or_else(|_| p.clone())),
        None => Err(NotFound {
            tried: candidates,
            reason: None,
        }),
    }
}

impl std::fmt::Display for NotFound {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let tried: Vec<String> = self
            .tried
            .iter()
            .map(|p| format!("'{}'", p.display()))
            .collect();
        match (&self.reason, tried.is_empty()) {
            (Some(r), true) => write!(f, "{r}"),
            (Some(r), false) => write!(f, "{r}; tried {}", tried.join(", ")),
            (None, _) => write!(f, "no such file (tried {})", tried.join(", ")),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn package_paths_go_through_the_table_then_ros_package_path() {
        let tmp = tempfile::tempdir().unwrap();
        let a = tmp.path().join("ws/src/robo_description/meshes");
        std::fs::create_dir_all(&a).unwrap();
        std::fs::write(a.join("pelvis.STL"), b"x").unwrap();
        let search = PackageDirs {
            table: BTreeMap::new(),
            search: vec![tmp.path().join("nowhere"), tmp.path().join("ws/src")],
        };
        let found = resolve(
            "package://robo_description/meshes/pelvis.STL",
            Path::new("/elsewhere"),
            &search,
        )
        .unwrap();
        assert_eq!(found, a.join("pelvis.STL"));
        let table = PackageDirs {
            table: [(
                "robo".to_string(),
                tmp.path().join("ws/src/robo_description"),
            )]
            .into(),
            search: Vec::new(),
        };
        assert!(resolve("package://robo/meshes/pelvis.STL", Path::new("/"), &table).is_ok());
        let e = resolve("package://robo/meshes/head.STL", Path::new("/"), &table).unwrap_err();
        assert_eq!(
            e.to_string(),
            format!(
                "no such file (tried '{}')",
                tmp.path()
                    .join("ws/src/robo_description/meshes/head.STL")
                    .display()
            )
        );
        let e = resolve("package://other/x.stl", Path::new("/"), &table).unwrap_err();
        assert!(e.to_string().contains("package 'other' is neither"), "{e}");
    }

    #[test]
    fn file_uris_and_relative_paths_resolve_against_the_naming_file() {
        let tmp = tempfile::tempdir().unwrap();
        std::fs::create_dir_all(tmp.path().join("meshes")).unwrap();
        let mesh = tmp.path().join("meshes/a.stl");
        std::fs::write(&mesh, b"x").unwrap();
        let none = PackageDirs::default();
        assert_eq!(resolve("meshes/a.stl", tmp.path(), &none).unwrap(), mesh);
        let uri = format!("file://{}", mesh.display());
        assert_eq!(resolve(&uri, Path::new("/"), &none).unwrap(), mesh);
        assert!(resolve("a.stl", tmp.path(), &none).is_err());
    }
}
