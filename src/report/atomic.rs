//! Atomic file writes: a temporary file in the same directory, then a rename.
//!
//! A reader (or a run killed half-way) never sees a half-written file: the old file or
//! nothing stays until the new one is complete. Each file is also synced to disk (against a
//! crash of the machine) before its write returns, or, inside a [`deferred`] scope (a run),
//! together with the scope's other files when it ends.

use std::cell::RefCell;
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
/// per call, so concurrent writers never share one), then renamed over `path`; synced first, or
/// at the end of this thread's [`deferred`] scope.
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
    if !defer_sync(path, tmp.as_file()) {
        tmp.as_file().sync_all().map_err(err)?;
    }
    tmp.persist(path).map_err(|e| err(e.error))?;
    Ok(())
}

thread_local! {
    /// The files written on this thread since its open [`deferred`] scope began (None: no scope
    /// is open), synced when it ends.
    static DEFERRED: RefCell<Option<Vec<PathBuf>>> = const { RefCell::new(None) };
}

/// Whether the sync of `file`, written at `path`, waits for the end of this thread's open
/// [`deferred`] scope (which then syncs it); if false, the caller syncs it now. A deferred file
/// starts going to disk at once, without a wait (Linux writes a file's dirty pages back on the
/// advice that they will not be read again, as a run's outputs are not), so that little is left
/// for the scope's sync.
pub fn defer_sync(path: &Path, file: &std::fs::File) -> bool {
    let deferred = DEFERRED.with(|d| {
        let mut d = d.borrow_mut();
        let Some(paths) = d.as_mut() else {
            return false;
        };
        if !paths.iter().any(|p| p == path) {
            paths.push(path.to_path_buf());
        }
        true
    });
    if deferred {
        // Advice only: the scope's sync is what makes the file safe.
        let _ = rustix::fs::fadvise(file, 0, None, rustix::fs::Advice::DontNeed);
    }
    deferred
}

/// Runs `f` with the syncs of this thread's atomic writes held back to its end, then syncs the
/// files and their directories: one wait for disk at the end instead of one per file (a run's
/// two dozen figures and pages). Each file is complete as soon as it appears, as ever; what waits
/// is only its safety against a crash of the machine, so a caller that marks its files complete
/// for others (a run's claim) does so after this returns. Inside an open scope, `f` joins it.
pub fn deferred<T>(f: impl FnOnce() -> T) -> (T, Result<(), WriteError>) {
    if DEFERRED.with(|d| d.borrow().is_some()) {
        return (f(), Ok(()));
    }
    /// Closes the scope however `f` ends (a panic included).
    struct Scope;
    impl Drop for Scope {
        fn drop(&mut self) {
            DEFERRED.with(|d| d.borrow_mut().take());
        }
    }
    DEFERRED.with(|d| *d.borrow_mut() = Some(Vec::new()));
    let scope = Scope;
    let value = f();
    let paths = DEFERRED.with(|d| d.borrow_mut().take()).unwrap_or_default();
    drop(scope);
    (value, sync_paths(&paths))
}

/// Syncs each file of `paths` that still exists (a later write may have replaced one, which
/// syncs the new one), then each of their directories, for the renames.
fn sync_paths(paths: &[PathBuf]) -> Result<(), WriteError> {
    let sync = |path: &Path| -> Result<(), WriteError> {
        match std::fs::File::open(path) {
            Ok(f) => f.sync_all(),
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(()),
            Err(e) => Err(e),
        }
        .map_err(|source| WriteError {
            path: path.to_path_buf(),
            source,
        })
    };
    let mut dirs: Vec<&Path> = Vec::new();
    for path in paths {
        sync(path)?;
        let dir = path.parent().filter(|d| !d.as_os_str().is_empty());
        let dir = dir.unwrap_or(Path::new("."));
        if !dirs.contains(&dir) {
            dirs.push(dir);
        }
    }
    dirs.into_iter().try_for_each(sync)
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
    fn a_deferred_scope_holds_back_the_syncs_and_ends_however_it_ends() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("a.txt");
        let any = std::fs::File::create(dir.path().join("any")).unwrap();
        assert!(!defer_sync(&p, &any), "no scope is open");
        let ((), synced) = deferred(|| {
            write_atomic(&p, b"one").unwrap();
            // Complete and in place before the scope ends.
            assert_eq!(std::fs::read(&p).unwrap(), b"one");
            write_atomic(&p, b"two").unwrap();
            let held = DEFERRED.with(|d| d.borrow().clone()).unwrap();
            assert_eq!(held, vec![p.clone()], "each file once");
            // A nested scope joins this one: it syncs nothing of its own.
            let ((), inner) = deferred(|| write_atomic(&dir.path().join("b.txt"), b"b").unwrap());
            inner.unwrap();
            assert_eq!(
                DEFERRED.with(|d| d.borrow().as_ref().map(Vec::len)),
                Some(2)
            );
        });
        synced.unwrap();
        assert!(!defer_sync(&p, &any), "the scope closed");
        assert_eq!(std::fs::read(&p).unwrap(), b"two");
        let panicked = std::panic::catch_unwind(|| deferred(|| panic!("in the scope")));
        assert!(panicked.is_err());
        assert!(!defer_sync(&p, &any), "a panic closes the scope too");
    }

    #[test]
    fn a_deferred_sync_that_fails_names_the_file() {
        let dir = tempfile::tempdir().unwrap();
        let file = dir.path().join("f");
        std::fs::write(&file, b"x").unwrap();
        // Not a directory: the sync of a file "inside" a plain file cannot open it.
        let inside = file.join("g.txt");
        let err = sync_paths(&[file.clone(), inside.clone()]).unwrap_err();
        assert_eq!(err.path, inside);
        sync_paths(&[file]).unwrap();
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
