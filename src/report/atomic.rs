//! Atomic file writes: a temporary file in the same directory, then a rename.
//!
//! A reader (or a run killed half-way) never sees a half-written file: the old file or
//! nothing stays until the new one is complete.

use std::io::Write;
use std::path::{Path, PathBuf};

/// A failed write, naming the file.
#[derive(Debug, thiserror::Error)]
#[error("cannot write '{}': {source}", path.display())]
pub struct WriteError {
    /// The file we were writing.
    pub path: PathBuf,
    /// The OS error.
    pub source: std::io::Error,
}

/// Writes `bytes` to `path` atomically: a temporary file beside it (`.NAME.XXXXXX`, a fresh name
/// per call, so concurrent writers never share one), synced, then renamed over `path`.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), WriteError> {
    let err = |source| WriteError {
        path: path.to_path_buf(),
        source,
    };
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let name = path.file_name().ok_or_else(|| {
        err(std::io::Error::new(
            std::io::ErrorKind::InvalidInput,
            "not a file name",
        ))
    })?;
    // A failure drops the temporary file, which deletes it. Mode 0666 less the umask, as any
    // file the user creates (tempfile's own default, 0600, would hide results from a group).
    let mut tmp = tempfile::Builder::new()
        .prefix(&format!(".{}.", name.to_string_lossy()))
        .permissions(std::os::unix::fs::PermissionsExt::from_mode(0o666))
        .tempfile_in(&dir)
        .map_err(err)?;
    tmp.write_all(bytes).map_err(err)?;
    tmp.as_file().sync_all().map_err(err)?;
    tmp.persist(path).map_err(|e| err(e.error))?;
    Ok(())
}

/// Encodes with `encode` into memory, then writes atomically.
pub fn write_atomic_with(
    path: &Path,
    encode: impl FnOnce(&mut Vec<u8>) -> std::io::Result<()>,
) -> Result<(), WriteError> {
    let mut buf = Vec::new();
    encode(&mut buf).map_err(|source| WriteError {
        path: path.to_path_buf(),
        source,
    })?;
    write_atomic(path, &buf)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn replaces_the_file_and_leaves_no_temporary_behind() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("a.txt");
        write_atomic(&p, b"one").unwrap();
        write_atomic(&p, b"two").unwrap();
        assert_eq!(std::fs::read(&p).unwrap(), b"two");
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
    }

    #[test]
    fn the_file_gets_the_usual_permissions() {
        use std::os::unix::fs::PermissionsExt;
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("a.txt");
        write_atomic(&p, b"one").unwrap();
        let mode = |p: &Path| std::fs::metadata(p).unwrap().permissions().mode() & 0o777;
        // As a file std::fs::write makes (0666 less the umask), not tempfile's 0600.
        let plain = dir.path().join("b.txt");
        std::fs::write(&plain, b"two").unwrap();
        assert_eq!(mode(&p), mode(&plain), "{:o}", mode(&p));
    }

    #[test]
    fn an_unwritable_directory_names_the_file() {
        let err = write_atomic(Path::new("/nonexistent-dir/x.png"), b"x").unwrap_err();
        assert!(
            err.to_string()
                .starts_with("cannot write '/nonexistent-dir/x.png': "),
            "{err}"
        );
    }
}
