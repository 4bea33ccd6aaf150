//! RunDir: a new output directory per run (never an earlier one), and the files a run leaves in it.

use std::path::{Path, PathBuf};

use crate::report::atomic::{write_atomic, WriteError};

/// Why an output directory cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum RunDirError {
    /// It already holds files: floatsim never writes into an earlier run.
    #[error("output directory '{}' already holds files; floatsim never overwrites a run: choose a new --out", .0.display())]
    NotEmpty(PathBuf),
    /// It cannot be created or written.
    #[error("cannot create output directory '{}': {source}", path.display())]
    Create {
        /// The directory.
        path: PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
    /// A file in it.
    #[error(transparent)]
    Write(#[from] WriteError),
}

/// A directory that belongs to one run.
#[derive(Debug, Clone)]
pub struct RunDir {
    path: PathBuf,
}

impl RunDir {
    /// Uses `path` if it does not exist or is empty (creating it), else refuses.
    pub fn create(path: &Path) -> Result<Self, RunDirError> {
        if path.exists() {
            let mut entries = std::fs::read_dir(path).map_err(|source| RunDirError::Create {
                path: path.to_path_buf(),
                source,
            })?;
            if entries.next().is_some() {
                return Err(RunDirError::NotEmpty(path.to_path_buf()));
            }
        }
        std::fs::create_dir_all(path).map_err(|source| RunDirError::Create {
            path: path.to_path_buf(),
            source,
        })?;
        // Probe writability now rather than after minutes of simulation.
        let probe = path.join(".floatsim-probe");
        write_atomic(&probe, b"").map_err(|e| RunDirError::Create {
            path: path.to_path_buf(),
            source: e.source,
        })?;
        let _ = std::fs::remove_file(probe);
        Ok(RunDir {
            path: path.to_path_buf(),
        })
    }

    /// The next free `base/prefix-NNN` directory (001, 002, ...), created.
    pub fn next_free(base: &Path, prefix: &str) -> Result<Self, RunDirError> {
        for n in 1..100_000 {
            let candidate = base.join(format!("{prefix}-{n:03}"));
            if !candidate.exists() {
                return Self::create(&candidate);
            }
        }
        Err(RunDirError::NotEmpty(base.to_path_buf()))
    }

    /// The directory.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// A file in it.
    pub fn file(&self, name: &str) -> PathBuf {
        self.path.join(name)
    }

    /// Writes a file atomically.
    pub fn write(&self, name: &str, bytes: &[u8]) -> Result<(), WriteError> {
        write_atomic(&self.file(name), bytes)
    }
}

/// A short directory-friendly name for a stack (`(VS / P) << (CMC + JOINTS)` → `VS-P-CMC-JOINTS`).
pub fn slug(stack: &str) -> String {
    let words: Vec<&str> = stack
        .split(|c: char| !c.is_ascii_alphanumeric() && c != '_')
        .filter(|w| !w.is_empty())
        .collect();
    if words.is_empty() {
        "run".into()
    } else {
        words.join("-")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn refuses_a_directory_that_holds_an_earlier_run() {
        let dir = tempfile::tempdir().unwrap();
        let run = RunDir::create(&dir.path().join("a")).unwrap();
        run.write("summary.json", b"{}").unwrap();
        let err = RunDir::create(run.path()).unwrap_err().to_string();
        assert!(err.contains("already holds files"), "{err}");
        assert_eq!(std::fs::read(run.file("summary.json")).unwrap(), b"{}");
    }

    #[test]
    fn next_free_counts_up() {
        let dir = tempfile::tempdir().unwrap();
        let a = RunDir::next_free(dir.path(), "S_VS").unwrap();
        let b = RunDir::next_free(dir.path(), "S_VS").unwrap();
        assert!(a.path().ends_with("S_VS-001") && b.path().ends_with("S_VS-002"));
    }

    #[test]
    fn slugs_name_the_stack() {
        assert_eq!(slug("(VS / P) << (CMC + JOINTS)"), "VS-P-CMC-JOINTS");
    }
}
