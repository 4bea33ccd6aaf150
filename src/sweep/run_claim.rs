//! A claim on one run of a sweep, held while a process runs it: of two processes working on one
//! sweep directory (two resumes, two array tasks, a resume during a Slurm array), only the
//! holder touches the run's directory, so neither deletes the other's run in progress.
//!
//! The run directory keeps its own exclusive claim (`RunDir`, `O_EXCL`), which says that a run
//! is unfinished but not whether its process still lives; this one is a lock on
//! `claims/<index>.lock`, which the system releases when the process ends however it ends,
//! so a run killed with its node is claimed again by the next attempt.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};

/// A held claim; dropping it gives it up.
#[derive(Debug)]
pub struct RunClaim {
    _lock: std::fs::File,
}

/// Why a claim was not had.
#[derive(Debug)]
pub enum ClaimError {
    /// Another process holds it.
    Taken,
    /// Interrupted while waiting.
    Interrupted,
    /// The lock file cannot be made or locked.
    Io(PathBuf, std::io::Error),
}

/// How often a waiting claim tries again.
const RETRY: std::time::Duration = std::time::Duration::from_millis(50);

impl RunClaim {
    /// Claims run `index` of the sweep in `dir` if no other process holds it.
    pub fn try_claim(dir: &Path, index: usize) -> Result<Self, ClaimError> {
        let path = dir.join("claims").join(format!("{index}.lock"));
        let io = |e| ClaimError::Io(path.clone(), e);
        std::fs::create_dir_all(dir.join("claims")).map_err(io)?;
        // Never removed: removing a lock file while another process opens it splits the lock.
        let file = std::fs::OpenOptions::new()
            .create(true)
            .truncate(false)
            .write(true)
            .open(&path)
            .map_err(io)?;
        match file.try_lock() {
            Ok(()) => Ok(RunClaim { _lock: file }),
            Err(std::fs::TryLockError::WouldBlock) => Err(ClaimError::Taken),
            Err(std::fs::TryLockError::Error(e)) => Err(io(e)),
        }
    }

    /// Claims run `index`, waiting while another process holds it (polling, so that a signal
    /// still ends the wait).
    pub fn claim(dir: &Path, index: usize, interrupt: &AtomicBool) -> Result<Self, ClaimError> {
        loop {
            match Self::try_claim(dir, index) {
                Err(ClaimError::Taken) => {
                    if interrupt.load(Ordering::SeqCst) {
                        return Err(ClaimError::Interrupted);
                    }
                    std::thread::sleep(RETRY);
                }
                other => return other,
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_held_claim_is_taken_until_dropped() {
        let dir = tempfile::tempdir().unwrap();
        let first = RunClaim::try_claim(dir.path(), 3).unwrap();
        assert!(matches!(
            RunClaim::try_claim(dir.path(), 3),
            Err(ClaimError::Taken)
        ));
        RunClaim::try_claim(dir.path(), 4).unwrap();
        drop(first);
        RunClaim::try_claim(dir.path(), 3).unwrap();
    }
}
