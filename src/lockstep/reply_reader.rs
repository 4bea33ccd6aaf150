//! ReplyReader: a client's reply lines, read from its standard output without blocking: a short
//! spin while a core is free for it, then a blocking `poll`.
//!
//! A reply that arrives while the run's thread spins needs no wake-up of that thread. That is
//! one of the round trip's two process wake-ups, each several µs under a hypervisor. The spin
//! only pays when the client has a core of its own, so it is skipped when the process's runs and
//! clients outnumber the cores (a sweep of lockstep runs, one per core).

use std::io;
use std::process::ChildStdout;
use std::time::{Duration, Instant};

use rustix::event::{poll, PollFd, PollFlags};
use rustix::fs::{fcntl_getfl, fcntl_setfl, OFlags};
use rustix::io::Errno;

/// How long the run's thread spins on an empty pipe before it sleeps in `poll`: a few round
/// trips of a client that answers at once.
pub const SPIN: Duration = Duration::from_micros(100);

/// Lines from a client's standard output.
pub struct ReplyReader {
    pipe: ChildStdout,
    buffer: Vec<u8>,
    /// The unread bytes of `buffer`.
    start: usize,
    end: usize,
    /// The client process's core.
    _core: crate::cores::Claim,
}

impl ReplyReader {
    /// Reads `pipe`, which it makes non-blocking.
    pub fn new(pipe: ChildStdout) -> io::Result<Self> {
        let flags = fcntl_getfl(&pipe)?;
        fcntl_setfl(&pipe, flags | OFlags::NONBLOCK)?;
        Ok(ReplyReader {
            pipe,
            buffer: vec![0; 1 << 16],
            start: 0,
            end: 0,
            _core: crate::cores::Claim::new(),
        })
    }

    /// Whether a wait may spin: a core for this thread and one for the client.
    fn spins() -> bool {
        !crate::cores::oversubscribed()
    }

    /// Appends to `line` up to and including the next `\n`, or at most `max` bytes in all;
    /// returns how many bytes `line` holds (as many as before at the end of the output).
    pub fn read_line(&mut self, line: &mut Vec<u8>, max: usize) -> io::Result<usize> {
        let mut spin_until = Self::spins().then(|| Instant::now() + SPIN);
        loop {
            let unread = &self.buffer[self.start..self.end];
            let room = max.saturating_sub(line.len()).min(unread.len());
            if let Some(i) = unread[..room].iter().position(|&b| b == b'\n') {
                line.extend_from_slice(&unread[..=i]);
                self.start += i + 1;
                return Ok(line.len());
            }
            line.extend_from_slice(&unread[..room]);
            self.start += room;
            if line.len() >= max {
                return Ok(line.len());
            }
            match rustix::io::read(&self.pipe, &mut self.buffer[..]) {
                Ok(0) => return Ok(line.len()),
                Ok(n) => (self.start, self.end) = (0, n),
                Err(Errno::AGAIN) => match spin_until {
                    Some(until) if Instant::now() < until => std::hint::spin_loop(),
                    _ => {
                        spin_until = None;
                        let mut fds = [PollFd::new(&self.pipe, PollFlags::IN)];
                        match poll(&mut fds, None) {
                            Ok(_) | Err(Errno::INTR) => {}
                            Err(e) => return Err(e.into()),
                        }
                    }
                },
                Err(Errno::INTR) => {}
                Err(e) => return Err(e.into()),
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::process::{Command, Stdio};

    fn reader_of(script: &str) -> (std::process::Child, ReplyReader) {
        let mut child = Command::new("sh")
            .arg("-c")
            .arg(script)
            .stdout(Stdio::piped())
            .spawn()
            .expect("sh starts");
        let out = child.stdout.take().expect("piped");
        (child, ReplyReader::new(out).expect("non-blocking"))
    }

    #[test]
    fn lines_come_whole_across_slow_writes_and_the_end_reads_as_nothing() {
        let (mut child, mut r) =
            reader_of("printf 'one\\ntw'; sleep 0.05; printf 'o\\nthree'; sleep 0.05");
        let mut line = Vec::new();
        for want in ["one\n", "two\n", "three"] {
            line.clear();
            r.read_line(&mut line, 1 << 20).unwrap();
            assert_eq!(String::from_utf8_lossy(&line), want);
        }
        line.clear();
        assert_eq!(r.read_line(&mut line, 1 << 20).unwrap(), 0);
        child.wait().unwrap();
    }

    #[test]
    fn a_line_stops_at_the_limit() {
        let (mut child, mut r) = reader_of("printf 'abcdefgh\\n'");
        let mut line = Vec::new();
        assert_eq!(r.read_line(&mut line, 5).unwrap(), 5);
        assert_eq!(line, b"abcde");
        line.clear();
        r.read_line(&mut line, 100).unwrap();
        assert_eq!(line, b"fgh\n");
        child.wait().unwrap();
    }
}
