//! A local pool of sweep workers: every incomplete run of a plan on `jobs` workers, threads of
//! this process or worker processes ([`crate::sweep::worker_process`]), in plan order, then
//! the runs another process held; interrupts passed on to the worker processes.

use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Mutex;

use crate::sweep::engine::{
    claim_incomplete, record_failure, run_entry, Plan, PlanEntry, RunOutcome, SweepError,
};
use crate::sweep::worker_process::{Answer, WorkerProcess};

/// Where a local sweep's workers run.
#[derive(Debug, Clone, Copy)]
pub enum Workers<'a> {
    /// Threads of this process.
    Threads,
    /// Processes of the floatsim binary at this path, one per worker
    /// ([`worker_process`](crate::sweep::worker_process)): no frame waits for another's.
    Processes(&'a Path),
}

/// One worker's way of running an entry: in this thread, or in its worker process (taken on
/// its first run, and again after one ends mid-run).
enum Runner<'a> {
    Thread,
    Process {
        exe: &'a Path,
        build: &'a str,
        live: &'a Mutex<Vec<u32>>,
        interrupt: &'a AtomicBool,
        worker: Option<WorkerProcess>,
    },
}

impl Runner<'_> {
    fn run(
        &mut self,
        dir: &Path,
        e: &PlanEntry,
        interrupt: &AtomicBool,
        wait: bool,
    ) -> Result<RunOutcome, SweepError> {
        let Runner::Process {
            exe,
            build,
            live,
            worker,
            ..
        } = self
        else {
            return run_entry(dir, e, interrupt, wait);
        };
        // A worker that ended before it began the run (idle between sweeps, killed), or that
        // was interrupted alone (its interrupt stays set), is replaced once.
        let mut replaced = false;
        loop {
            if interrupt.load(Ordering::SeqCst) {
                return Ok(RunOutcome::Interrupted);
            }
            if worker.is_none() {
                // A replacement is new: an idle one could be the next to have died.
                let w = if replaced {
                    WorkerProcess::start(exe)?
                } else {
                    WorkerProcess::take(exe)?
                };
                lock(live).push(w.pid());
                *worker = Some(w);
            }
            let answered = worker
                .as_mut()
                .expect("taken above")
                .run(dir, build, e, wait);
            let (ended, began) = match answered {
                Ok(Answer::Outcome(RunOutcome::Interrupted))
                    if !interrupt.load(Ordering::SeqCst) =>
                {
                    release(worker, live);
                    if replaced {
                        return Ok(RunOutcome::Interrupted);
                    }
                    replaced = true;
                    continue;
                }
                Ok(Answer::Outcome(outcome)) => return Ok(outcome),
                Ok(Answer::Ended { began }) => (release(worker, live).expect("taken above"), began),
                Err(err) => {
                    release(worker, live);
                    return Err(err);
                }
            };
            let pid = ended.pid();
            let how = ended.end();
            if !began {
                if interrupt.load(Ordering::SeqCst) {
                    return Ok(RunOutcome::Interrupted);
                }
                if replaced {
                    return Err(SweepError::Worker(format!(
                        "sweep worker processes end before they begin a run: process {pid} ended ({how}) before run {}",
                        e.index
                    )));
                }
                replaced = true;
                continue;
            }
            // It began the run, and its claim went with it: the run failed, unless another
            // process (a resume, an array task) has claimed it since.
            let _claim = match claim_incomplete(dir, e, interrupt, false)? {
                Ok(c) => c,
                Err(outcome) => return Ok(outcome),
            };
            let why = format!("its sweep worker process {pid} ended while running it ({how})");
            crate::sweep::attempts::ended(dir, e.index, "failed")?;
            record_failure(dir, e.index, &why)?;
            return Ok(RunOutcome::Failed(why));
        }
    }
}

/// Takes the worker process out of `worker` and out of the list of live ones, before it is
/// reaped or kept: a pid is never signalled once its process is gone (the pid could be
/// another's by then).
fn release(worker: &mut Option<WorkerProcess>, live: &Mutex<Vec<u32>>) -> Option<WorkerProcess> {
    let w = worker.take()?;
    lock(live).retain(|&p| p != w.pid());
    Some(w)
}

impl Drop for Runner<'_> {
    fn drop(&mut self) {
        if let Runner::Process {
            live,
            interrupt,
            worker,
            ..
        } = self
        {
            if let Some(w) = release(worker, live) {
                // An interrupted worker has its own interrupt set: it ends with this sweep.
                if !interrupt.load(Ordering::SeqCst) {
                    w.give_back();
                }
            }
        }
    }
}

fn lock<T>(m: &Mutex<T>) -> std::sync::MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|p| p.into_inner())
}

/// Runs every incomplete run of the plan in `dir` on `jobs` workers (each run single-threaded,
/// so results depend neither on `jobs` nor on `workers`); `progress(finished, total)` after
/// each run. With [`Workers::Processes`], `interrupt` is forwarded to the worker processes.
pub fn run_local(
    dir: &Path,
    plan: &Plan,
    jobs: usize,
    workers: Workers,
    interrupt: &AtomicBool,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<Vec<(usize, RunOutcome)>, SweepError> {
    let next = Mutex::new(0usize);
    let deferred: Mutex<Vec<usize>> = Mutex::new(Vec::new());
    let results = Mutex::new(Vec::new());
    let first_error: Mutex<Option<SweepError>> = Mutex::new(None);
    let finished = Mutex::new(0usize);
    let live: Mutex<Vec<u32>> = Mutex::new(Vec::new());
    let count = jobs.max(1).min(plan.runs.len().max(1));
    let working = Working {
        left: Mutex::new(count),
        gone: std::sync::Condvar::new(),
    };
    std::thread::scope(|s| {
        if let Workers::Processes(_) = workers {
            s.spawn(|| forward_interrupt(interrupt, &live, &working));
        }
        let mut handles = Vec::new();
        for _ in 0..count {
            handles.push(s.spawn(|| {
                // Counted out however the thread ends, a panic included.
                let _leaving = Leaving(&working);
                let mut runner = match workers {
                    Workers::Threads => Runner::Thread,
                    Workers::Processes(exe) => Runner::Process {
                        exe,
                        build: &plan.build,
                        live: &live,
                        interrupt,
                        worker: None,
                    },
                };
                loop {
                    if interrupt.load(Ordering::SeqCst) {
                        break;
                    }
                    // The runs in order; then those another process held, waiting for each.
                    let (e, wait) = {
                        let mut n = lock(&next);
                        if let Some(e) = plan.runs.get(*n) {
                            *n += 1;
                            (e, false)
                        } else {
                            let held = lock(&deferred).pop();
                            match held {
                                Some(i) => (&plan.runs[i], true),
                                None => break,
                            }
                        }
                    };
                    match runner.run(dir, e, interrupt, wait) {
                        Ok(RunOutcome::Taken) => {
                            lock(&deferred).push(e.index);
                            continue;
                        }
                        Ok(o) => lock(&results).push((e.index, o)),
                        Err(err) => {
                            lock(&first_error).get_or_insert(err);
                            break;
                        }
                    }
                    let done = {
                        let mut f = lock(&finished);
                        *f += 1;
                        *f
                    };
                    progress(done, plan.runs.len());
                }
            }));
        }
        // Joined here rather than at the scope's end, which waits only for their work: so that
        // their threads have ended, each handing on its GL contexts, when the sweep returns.
        for w in handles {
            if let Err(panic) = w.join() {
                std::panic::resume_unwind(panic);
            }
        }
    });
    if let Some(e) = first_error.into_inner().unwrap_or_else(|p| p.into_inner()) {
        return Err(e);
    }
    let mut r = results.into_inner().unwrap_or_else(|p| p.into_inner());
    r.sort_by_key(|(i, _)| *i);
    Ok(r)
}

/// How many of a sweep's worker threads are left, and a wake-up when one leaves.
struct Working {
    left: Mutex<usize>,
    gone: std::sync::Condvar,
}

/// A worker thread counted out of [`Working`] when it ends (after its runner, declared later,
/// is dropped: its worker process given back or ended).
struct Leaving<'a>(&'a Working);

impl Drop for Leaving<'_> {
    fn drop(&mut self) {
        *lock(&self.0.left) -= 1;
        self.0.gone.notify_all();
    }
}

/// Until no worker thread is left: once `interrupt` is set, interrupts each worker process
/// once. Woken when the last thread leaves, so that a sweep does not wait for its next look.
fn forward_interrupt(interrupt: &AtomicBool, live: &Mutex<Vec<u32>>, working: &Working) {
    let mut sent: Vec<u32> = Vec::new();
    let mut left = lock(&working.left);
    while *left > 0 {
        if interrupt.load(Ordering::SeqCst) {
            for &pid in lock(live).iter() {
                if !sent.contains(&pid) {
                    crate::sweep::worker_process::interrupt(pid);
                    sent.push(pid);
                }
            }
        }
        left = working
            .gone
            .wait_timeout(left, std::time::Duration::from_millis(20))
            .unwrap_or_else(|p| p.into_inner())
            .0;
    }
}
