//! A mesh file checked before MuJoCo reads it: within the model budget, in a format MuJoCo 2.2
//! reads (binary STL, OBJ, MSH), and well-formed enough that MuJoCo's reader will not fail on
//! it with a message that names only the generated scene.

use std::path::{Path, PathBuf};

use super::{read_bytes, InputError, MODEL_BYTES};

/// The most triangles MuJoCo 2.2 reads from an STL file.
const MAX_STL_FACES: u32 = 200_000;

/// Why a mesh file cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum MeshFileError {
    /// Reading it, or its size.
    #[error(transparent)]
    Input(#[from] InputError),
    /// A format MuJoCo 2.2 does not read at all (Collada, PLY, glTF…).
    #[error("mesh file '{}' is {format}, which MuJoCo 2.2 does not read (it reads binary STL, OBJ and MSH)", path.display())]
    Unsupported {
        /// The file.
        path: PathBuf,
        /// The format, by its extension.
        format: String,
    },
    /// A readable format, but not a valid file of it.
    #[error("mesh file '{}' is malformed: {message}", path.display())]
    Malformed {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
}

/// Checks the mesh file at `path`.
pub fn check(path: &Path) -> Result<(), MeshFileError> {
    let extension = path
        .extension()
        .map(|e| e.to_string_lossy().to_lowercase())
        .unwrap_or_default();
    let malformed = |message: String| MeshFileError::Malformed {
        path: path.to_path_buf(),
        message,
    };
    match extension.as_str() {
        "stl" => {
            let bytes = read_bytes(path, "mesh file", MODEL_BYTES)?;
            let len = bytes.len() as u64;
            let ascii = bytes.starts_with(b"solid");
            let faces = bytes
                .get(80..84)
                .map(|b| u32::from_le_bytes(b.try_into().expect("four bytes")));
            let ascii_error = || {
                malformed(
                    "an ASCII STL; MuJoCo 2.2 reads binary STL only (convert it, e.g. with meshlab or admesh)".into(),
                )
            };
            let Some(faces) = faces else {
                if ascii {
                    return Err(ascii_error());
                }
                return Err(malformed(format!(
                    "{len} bytes, shorter than a binary STL header (84 bytes)"
                )));
            };
            let expected = 84 + 50 * faces as u64;
            if expected != len {
                if ascii {
                    return Err(ascii_error());
                }
                return Err(malformed(format!(
                    "its header says {faces} triangles ({expected} bytes), the file has {len} bytes"
                )));
            }
            if faces == 0 || faces > MAX_STL_FACES {
                return Err(malformed(format!(
                    "{faces} triangles; MuJoCo reads 1 to {MAX_STL_FACES}"
                )));
            }
            let finite = bytes[84..].chunks_exact(50).all(|t| {
                t[12..48]
                    .chunks_exact(4)
                    .all(|f| f32::from_le_bytes(f.try_into().expect("four bytes")).is_finite())
            });
            if !finite {
                return Err(malformed("a vertex coordinate is not finite".into()));
            }
            Ok(())
        }
        "obj" => {
            let bytes = read_bytes(path, "mesh file", MODEL_BYTES)?;
            let text = String::from_utf8_lossy(&bytes);
            let vertices = text
                .lines()
                .filter(|l| l.trim_start().starts_with("v "))
                .count();
            if vertices < 4 {
                return Err(malformed(format!(
                    "{vertices} vertices (`v x y z` lines); a mesh needs at least 4"
                )));
            }
            Ok(())
        }
        "msh" => {
            read_bytes(path, "mesh file", MODEL_BYTES)?;
            Ok(())
        }
        other => Err(MeshFileError::Unsupported {
            path: path.to_path_buf(),
            format: match other {
                "dae" => "Collada (.dae)".into(),
                "" => "without an extension".into(),
                e => format!(".{e}"),
            },
        }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn stl(faces: u32, extra: usize) -> Vec<u8> {
        let mut b = vec![0u8; 80];
        b.extend(faces.to_le_bytes());
        b.extend(vec![0u8; 50 * faces as usize + extra]);
        b
    }

    #[test]
    fn binary_stl_passes_and_truncated_ascii_or_collada_fail_by_name() {
        let tmp = tempfile::tempdir().unwrap();
        let p = tmp.path().join("a.STL");
        std::fs::write(&p, stl(12, 0)).unwrap();
        check(&p).unwrap();
        std::fs::write(&p, stl(12, 0)[..300].to_vec()).unwrap();
        let e = check(&p).unwrap_err().to_string();
        assert!(
            e.contains("says 12 triangles (684 bytes), the file has 300"),
            "{e}"
        );
        std::fs::write(&p, "solid x\nfacet normal 0 0 1\nendsolid x\n").unwrap();
        let e = check(&p).unwrap_err().to_string();
        assert!(e.contains("an ASCII STL"), "{e}");
        let d = tmp.path().join("v.dae");
        std::fs::write(&d, "<COLLADA/>").unwrap();
        let e = check(&d).unwrap_err().to_string();
        assert!(
            e.contains("is Collada (.dae), which MuJoCo 2.2 does not read"),
            "{e}"
        );
    }
}
