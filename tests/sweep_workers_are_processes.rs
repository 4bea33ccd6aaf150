//! A local sweep with more than one worker runs each in a process of its own (Mesa rasterizes a
//! process's frames one at a time): the results are those of one worker; a worker killed in a
//! run fails that run alone, named, and a resume redoes it; a signal to the sweep alone reaches
//! its workers; and a process's next sweep is served by the same, idle workers.

mod common;

use std::collections::BTreeSet;
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

fn spec(dir: &Path, runs: usize, duration: f64) -> std::path::PathBuf {
    let p = dir.join(format!("spec-{runs}-{duration}.toml"));
    std::fs::write(
        &p,
        format!("repeats = {runs}\n[base]\nduration = {duration}\nimages = false\n[axes]\nyaw_target = [0.8]\n"),
    )
    .unwrap();
    p
}

/// The processes that started a run of the sweep in `dir`, by its `attempts/` files; and how
/// many attempts have not ended.
fn attempts(dir: &Path) -> (BTreeSet<u32>, usize) {
    let mut pids = BTreeSet::new();
    let mut open = 0;
    for e in std::fs::read_dir(dir.join("attempts"))
        .into_iter()
        .flatten()
    {
        let text = std::fs::read_to_string(e.unwrap().path()).unwrap_or_default();
        for line in text.lines() {
            if let Some(pid) = line.strip_prefix("started on this machine, process ") {
                pids.insert(pid.parse().unwrap());
                open += 1;
            } else if line.starts_with("ended ") {
                open -= 1;
            }
        }
    }
    (pids, open)
}

/// Polls `check` until it gives a value, for at most `within` (`None` after).
fn poll_for<T>(within: Duration, mut check: impl FnMut() -> Option<T>) -> Option<T> {
    let start = Instant::now();
    loop {
        if let Some(v) = check() {
            return Some(v);
        }
        if start.elapsed() > within {
            return None;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// As [`poll_for`]; the test fails, saying `what`, if nothing comes within `within`.
fn poll<T>(what: &str, within: Duration, check: impl FnMut() -> Option<T>) -> T {
    poll_for(within, check).unwrap_or_else(|| panic!("{what}: not within {within:?}"))
}

/// Waits (at most a minute) until `ready` holds for the sweep in `dir`.
fn wait_for(dir: &Path, ready: impl Fn(&BTreeSet<u32>, usize) -> bool) -> BTreeSet<u32> {
    poll("the sweep's attempts", Duration::from_secs(60), || {
        let (pids, open) = attempts(dir);
        ready(&pids, open).then_some(pids)
    })
}

/// Sends `signal` (`-KILL`, …) to `target` (a pid, or `-PGID` for a process group).
fn send(signal: &str, target: &str) {
    let sent = Command::new("kill")
        .args([signal, "--", target])
        .status()
        .unwrap();
    assert!(sent.success(), "kill {signal} {target}");
}

fn start(spec: &Path, out: &Path) -> std::process::Child {
    start_with(spec, out, "2", false)
}

/// `floatsim sweep SPEC --jobs JOBS --out OUT`, in a process group of its own if `group` (as a
/// terminal's foreground job is).
fn start_with(spec: &Path, out: &Path, jobs: &str, group: bool) -> std::process::Child {
    use std::os::unix::process::CommandExt;
    let mut c = Command::new(env!("CARGO_BIN_EXE_floatsim"));
    c.args(["sweep", spec.to_str().unwrap(), "--jobs", jobs, "--out"])
        .arg(out)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped());
    if group {
        c.process_group(0);
    }
    c.spawn().unwrap()
}

/// Its output, once it ends: within two minutes, else the test fails.
fn finish(mut sweep: std::process::Child) -> std::process::Output {
    if poll_for(Duration::from_secs(120), || sweep.try_wait().unwrap()).is_none() {
        sweep.kill().unwrap();
        panic!("the sweep did not end: {:?}", sweep.wait_with_output());
    }
    sweep.wait_with_output().unwrap()
}

fn alive(pid: u32) -> bool {
    Path::new(&format!("/proc/{pid}")).exists()
}

#[test]
fn two_jobs_run_in_two_worker_processes_with_the_results_of_one() {
    let tmp = common::tempdir();
    let spec = spec(tmp.path(), 4, 0.3);
    let (one, two) = (tmp.path().join("one"), tmp.path().join("two"));
    let alone = start_with(&spec, &one, "1", false);
    let itself = alone.id();
    let o = finish(alone);
    assert!(o.status.success(), "{}", common::stderr(&o));
    assert_eq!(
        attempts(&one).0,
        BTreeSet::from([itself]),
        "--jobs 1 runs in the sweep's process"
    );
    let sweep = start(&spec, &two);
    let parent = sweep.id();
    let o = finish(sweep);
    assert!(o.status.success(), "{}", common::stderr(&o));
    let (workers, open) = attempts(&two);
    assert_eq!(open, 0);
    assert_eq!(workers.len(), 2, "two worker processes: {workers:?}");
    assert!(
        !workers.contains(&parent),
        "not the sweep's own process {parent}"
    );
    for run in std::fs::read_dir(one.join("runs")).unwrap() {
        let name = run.unwrap().file_name();
        for file in ["summary.json", "timeseries.csv", "config.toml"] {
            assert_eq!(
                std::fs::read(one.join("runs").join(&name).join(file)).unwrap(),
                std::fs::read(two.join("runs").join(&name).join(file)).unwrap(),
                "{name:?}/{file}"
            );
        }
    }
}

#[test]
fn a_worker_killed_in_a_run_fails_that_run_alone_and_a_resume_redoes_it() {
    let tmp = common::tempdir();
    // Runs long enough that the worker is killed in one, not between two.
    let spec = spec(tmp.path(), 4, 8.0);
    let out = tmp.path().join("sweep");
    let sweep = start(&spec, &out);
    let workers = wait_for(&out, |pids, open| pids.len() == 2 && open == 2);
    let victim = *workers.first().unwrap();
    send("-KILL", &victim.to_string());
    let o = finish(sweep);
    let err = common::stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(
        err.contains(&format!(
            "its sweep worker process {victim} ended while running it (signal: 9 (SIGKILL))"
        )),
        "{err}"
    );
    assert!(err.contains("1 of 4 runs failed"), "{err}");
    let failed: Vec<_> = std::fs::read_dir(out.join("failed")).unwrap().collect();
    assert_eq!(failed.len(), 1);
    let status = common::floatsim(&["sweep", "status", out.to_str().unwrap()]);
    assert!(
        common::stdout(&status).starts_with("4 runs: 3 done, 1 failed, 0 missing"),
        "{}",
        common::stdout(&status)
    );
    // The other worker went on with the sweep; a new one took the killed one's place.
    let (after, _) = attempts(&out);
    assert!(after.len() >= 3, "{after:?}");
    let o = finish(start(&spec, &out));
    assert!(o.status.success(), "{}", common::stderr(&o));
    assert!(
        common::stdout(&o).contains("4 runs: 4 done (3 were complete already)"),
        "{}",
        common::stdout(&o)
    );
}

/// Whom a test's signal reaches.
#[derive(Clone, Copy, PartialEq)]
enum Signalled {
    /// The sweep's process alone (`kill PID`, a CI runner's timeout).
    Sweep,
    /// The sweep and its workers (a terminal's Ctrl-C, `scancel`): each gets it, and the
    /// workers get it again from the sweep.
    Group,
    /// None: the sweep is killed outright (`kill -9`, the OOM killer).
    SweepKilled,
}

/// A sweep of two runs far longer than the test waits, signalled once both are under way: only
/// the signal, however it reaches them, ends its workers' runs. The files of both runs are
/// complete and say so; no worker is left; the sweep's output.
fn interrupted(how: Signalled) -> std::process::Output {
    let tmp = common::tempdir();
    let spec = spec(tmp.path(), 2, 600.0);
    let out = tmp.path().join("sweep");
    let sweep = start_with(&spec, &out, "2", how == Signalled::Group);
    let parent = sweep.id();
    let workers = wait_for(&out, |pids, open| pids.len() == 2 && open == 2);
    // Both runs under way: their directories made.
    let runs = poll("both run directories", Duration::from_secs(60), || {
        let runs: Vec<_> = std::fs::read_dir(out.join("runs"))
            .into_iter()
            .flatten()
            .map(|e| e.unwrap().path())
            .filter(|p| p.join("config.toml").exists())
            .collect();
        (runs.len() == 2).then_some(runs)
    });
    let (signal, target) = match how {
        Signalled::Sweep => ("-TERM", parent.to_string()),
        Signalled::Group => ("-INT", format!("-{parent}")),
        Signalled::SweepKilled => ("-KILL", parent.to_string()),
    };
    send(signal, &target);
    let o = finish(sweep);
    // The workers end by themselves once their sweep is gone: within a minute, not 600 s.
    poll(
        &format!("the end of workers {workers:?}"),
        Duration::from_secs(60),
        || (!workers.iter().any(|&p| alive(p))).then_some(()),
    );
    for run in &runs {
        let s = common::summary(run);
        assert_eq!(s["interrupted"], true, "{}", run.display());
        assert!(!run.join(".floatsim-run").exists(), "{}", run.display());
    }
    assert!(!out.join("failed").exists(), "no run failed");
    o
}

/// The sweep's output says it was interrupted by `signal`, once (its workers are quiet), and
/// its exit status is 128 + `number`.
fn said_once(o: &std::process::Output, signal: &str, number: i32) {
    let err = common::stderr(o);
    assert_eq!(o.status.code(), Some(128 + number), "{err}");
    assert!(
        err.contains(&format!("sweep interrupted by {signal}")),
        "{err}"
    );
    assert_eq!(err.matches("received").count(), 1, "{err}");
}

#[test]
fn a_signal_to_the_sweep_alone_is_passed_on_to_its_workers() {
    said_once(&interrupted(Signalled::Sweep), "SIGTERM", 15);
}

#[test]
fn a_signal_to_the_sweep_and_its_workers_at_once_finishes_every_runs_files() {
    // Each worker gets it twice (from the terminal and from the sweep): still not a quit.
    said_once(&interrupted(Signalled::Group), "SIGINT", 2);
}

#[test]
fn workers_of_a_killed_sweep_finish_their_runs_files_and_end() {
    let o = interrupted(Signalled::SweepKilled);
    assert_eq!(o.status.code(), None, "killed by a signal");
}

/// Runs a sweep of `runs` short runs into `out` on two worker processes of this test's
/// process; the processes that ran it.
fn swept_here(tmp: &Path, out: &Path, runs: usize) -> BTreeSet<u32> {
    use floatsim::sweep::engine::{self, RunOutcome, Workers};
    let exe = Path::new(env!("CARGO_BIN_EXE_floatsim"));
    let path = spec(tmp, runs, 0.2);
    let text = std::fs::read_to_string(&path).unwrap();
    let sweep = floatsim::sweep::spec::Sweep::parse(&text, &path).unwrap();
    let plan = engine::prepare(&sweep, &text, out, 1).unwrap();
    let never = std::sync::atomic::AtomicBool::new(false);
    let outcomes =
        engine::run_local(out, &plan, 2, Workers::Processes(exe), &never, &|_, _| {}).unwrap();
    assert_eq!(outcomes.len(), runs);
    assert!(
        outcomes.iter().all(|(_, o)| *o == RunOutcome::Done),
        "{outcomes:?}"
    );
    attempts(out).0
}

// One test, since the idle workers are the test process's.
#[test]
fn the_next_sweep_of_a_process_is_served_by_its_idle_workers_or_new_ones_if_they_died() {
    let tmp = common::tempdir();
    // Enough runs that each of the two threads takes some, however late it starts.
    let first = swept_here(tmp.path(), &tmp.path().join("first"), 6);
    assert_eq!(first.len(), 2, "{first:?}");
    assert!(first.iter().all(|&p| alive(p)), "idle, not ended");
    let second = swept_here(tmp.path(), &tmp.path().join("second"), 6);
    assert_eq!(first, second, "the second sweep's workers are the first's");
    // Idle workers that died (the OOM killer, a stray kill) are passed over, no run failed.
    for pid in &second {
        send("-KILL", &pid.to_string());
    }
    let third = swept_here(tmp.path(), &tmp.path().join("third"), 4);
    assert!(!third.is_empty());
    assert!(third.is_disjoint(&second), "{third:?} against {second:?}");
}
