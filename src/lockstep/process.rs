//! LockstepClient: a controller process driven over the lockstep protocol, with a deadline
//! on every reply.

use std::io::Write;
use std::process::{Child, ChildStdin, Command, Stdio};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use crate::control::command_source::{TickInput, TickRecord};
use crate::control::error::ControlError;
use crate::control::user::{CommandClient, JointCommand};
use crate::lockstep::message::{end, parse_reply, write_tick, Hello, HelloReply};
use crate::lockstep::reply_reader::ReplyReader;
use crate::timing::{DurationHistogram, TickStats};

/// The longest reply line read [bytes]: a command of nv numbers is a few kB.
const MAX_LINE: usize = 1 << 20;
/// How much of an offending line a message quotes [chars].
const QUOTED: usize = 200;
/// The handshake gets at least this long (an interpreter's start-up).
const HANDSHAKE: Duration = Duration::from_secs(10);

/// Why a controller process could not be started.
#[derive(Debug, thiserror::Error)]
pub enum LockstepError {
    /// The deadline is not a positive number of seconds.
    #[error(
        "controller_deadline {0}: the deadline must be a positive number of seconds (at most 3600)"
    )]
    Deadline(f64),
    /// The command is empty.
    #[error("controller_exec: the command is empty")]
    Empty,
    /// The shell could not be started.
    #[error("cannot start the controller `{command}`: {source}")]
    Spawn {
        /// The command line.
        command: String,
        /// The OS error.
        source: std::io::Error,
    },
    /// The handshake failed (the message says how).
    #[error("the controller `{command}` {message}")]
    Handshake {
        /// The command line.
        command: String,
        /// What went wrong.
        message: String,
    },
}

/// Ends a client that overruns its deadline: the run's thread reads and writes the pipes
/// directly (no hop through other threads on the round trip) and arms this watchdog, which
/// looks every [`WATCH_EVERY`] and kills the process once it is late (so a blocked read or
/// write returns).
struct Watchdog {
    epoch: Instant,
    /// When the armed wait began [ns since `epoch`], 0 when disarmed.
    armed_at_ns: AtomicU64,
    /// How long it may last [ns].
    allowed_ns: AtomicU64,
    fired: AtomicBool,
    done: AtomicBool,
}

/// How often the watchdog looks: the deadline's resolution.
const WATCH_EVERY: Duration = Duration::from_millis(5);

impl Watchdog {
    fn arm(&self, allowed: Duration) {
        self.allowed_ns
            .store(allowed.as_nanos() as u64, Ordering::Relaxed);
        let now = self.epoch.elapsed().as_nanos() as u64;
        self.armed_at_ns.store(now.max(1), Ordering::Release);
    }

    fn disarm(&self) {
        self.armed_at_ns.store(0, Ordering::Release);
    }

    fn watch(&self, child: &Mutex<Child>) {
        while !self.done.load(Ordering::Acquire) {
            std::thread::sleep(WATCH_EVERY);
            let at = self.armed_at_ns.load(Ordering::Acquire);
            let now = self.epoch.elapsed().as_nanos() as u64;
            if at != 0 && now.saturating_sub(at) > self.allowed_ns.load(Ordering::Relaxed) {
                self.fired.store(true, Ordering::Release);
                if let Ok(mut c) = child.lock() {
                    let _ = c.kill();
                }
                return;
            }
        }
    }
}

/// A controller process in lockstep with the run.
pub struct LockstepClient {
    command: String,
    child: Arc<Mutex<Child>>,
    stdin: Option<std::io::BufWriter<ChildStdin>>,
    stdout: ReplyReader,
    watchdog: Arc<Watchdog>,
    deadline: Duration,
    images: bool,
    /// The time of the last frame sent [s].
    image_sent: Option<f64>,
    tick: u64,
    buffer: Vec<u8>,
    line: Vec<u8>,
    trips: DurationHistogram,
    last_t: f64,
    ended: bool,
}

impl LockstepClient {
    /// Starts `command` (through `sh -c`, so quoting works as in a shell) and makes the
    /// handshake with `hello`; every reply must come within `deadline_s` seconds.
    pub fn start(command: &str, hello: &Hello, deadline_s: f64) -> Result<Self, LockstepError> {
        if !(deadline_s.is_finite() && deadline_s > 0.0 && deadline_s <= 3600.0) {
            return Err(LockstepError::Deadline(deadline_s));
        }
        if command.trim().is_empty() {
            return Err(LockstepError::Empty);
        }
        let mut child = Command::new("sh")
            .arg("-c")
            .arg(format!("exec {command}"))
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::inherit())
            .spawn()
            .map_err(|source| LockstepError::Spawn {
                command: command.into(),
                source,
            })?;
        let stdin = child.stdin.take().expect("piped");
        let stdout = child.stdout.take().expect("piped");
        let stdout = match ReplyReader::new(stdout) {
            Ok(r) => r,
            Err(source) => {
                let _ = child.kill();
                return Err(LockstepError::Spawn {
                    command: command.into(),
                    source,
                });
            }
        };
        let child = Arc::new(Mutex::new(child));
        let watchdog = Arc::new(Watchdog {
            epoch: Instant::now(),
            armed_at_ns: AtomicU64::new(0),
            allowed_ns: AtomicU64::new(0),
            fired: AtomicBool::new(false),
            done: AtomicBool::new(false),
        });
        {
            let (w, c) = (watchdog.clone(), child.clone());
            std::thread::spawn(move || w.watch(&c));
        }
        let mut client = LockstepClient {
            command: command.into(),
            child,
            stdin: Some(std::io::BufWriter::with_capacity(1 << 16, stdin)),
            stdout,
            watchdog,
            deadline: Duration::from_secs_f64(deadline_s),
            images: false,
            image_sent: None,
            tick: 0,
            buffer: Vec::new(),
            line: Vec::new(),
            trips: DurationHistogram::default(),
            last_t: 0.0,
            ended: false,
        };
        let mut line = serde_json::to_vec(hello).expect("a Hello serializes");
        line.push(b'\n');
        let handshake = |message: String| LockstepError::Handshake {
            command: command.into(),
            message,
        };
        let reply = match client.exchange(&line, client.deadline.max(HANDSHAKE)) {
            Ok(reply) => reply,
            Err(why) => {
                client.stop();
                return Err(handshake(format!("{why} in the handshake")));
            }
        };
        match serde_json::from_str::<HelloReply>(&reply) {
            Ok(r) => client.images = r.images,
            Err(e) => {
                client.stop();
                return Err(handshake(format!(
                    "answered the handshake with a line that is not {{\"images\": true|false}} ({e}): {}",
                    quote(&reply)
                )));
            }
        }
        Ok(client)
    }

    /// Whether the client asked for the camera frames.
    pub fn images(&self) -> bool {
        self.images
    }

    /// Writes `message` and reads the reply line, within `wait`; or says what happened
    /// instead ("exited with status 3").
    fn exchange(&mut self, message: &[u8], wait: Duration) -> Result<String, String> {
        self.watchdog.arm(wait);
        let result = self.write_and_read(message);
        self.watchdog.disarm();
        if self.watchdog.fired.load(Ordering::Acquire) {
            self.stop();
            return Err(format!(
                "sent nothing within the deadline of {} s (it was stopped; --controller-deadline S allows more)",
                wait.as_secs_f64()
            ));
        }
        match result {
            Ok(Some(line)) => Ok(line),
            Ok(None) => Err(self.exit_reason()),
            Err(why) => Err(why),
        }
    }

    /// The reply line (None at the end of the output or a closed pipe), or why it is not one.
    fn write_and_read(&mut self, message: &[u8]) -> Result<Option<String>, String> {
        let Some(stdin) = &mut self.stdin else {
            return Ok(None);
        };
        if stdin
            .write_all(message)
            .and_then(|_| stdin.flush())
            .is_err()
        {
            return Ok(None);
        }
        self.line.clear();
        match self.stdout.read_line(&mut self.line, MAX_LINE) {
            Ok(0) | Err(_) => return Ok(None),
            Ok(_) => {}
        }
        if self.line.last() == Some(&b'\n') {
            self.line.pop();
        } else if self.line.len() >= MAX_LINE {
            return Err(format!("sent a line longer than {MAX_LINE} bytes"));
        }
        match std::str::from_utf8(&self.line) {
            Ok(s) => Ok(Some(s.to_string())),
            Err(_) => Err(format!(
                "sent a line that is not UTF-8: {}",
                quote(&String::from_utf8_lossy(&self.line))
            )),
        }
    }

    /// How the process ended, once its output has closed.
    fn exit_reason(&mut self) -> String {
        let started = Instant::now();
        loop {
            let status = self.child.lock().ok().map(|mut c| c.try_wait());
            match status {
                Some(Ok(Some(status))) => {
                    self.ended = true;
                    use std::os::unix::process::ExitStatusExt;
                    return match (status.code(), status.signal()) {
                        (Some(127), _) => {
                            "exited with status 127 (the shell found no such command)".into()
                        }
                        (Some(code), _) => format!("exited with status {code}"),
                        (None, Some(signal)) => format!("was killed by signal {signal}"),
                        _ => format!("ended ({status})"),
                    };
                }
                Some(Ok(None)) if started.elapsed() < self.deadline => {
                    std::thread::sleep(Duration::from_millis(1))
                }
                _ => {
                    self.stop();
                    return "closed its standard output".into();
                }
            }
        }
    }

    /// Ends the process now.
    fn stop(&mut self) {
        self.stdin = None;
        if let Ok(mut c) = self.child.lock() {
            let _ = c.kill();
            let _ = c.wait();
        }
        self.watchdog.done.store(true, Ordering::Release);
        self.ended = true;
    }
}

/// At most [`QUOTED`] characters of `line`, in backquotes.
fn quote(line: &str) -> String {
    let mut q: String = line.chars().take(QUOTED).collect();
    if q.len() < line.len() {
        q.push('…');
    }
    format!("`{q}`")
}

impl CommandClient for LockstepClient {
    fn name(&self) -> String {
        format!("external controller `{}`", self.command)
    }

    fn reads_frames(&self) -> bool {
        self.images
    }

    fn command(
        &mut self,
        input: &TickInput<'_>,
        _record: &mut TickRecord,
    ) -> Result<JointCommand, ControlError> {
        let started = Instant::now();
        self.last_t = input.t;
        let image = self
            .images
            .then_some(input.frame)
            .flatten()
            .filter(|f| self.image_sent != Some(f.time));
        let mut line = std::mem::take(&mut self.buffer);
        write_tick(
            &mut line,
            self.tick,
            input,
            image.map(|f| (f.image.as_raw().len(), f.time)),
        );
        if let Some(f) = image {
            line.extend_from_slice(f.image.as_raw());
            self.image_sent = Some(f.time);
        }
        let fail = |why: String, tick: u64, command: &str| {
            ControlError::External(format!("the controller `{command}` {why} (tick {tick})"))
        };
        let exchanged = self.exchange(&line, self.deadline);
        self.buffer = line;
        let reply = exchanged.map_err(|why| fail(why, self.tick, &self.command))?;
        let command = parse_reply(&reply).map_err(|e| {
            fail(
                format!(
                    "sent a line that is not a command {{\"qdot\": [...]}} or {{\"q\": [...]}} ({e}): {}",
                    quote(&reply)
                ),
                self.tick,
                &self.command,
            )
        })?;
        self.trips.add(started.elapsed().as_secs_f64() * 1e6);
        self.tick += 1;
        Ok(command)
    }

    fn finish(&mut self) {
        if self.ended {
            return;
        }
        if let Some(stdin) = &mut self.stdin {
            let _ = stdin
                .write_all(&end(self.last_t))
                .and_then(|_| stdin.flush());
        }
        // Closing its standard input tells the client to exit.
        self.stdin = None;
        let started = Instant::now();
        while started.elapsed() < self.deadline {
            if let Some(Ok(Some(_))) = self.child.lock().ok().map(|mut c| c.try_wait()) {
                self.watchdog.done.store(true, Ordering::Release);
                self.ended = true;
                return;
            }
            std::thread::sleep(Duration::from_millis(1));
        }
        self.stop();
    }

    fn round_trips(&self) -> Option<TickStats> {
        Some(self.trips.stats())
    }
}

impl Drop for LockstepClient {
    fn drop(&mut self) {
        if !self.ended {
            self.stop();
        }
    }
}
