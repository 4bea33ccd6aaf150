//! Input: the files a user hands floatsim, each read within a budget — a regular file no larger
//! than its kind may be — or refused with an error that names it, before memory runs out.

pub mod image;
pub mod mesh_file;
pub mod mesh_uri;
pub mod mjcf;
pub mod numbers;

use std::io::Read;
use std::path::{Path, PathBuf};

/// The largest config file (`--config`) [bytes].
pub const CONFIG_BYTES: u64 = 1 << 20;
/// The largest state file (`cmm --state`) [bytes].
pub const STATE_BYTES: u64 = 1 << 20;
/// The largest MJCF or URDF file, each of a scene's files [bytes].
pub const MODEL_BYTES: u64 = 16 << 20;
/// The largest image file (`features`) [bytes].
pub const IMAGE_BYTES: u64 = 64 << 20;
/// The most pixels of an image floatsim decodes or renders (4096 × 4096).
pub const MAX_PIXELS: u64 = 4096 * 4096;

/// Why a user's file is refused.
#[derive(Debug, thiserror::Error)]
pub enum InputError {
    /// It cannot be opened or read.
    #[error("cannot read {what} '{}': {source}", path.display())]
    Read {
        /// Which kind of file.
        what: &'static str,
        /// The file.
        path: PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
    /// It is not a regular file (a directory, a device such as /dev/zero, a pipe).
    #[error("{what} '{}' is not a regular file ({kind})", path.display())]
    NotAFile {
        /// Which kind of file.
        what: &'static str,
        /// The file.
        path: PathBuf,
        /// What it is.
        kind: &'static str,
    },
    /// It is larger than its budget.
    #[error("{what} '{}' is larger than {} (the budget for {what}s)", path.display(), human(*.limit))]
    TooLarge {
        /// Which kind of file.
        what: &'static str,
        /// The file.
        path: PathBuf,
        /// The budget [bytes].
        limit: u64,
    },
    /// It is not valid UTF-8 text.
    #[error("{what} '{}' is not UTF-8 text", path.display())]
    NotText {
        /// Which kind of file.
        what: &'static str,
        /// The file.
        path: PathBuf,
    },
}

/// A number as an error message shows it: as written for everyday magnitudes, in scientific
/// notation beyond them (`1e300`, not three hundred digits).
pub fn shown(v: f64) -> String {
    if v == 0.0 || !v.is_finite() || (1e-4..1e9).contains(&v.abs()) {
        format!("{v}")
    } else {
        format!("{v:e}")
    }
}

/// A byte count as people read it: `1 MB`, `16 MB`.
fn human(bytes: u64) -> String {
    if bytes >= 1 << 20 {
        format!("{} MB", bytes >> 20)
    } else {
        format!("{} kB", bytes >> 10)
    }
}

/// Checks that `path` is a regular file of at most `limit` bytes (following symbolic links).
pub fn check_file(path: &Path, what: &'static str, limit: u64) -> Result<(), InputError> {
    let metadata = std::fs::metadata(path).map_err(|source| InputError::Read {
        what,
        path: path.to_path_buf(),
        source,
    })?;
    let t = metadata.file_type();
    if !t.is_file() {
        use std::os::unix::fs::FileTypeExt;
        let kind = if t.is_dir() {
            "a directory"
        } else if t.is_char_device() || t.is_block_device() {
            "a device"
        } else if t.is_fifo() {
            "a pipe"
        } else if t.is_socket() {
            "a socket"
        } else {
            "not a file"
        };
        return Err(InputError::NotAFile {
            what,
            path: path.to_path_buf(),
            kind,
        });
    }
    if metadata.len() > limit {
        return Err(InputError::TooLarge {
            what,
            path: path.to_path_buf(),
            limit,
        });
    }
    Ok(())
}

/// Reads a regular file of at most `limit` bytes (the read itself stops past the limit, in case
/// the file grows while it is read).
pub fn read_bytes(path: &Path, what: &'static str, limit: u64) -> Result<Vec<u8>, InputError> {
    check_file(path, what, limit)?;
    let err = |source| InputError::Read {
        what,
        path: path.to_path_buf(),
        source,
    };
    let mut bytes = Vec::new();
    std::fs::File::open(path)
        .map_err(err)?
        .take(limit + 1)
        .read_to_end(&mut bytes)
        .map_err(err)?;
    if bytes.len() as u64 > limit {
        return Err(InputError::TooLarge {
            what,
            path: path.to_path_buf(),
            limit,
        });
    }
    Ok(bytes)
}

/// Reads a regular UTF-8 text file of at most `limit` bytes.
pub fn read_text(path: &Path, what: &'static str, limit: u64) -> Result<String, InputError> {
    String::from_utf8(read_bytes(path, what, limit)?).map_err(|_| InputError::NotText {
        what,
        path: path.to_path_buf(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_in_messages_stay_short() {
        assert_eq!(shown(1e300), "1e300");
        assert_eq!(shown(-2.5e-9), "-2.5e-9");
        assert_eq!(shown(0.2), "0.2");
        assert_eq!(shown(-1000.0), "-1000");
        assert_eq!(shown(f64::NAN), "NaN");
        assert_eq!(shown(f64::NEG_INFINITY), "-inf");
    }

    #[test]
    fn devices_directories_and_large_files_are_refused_by_name() {
        let e = read_text(Path::new("/dev/zero"), "config file", CONFIG_BYTES).unwrap_err();
        assert_eq!(
            e.to_string(),
            "config file '/dev/zero' is not a regular file (a device)"
        );
        let dir = tempfile::tempdir().unwrap();
        let e = read_text(dir.path(), "state file", STATE_BYTES).unwrap_err();
        assert!(
            e.to_string()
                .ends_with("is not a regular file (a directory)"),
            "{e}"
        );
        let big = dir.path().join("big.toml");
        std::fs::write(&big, vec![b' '; 2 << 20]).unwrap();
        let e = read_text(&big, "config file", CONFIG_BYTES).unwrap_err();
        assert_eq!(
            e.to_string(),
            format!(
                "config file '{}' is larger than 1 MB (the budget for config files)",
                big.display()
            )
        );
    }
}
