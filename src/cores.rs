//! Cores: the machine's cores and how many of them this process's runs and lockstep clients
//! keep busy, so that a run spends a second core (a spin on a pipe, a scan split in two) only
//! when one is free for it.

use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::OnceLock;

/// Cores kept busy: one per live run, one per lockstep client process.
static BUSY: AtomicUsize = AtomicUsize::new(0);

/// The cores this process may use.
pub fn available() -> usize {
    static CORES: OnceLock<usize> = OnceLock::new();
    *CORES.get_or_init(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
}

/// Cores no run or client keeps busy.
pub fn spare() -> usize {
    available().saturating_sub(BUSY.load(Ordering::Relaxed))
}

/// Whether more runs and clients are alive than there are cores.
pub fn oversubscribed() -> bool {
    BUSY.load(Ordering::Relaxed) > available()
}

/// One core kept busy while this lives.
#[derive(Debug)]
pub struct Claim(());

impl Claim {
    /// Counts one more busy core.
    pub fn new() -> Self {
        BUSY.fetch_add(1, Ordering::Relaxed);
        Claim(())
    }
}

impl Default for Claim {
    fn default() -> Self {
        Self::new()
    }
}

impl Drop for Claim {
    fn drop(&mut self) {
        BUSY.fetch_sub(1, Ordering::Relaxed);
    }
}

/// `(a(), b())`, with `b` on a second thread when a core is spare (else one after the other).
/// A panic in either reaches the caller, as it would from one thread.
pub fn join<A: Send, B: Send>(
    a: impl FnOnce() -> A + Send,
    b: impl FnOnce() -> B + Send,
) -> (A, B) {
    if spare() == 0 {
        return (a(), b());
    }
    std::thread::scope(|s| {
        let b = s.spawn(b);
        let a = a();
        match b.join() {
            Ok(b) => (a, b),
            Err(panic) => std::panic::resume_unwind(panic),
        }
    })
}
