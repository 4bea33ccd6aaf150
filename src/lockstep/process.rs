//! LockstepClient: a controller process driven over the lockstep protocol, with a deadline
//! on every reply.

use std::io::{BufRead, BufReader, Read, Write};
use std::process::{Child, ChildStdin, Command, Stdio};
use std::sync::mpsc::{channel, Receiver, RecvTimeoutError, Sender};
use std::time::{Duration, Instant};

use crate::control::command_source::{TickInput, TickRecord};
use crate::control::error::ControlError;
use crate::control::user::{CommandClient, JointCommand};
use crate::lockstep::message::{end, parse_reply, write_tick, Hello, HelloReply};
use crate::sim::timing::{DurationHistogram, TickStats};

/// The longest reply line read [bytes]: a command of nv numbers is a few kB.
const MAX_LINE: u64 = 1 << 20;
/// How much of an offending line a message quotes [chars].
const QUOTED: usize = 200;
/// The handshake gets at least this long (an interpreter's start-up).
const HANDSHAKE: Duration = Duration::from_secs(10);

/// Why a controller process could not be started.
#[derive(Debug, thiserror::Error)]
pub enum LockstepError {
    /// The deadline is not a positive number of seconds.
    #[error("--controller-deadline {0}: the deadline must be a positive number of seconds (at most 3600)")]
    Deadline(f64),
    /// The command is empty.
    #[error("--controller-exec: the command is empty")]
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

/// A line the client wrote, or the end of its output.
type Line = Option<Result<String, String>>;

/// A controller process in lockstep with the run.
pub struct LockstepClient {
    command: String,
    child: Child,
    /// Messages to write, in order, by the writer thread (a client that stops reading must not
    /// block the run past its deadline).
    to_client: Option<Sender<Vec<u8>>>,
    from_client: Receiver<Line>,
    deadline: Duration,
    images: bool,
    /// The time of the last frame sent [s].
    image_sent: Option<f64>,
    tick: u64,
    buffer: Vec<u8>,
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
        let (to_client, outbox) = channel::<Vec<u8>>();
        std::thread::spawn(move || write_all(stdin, outbox));
        let (inbox, from_client) = channel::<Line>();
        std::thread::spawn(move || read_lines(stdout, inbox));
        let mut client = LockstepClient {
            command: command.into(),
            child,
            to_client: Some(to_client),
            from_client,
            deadline: Duration::from_secs_f64(deadline_s),
            images: false,
            image_sent: None,
            tick: 0,
            buffer: Vec::new(),
            trips: DurationHistogram::default(),
            last_t: 0.0,
            ended: false,
        };
        let mut line = serde_json::to_vec(hello).expect("a Hello serializes");
        line.push(b'\n');
        client.send(line);
        let wait = client.deadline.max(HANDSHAKE);
        let handshake = |message: String| LockstepError::Handshake {
            command: command.into(),
            message,
        };
        let reply = match client.receive(wait) {
            Ok(line) => line,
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

    fn send(&mut self, message: Vec<u8>) {
        if let Some(tx) = &self.to_client {
            // A closed channel means the writer met a closed pipe: the reply's EOF says why.
            let _ = tx.send(message);
        }
    }

    /// The next line, within `wait`; or what happened instead, said as "… at …" continues it.
    fn receive(&mut self, wait: Duration) -> Result<String, String> {
        match self.from_client.recv_timeout(wait) {
            Ok(Some(Ok(line))) => Ok(line),
            Ok(Some(Err(why))) => Err(why),
            Ok(None) | Err(RecvTimeoutError::Disconnected) => Err(self.exit_reason()),
            Err(RecvTimeoutError::Timeout) => {
                self.stop();
                Err(format!(
                    "sent nothing within the deadline of {} s (it was stopped; --controller-deadline S allows more)",
                    wait.as_secs_f64()
                ))
            }
        }
    }

    /// How the process ended, once its output has closed.
    fn exit_reason(&mut self) -> String {
        let started = Instant::now();
        loop {
            match self.child.try_wait() {
                Ok(Some(status)) => {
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
                Ok(None) if started.elapsed() < self.deadline => {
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
        self.to_client = None;
        let _ = self.child.kill();
        let _ = self.child.wait();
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

/// The writer thread: each message in order, flushed; ends at the first error (a closed pipe)
/// or when the channel closes, which closes the client's standard input.
fn write_all(stdin: ChildStdin, outbox: Receiver<Vec<u8>>) {
    let mut stdin = std::io::BufWriter::with_capacity(1 << 16, stdin);
    for message in outbox {
        if stdin.write_all(&message).and_then(|_| stdin.flush()).is_err() {
            return;
        }
    }
}

/// The reader thread: each line (without its newline), a line too long or not UTF-8 as an
/// error, then None at the end of the output.
fn read_lines(stdout: std::process::ChildStdout, inbox: Sender<Line>) {
    let mut reader = BufReader::new(stdout);
    let mut line = Vec::new();
    loop {
        line.clear();
        let read = (&mut reader).take(MAX_LINE).read_until(b'\n', &mut line);
        let message = match read {
            Ok(0) | Err(_) => None,
            Ok(_) if line.last() != Some(&b'\n') && line.len() as u64 >= MAX_LINE => Some(Err(
                format!("sent a line longer than {MAX_LINE} bytes"),
            )),
            Ok(_) => {
                if line.last() == Some(&b'\n') {
                    line.pop();
                }
                Some(match String::from_utf8(line.clone()) {
                    Ok(s) => Ok(s),
                    Err(_) => Err(format!(
                        "sent a line that is not UTF-8: {}",
                        quote(&String::from_utf8_lossy(&line))
                    )),
                })
            }
        };
        let last = message.is_none();
        if inbox.send(message).is_err() || last {
            return;
        }
    }
}

impl CommandClient for LockstepClient {
    fn name(&self) -> String {
        format!("external controller `{}`", self.command)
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
        self.send(line);
        let fail = |why: String, tick: u64, command: &str| {
            ControlError::External(format!("the controller `{command}` {why} (tick {tick})"))
        };
        let reply = self
            .receive(self.deadline)
            .map_err(|why| fail(why, self.tick, &self.command))?;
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
        self.send(end(self.last_t));
        // Closing the channel ends the writer, which closes the client's standard input.
        self.to_client = None;
        let started = Instant::now();
        while started.elapsed() < self.deadline {
            if let Ok(Some(_)) = self.child.try_wait() {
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
