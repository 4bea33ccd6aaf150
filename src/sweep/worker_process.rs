//! A local sweep's worker in a process of its own (`floatsim sweep worker`), which runs the
//! plan entries its parent sends it one line at a time and answers each with its outcome.
//!
//! Why processes, not threads: Mesa's llvmpipe rasterizes for the whole process behind one
//! mutex, which `glReadPixels` takes, so two worker threads draw their frames one after the
//! other. Processes share no rasterizer. Each run stays single-threaded and deterministic, so
//! the results are the same bit for bit either way.
//!
//! The lines are JSON: a [`Request`] one way; `{"started":3}` once the run is claimed and its
//! attempt recorded, then `{"index":3,"outcome":"Done"}` or `{"error":"…"}` the other. A worker
//! that ends its sweep well waits, idle, for the next sweep of its parent (as a thread's GL
//! contexts do, see `mujoco::render`): its shaders are compiled and its libraries loaded. A
//! signal only asks a worker to finish its run's files (the terminal's Ctrl-C, `scancel`, the
//! sweep passing its own on: the same signal may come twice). A worker whose parent dies is
//! sent SIGINT (`PR_SET_PDEATHSIG`) and finishes its run's files too.

use std::io::{BufRead, BufReader, Write};
use std::os::unix::process::CommandExt;
use std::path::{Path, PathBuf};
use std::process::{Child, ChildStdin, ChildStdout, Command, Stdio};
use std::sync::atomic::AtomicBool;
use std::sync::{mpsc, Mutex, OnceLock};

use serde::{Deserialize, Serialize};

use crate::report::provenance::build_id;
use crate::sweep::engine::{run_entry_with, PlanEntry, RunOutcome, SweepError};

/// What the parent asks: run `entry` of the sweep in `dir` (absolute), waiting for its claim
/// if `wait`, as `build` (the plan's build, which the worker must be).
#[derive(Debug, Serialize, Deserialize)]
struct Request {
    dir: PathBuf,
    build: String,
    entry: PlanEntry,
    wait: bool,
}

/// What the worker answers.
#[derive(Debug, Serialize, Deserialize)]
#[serde(untagged)]
enum Reply {
    Started { started: usize },
    Outcome { index: usize, outcome: RunOutcome },
    Error { error: String },
}

fn send(output: &mut impl Write, reply: &Reply) -> std::io::Result<()> {
    let text = serde_json::to_string(reply).map_err(std::io::Error::other)?;
    writeln!(output, "{text}")?;
    output.flush()
}

/// The worker's side: reads requests from `input` until it closes, runs each with
/// [`run_entry_with`], answers on `output`. An error is answered, then ends the worker.
pub fn serve(
    interrupt: &AtomicBool,
    input: impl BufRead,
    mut output: impl Write,
) -> std::io::Result<()> {
    for line in input.lines() {
        let line = line?;
        let reply = match serde_json::from_str::<Request>(&line) {
            Err(err) => Reply::Error {
                error: format!("a sweep worker's request: {err}"),
            },
            Ok(r) if r.build != build_id() => Reply::Error {
                error: format!(
                    "'{}': planned by {}, but its worker process is {}",
                    r.dir.join("plan.json").display(),
                    r.build,
                    build_id()
                ),
            },
            Ok(r) => {
                let index = r.entry.index;
                // The parent learns that the run began: a worker that dies later failed it.
                let began = || {
                    let _ = send(&mut output, &Reply::Started { started: index });
                };
                match run_entry_with(&r.dir, &r.entry, interrupt, r.wait, began) {
                    Ok(outcome) => Reply::Outcome { index, outcome },
                    Err(err) => Reply::Error {
                        error: err.to_string(),
                    },
                }
            }
        };
        send(&mut output, &reply)?;
        if matches!(reply, Reply::Error { .. }) {
            break;
        }
    }
    Ok(())
}

/// Ties a worker to its parent `parent` (a pid): SIGINT when the parent ends, and an error if
/// it has ended already.
pub fn follow_parent(parent: u32) -> std::io::Result<()> {
    rustix::process::set_parent_process_death_signal(Some(rustix::process::Signal::INT))?;
    // Checked after it is set: a parent that died before would never send the signal.
    match rustix::process::getppid() {
        Some(p) if p.as_raw_nonzero().get() as u32 == parent => Ok(()),
        _ => Err(std::io::Error::other(format!(
            "the sweep process {parent} that started this worker has ended"
        ))),
    }
}

/// How a worker answered a run.
#[derive(Debug, PartialEq, Eq)]
pub enum Answer {
    /// What the run did.
    Outcome(RunOutcome),
    /// The worker ended without saying (a crash, a kill), after it `began` the run or before.
    Ended {
        /// It had claimed the run and recorded its attempt.
        began: bool,
    },
}

/// The parent's side of one worker process.
#[derive(Debug)]
pub struct WorkerProcess {
    exe: PathBuf,
    child: Child,
    to: Option<ChildStdin>,
    from: BufReader<ChildStdout>,
}

/// Idle workers, waiting for the next sweep of this process.
static IDLE: Mutex<Vec<WorkerProcess>> = Mutex::new(Vec::new());

impl WorkerProcess {
    /// An idle worker of `exe` (a floatsim binary) that still lives, else a new one.
    pub fn take(exe: &Path) -> Result<Self, SweepError> {
        loop {
            let idle = {
                let mut idle = IDLE.lock().unwrap_or_else(|p| p.into_inner());
                let at = idle.iter().position(|w| w.exe == exe);
                at.map(|i| idle.swap_remove(i))
            };
            let Some(mut w) = idle else {
                return Self::start(exe);
            };
            // One that died idle (the OOM killer, a stray kill) is reaped and passed over.
            if matches!(w.child.try_wait(), Ok(None)) {
                return Ok(w);
            }
        }
    }

    /// Keeps it for the next sweep, up to one per core; else ends it.
    pub fn give_back(self) {
        let mut idle = IDLE.lock().unwrap_or_else(|p| p.into_inner());
        if idle.len() < crate::cores::available().max(2) {
            idle.push(self);
        }
    }

    /// Ends every idle worker and waits for each (a command's end: none is left behind it).
    pub fn end_idle() {
        let idle = std::mem::take(&mut *IDLE.lock().unwrap_or_else(|p| p.into_inner()));
        for w in idle {
            w.end();
        }
    }

    /// A new worker of `exe`.
    pub fn start(exe: &Path) -> Result<Self, SweepError> {
        let mut command = Command::new(exe);
        command
            .arg0("floatsim")
            .args(["sweep", "worker", "--parent"])
            .arg(std::process::id().to_string())
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::inherit());
        let mut child = spawn_from_lasting_thread(command).map_err(|err| {
            SweepError::Worker(format!(
                "starting a sweep worker process ({}): {err}",
                exe.display()
            ))
        })?;
        let to = child.stdin.take();
        let from = BufReader::new(child.stdout.take().expect("piped stdout"));
        Ok(WorkerProcess {
            exe: exe.to_path_buf(),
            child,
            to,
            from,
        })
    }

    /// Its process id, for [`interrupt`].
    pub fn pid(&self) -> u32 {
        self.child.id()
    }

    /// Runs `e` of the sweep in `dir`, planned by `build`, in the worker.
    pub fn run(
        &mut self,
        dir: &Path,
        build: &str,
        e: &PlanEntry,
        wait: bool,
    ) -> Result<Answer, SweepError> {
        let request = Request {
            dir: std::path::absolute(dir).unwrap_or_else(|_| dir.to_path_buf()),
            build: build.to_string(),
            entry: e.clone(),
            wait,
        };
        let request = serde_json::to_string(&request).expect("a request serializes");
        let sent = match self.to.as_mut() {
            Some(to) => writeln!(to, "{request}").and_then(|()| to.flush()),
            None => Err(std::io::ErrorKind::BrokenPipe.into()),
        };
        if sent.is_err() {
            // Ended already; it may have answered an earlier line (read on), or not.
            self.to = None;
        }
        let mut began = false;
        loop {
            let mut line = String::new();
            match self.from.read_line(&mut line) {
                Ok(0) | Err(_) => return Ok(Answer::Ended { began }),
                Ok(_) => {}
            }
            match serde_json::from_str::<Reply>(&line) {
                Ok(Reply::Started { started }) if started == e.index && !began => began = true,
                Ok(Reply::Outcome { index, outcome }) if index == e.index => {
                    return Ok(Answer::Outcome(outcome))
                }
                Ok(Reply::Error { error }) => return Err(SweepError::Worker(error)),
                _ => {
                    return Err(SweepError::Worker(format!(
                        "sweep worker process {} answered run {} with '{}'",
                        self.pid(),
                        e.index,
                        line.trim_end()
                    )))
                }
            }
        }
    }

    /// Closes its input and waits for it to end; says how it ended.
    pub fn end(mut self) -> String {
        self.to = None;
        match self.child.wait() {
            Ok(status) => status.to_string(),
            Err(err) => format!("not known ({err})"),
        }
    }
}

impl Drop for WorkerProcess {
    fn drop(&mut self) {
        // Its input closed, the worker ends after its run, if any: reaped here, never left a
        // zombie.
        self.to = None;
        let _ = self.child.wait();
    }
}

/// Spawns `command` from a thread that lasts as long as the process: `PR_SET_PDEATHSIG` fires
/// when the thread that spawned a child ends, and an idle worker outlives its sweep's threads.
fn spawn_from_lasting_thread(command: Command) -> std::io::Result<Child> {
    type Order = (Command, mpsc::Sender<std::io::Result<Child>>);
    static SPAWNER: OnceLock<Mutex<mpsc::Sender<Order>>> = OnceLock::new();
    let spawner = SPAWNER.get_or_init(|| {
        let (orders, received) = mpsc::channel::<Order>();
        std::thread::Builder::new()
            .name("sweep worker spawner".into())
            .spawn(move || {
                for (mut command, reply) in received {
                    let _ = reply.send(command.spawn());
                }
            })
            .expect("a thread for spawning sweep workers");
        Mutex::new(orders)
    });
    let (reply, child) = mpsc::channel();
    spawner
        .lock()
        .unwrap_or_else(|p| p.into_inner())
        .send((command, reply))
        .map_err(|_| std::io::Error::other("the sweep worker spawner has ended"))?;
    child
        .recv()
        .map_err(|_| std::io::Error::other("the sweep worker spawner has ended"))?
}

/// This process's own binary for its workers: `/proc/self/exe`, which stays this build even when
/// the file it was started from is replaced or deleted during the sweep.
pub fn this_binary() -> std::io::Result<PathBuf> {
    let own = Path::new("/proc/self/exe");
    if own.exists() {
        Ok(own.to_path_buf())
    } else {
        std::env::current_exe()
    }
}

/// Sends SIGINT to worker process `pid`: its run stops at the next tick with complete files.
pub fn interrupt(pid: u32) {
    if let Some(pid) = rustix::process::Pid::from_raw(pid as i32) {
        let _ = rustix::process::kill_process(pid, rustix::process::Signal::INT);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn served(input: &str) -> String {
        let mut out = Vec::new();
        serve(&AtomicBool::new(false), input.as_bytes(), &mut out).unwrap();
        String::from_utf8(out).unwrap()
    }

    #[test]
    fn a_request_of_another_build_is_refused_naming_the_plan_and_ends_the_worker() {
        let entry = PlanEntry {
            index: 0,
            name: "run".into(),
            params: Default::default(),
            config: String::new(),
            hash: String::new(),
        };
        let request = serde_json::to_string(&Request {
            dir: "/nowhere/sweep".into(),
            build: "floatsim 0.0.0 (another)".into(),
            entry,
            wait: false,
        })
        .unwrap();
        let out = served(&format!("{request}\n{request}\n"));
        assert_eq!(
            out.lines().count(),
            1,
            "one answer, then the worker ends: {out}"
        );
        let reply: serde_json::Value = serde_json::from_str(&out).unwrap();
        let error = reply["error"].as_str().unwrap();
        assert!(
            error.contains("'/nowhere/sweep/plan.json': planned by floatsim 0.0.0 (another)"),
            "{error}"
        );
    }

    #[test]
    fn a_request_that_is_not_one_is_refused() {
        let out = served("{\"index\": 3}\n");
        let reply: serde_json::Value = serde_json::from_str(&out).unwrap();
        assert!(
            reply["error"]
                .as_str()
                .unwrap()
                .starts_with("a sweep worker's request: missing field"),
            "{out}"
        );
    }

    #[test]
    fn a_worker_whose_input_closes_ends_quietly() {
        assert_eq!(served(""), "");
    }
}
