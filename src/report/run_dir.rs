//! RunDir: a new output directory per run (never an earlier one), and the files a run leaves in it.

use std::path::{Path, PathBuf};

use crate::report::atomic::{write_atomic, WriteError};

/// Why an output directory cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum RunDirError {
    /// It already holds files: floatsim never writes into an earlier run.
    #[error("output directory '{}' already holds files; floatsim never overwrites a run: choose a new --out", .0.display())]
    NotEmpty(PathBuf),
    /// Another run claimed it first (two runs started at once into the same directory).
    #[error("output directory '{}' was just taken by another run started at the same time: choose a new --out", .0.display())]
    Taken(PathBuf),
    /// It is inside an earlier run's directory.
    #[error("output directory '{}' is inside the run '{}': floatsim never writes into an earlier run: choose a new --out outside it", path.display(), run.display())]
    InsideRun {
        /// The directory asked for.
        path: PathBuf,
        /// The run it is in.
        run: PathBuf,
    },
    /// It is a symbolic link to nothing.
    #[error("output directory '{}' is a symbolic link to '{}', which does not exist", path.display(), target.display())]
    DanglingLink {
        /// The link.
        path: PathBuf,
        /// Where it points.
        target: PathBuf,
    },
    /// It exists and is not a directory.
    #[error("output directory '{}' exists and is not a directory", .0.display())]
    NotADirectory(PathBuf),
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

/// The hidden file by which a run claims its directory, created exclusively (`O_EXCL`): of two
/// runs started at once into one directory, exactly one creates it. It is removed when the
/// run's files are complete.
const CLAIM: &str = ".floatsim-run";

/// A directory that belongs to one run.
#[derive(Debug, Clone)]
pub struct RunDir {
    path: PathBuf,
}

impl RunDir {
    /// Uses `path` if it does not exist (creating it) or is an empty directory, and claims it;
    /// else refuses. Of two runs claiming one directory at once, one wins and the other gets
    /// [`RunDirError::Taken`].
    pub fn create(path: &Path) -> Result<Self, RunDirError> {
        if let Some(run) = path.parent().and_then(enclosing_run) {
            return Err(RunDirError::InsideRun {
                path: path.to_path_buf(),
                run,
            });
        }
        Self::claim_new(path)
    }

    /// A run of this workflow's own (a reproduction's stack) in its directory `name`: the one
    /// place a run is made inside another, which this process holds and is writing.
    pub fn create_part(&self, name: &str) -> Result<Self, RunDirError> {
        Self::claim_new(&self.file(name))
    }

    fn claim_new(path: &Path) -> Result<Self, RunDirError> {
        let create_err = |source| RunDirError::Create {
            path: path.to_path_buf(),
            source,
        };
        if let Ok(meta) = std::fs::symlink_metadata(path) {
            if meta.file_type().is_symlink() && std::fs::metadata(path).is_err() {
                return Err(RunDirError::DanglingLink {
                    path: path.to_path_buf(),
                    target: std::fs::read_link(path).unwrap_or_default(),
                });
            }
        }
        if let Some(parent) = path.parent().filter(|p| !p.as_os_str().is_empty()) {
            // create_dir_all says "File exists" when a parent is a file; the OS's word is ENOTDIR.
            if parent.exists() && !parent.is_dir() {
                return Err(create_err(std::io::Error::from_raw_os_error(20)));
            }
            std::fs::create_dir_all(parent).map_err(create_err)?;
        }
        match std::fs::create_dir(path) {
            Ok(()) => {}
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
                if !path.is_dir() {
                    return Err(RunDirError::NotADirectory(path.to_path_buf()));
                }
                let mut entries = std::fs::read_dir(path).map_err(create_err)?;
                if let Some(entry) = entries.next() {
                    let taken = entry.is_ok_and(|e| e.file_name() == CLAIM);
                    return Err(if taken {
                        RunDirError::Taken(path.to_path_buf())
                    } else {
                        RunDirError::NotEmpty(path.to_path_buf())
                    });
                }
            }
            Err(e) => return Err(create_err(e)),
        }
        // The claim; it also proves the directory writable before minutes of simulation.
        match std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(path.join(CLAIM))
        {
            Ok(_) => {}
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
                return Err(RunDirError::Taken(path.to_path_buf()))
            }
            Err(e) => return Err(create_err(e)),
        }
        Ok(RunDir {
            path: path.to_path_buf(),
        })
    }

    /// The next free `base/prefix-NNN` directory (001, 002, ...), created and claimed.
    pub fn next_free(base: &Path, prefix: &str) -> Result<Self, RunDirError> {
        for n in 1..100_000 {
            let candidate = base.join(format!("{prefix}-{n:03}"));
            if candidate.exists() {
                continue;
            }
            match Self::create(&candidate) {
                // Another run took this number between the check and the claim: try the next.
                Err(RunDirError::Taken(_)) | Err(RunDirError::NotEmpty(_)) => continue,
                other => return other,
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

    /// The run's files are complete: gives up the claim (the files keep the directory taken).
    pub fn release(&self) {
        let _ = std::fs::remove_file(self.file(CLAIM));
    }
}

/// Whether the run directory `path` still holds its claim: a run is writing it, or one ended
/// before its files were complete and synced to disk (a crash of the machine).
pub fn claimed(path: &Path) -> bool {
    path.join(CLAIM).exists()
}

/// The run directory that `path` would be written into, if any: the nearest existing
/// directory at or above it that holds a run (its claim, or its `config.toml` and
/// `summary.json`). floatsim never writes into an earlier run, whatever the command.
pub fn enclosing_run(path: &Path) -> Option<PathBuf> {
    let absolute = std::path::absolute(path).ok()?;
    absolute
        .ancestors()
        .filter_map(|a| std::fs::canonicalize(a).ok())
        .find(|a| {
            claimed(a) || (a.join("config.toml").is_file() && a.join("summary.json").is_file())
        })
}

/// The longest directory name made from a stack [characters].
const MAX_SLUG: usize = 48;

/// A short directory-friendly name for a stack (`(VS / P) << (CMC + JOINTS)` → `VS-P-CMC-JOINTS`);
/// a long one is cut and ends with a hash of the whole stack, so that names stay short and distinct.
pub fn slug(stack: &str) -> String {
    let words: Vec<&str> = stack
        .split(|c: char| !c.is_ascii_alphanumeric() && c != '_')
        .filter(|w| !w.is_empty())
        .collect();
    if words.is_empty() {
        return "run".into();
    }
    let joined = words.join("-");
    if joined.len() <= MAX_SLUG {
        return joined;
    }
    // FNV-1a: stable across runs and platforms, unlike the std hasher.
    let hash = stack.bytes().fold(0xcbf29ce484222325u64, |h, b| {
        (h ^ b as u64).wrapping_mul(0x100000001b3)
    });
    format!("{}-{:08x}", &joined[..MAX_SLUG - 9], hash as u32)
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
    fn slugs_name_the_stack_and_stay_short() {
        assert_eq!(slug("(VS / P) << (CMC + JOINTS)"), "VS-P-CMC-JOINTS");
        let long = format!("{}VS", "1*".repeat(400));
        let s = slug(&long);
        assert_eq!(s.len(), MAX_SLUG);
        assert_ne!(s, slug(&format!("{}VS", "2*".repeat(400))));
    }
}
