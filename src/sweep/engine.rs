//! A sweep directory and the engines that fill it: `plan.json` (every run's index, name,
//! parameters, effective config and its hash), `runs/<name>/` (one run directory each) and
//! `failed/<index>.txt`. A run is complete when its summary is complete and its config has the
//! planned hash, so any engine, any number of times, only runs what is missing.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};

use serde::{Deserialize, Serialize};

use crate::config::scenario::Scenario;
use crate::report::atomic::write_atomic;
use crate::report::provenance::build_id;
use crate::report::run_dir::RunDir;
use crate::report::summary::Summary;
use crate::runs::experiment::run_experiment;
use crate::sweep::run_claim::{ClaimError, RunClaim};
use crate::sweep::spec::{config_hash, Sweep};

pub use crate::sweep::local_pool::{run_local, Workers};

/// Why a sweep cannot go on.
#[derive(Debug, thiserror::Error)]
pub enum SweepError {
    /// The spec.
    #[error(transparent)]
    Spec(#[from] crate::sweep::spec::SpecError),
    /// A file of the sweep directory.
    #[error("'{}': {message}", path.display())]
    Dir {
        /// The file or directory.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// Writing a file.
    #[error(transparent)]
    Write(#[from] crate::report::atomic::WriteError),
    /// A run directory.
    #[error(transparent)]
    RunDir(#[from] crate::report::run_dir::RunDirError),
    /// A file of the sweep directory refused as input (a pipe, too large).
    #[error(transparent)]
    Input(Box<crate::input::InputError>),
    /// A worker process of a local sweep (what it said, or why it could not be used).
    #[error("{0}")]
    Worker(String),
}

/// The largest `plan.json` [bytes]: room for the most runs a spec expands to.
pub const PLAN_BYTES: u64 = 512 << 20;

/// The largest file of a run that a sweep reads back (`summary.json`, `config.toml`,
/// `failed/<index>.txt`) [bytes].
pub const RUN_FILE_BYTES: u64 = crate::input::CONFIG_BYTES;

/// One planned run, as `plan.json` keeps it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PlanEntry {
    /// Index, from 0.
    pub index: usize,
    /// Directory under `runs/`.
    pub name: String,
    /// The swept values (and the seed with repeats).
    pub params: serde_json::Map<String, serde_json::Value>,
    /// The effective config (`config.toml` of the run).
    pub config: String,
    /// Its hash.
    pub hash: String,
}

/// `plan.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Plan {
    /// The floatsim build that planned it ([`build_id`]); every run of the sweep is made by it.
    #[serde(default)]
    pub build: String,
    /// The swept keys, in order.
    pub axes: Vec<String>,
    /// Runs per Slurm array task.
    pub chunk: usize,
    /// How the points were chosen: on a grid, or drawn at random (plotted as dots, not lines).
    #[serde(default, skip_serializing_if = "crate::sweep::spec::Mode::is_grid")]
    pub sampling: crate::sweep::spec::Mode,
    /// The runs.
    pub runs: Vec<PlanEntry>,
}

/// What a sweep directory holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
pub struct Status {
    /// Runs planned.
    pub total: usize,
    /// Complete.
    pub done: usize,
    /// Ended with an error (and not complete since).
    pub failed: usize,
    /// Neither.
    pub missing: usize,
}

impl std::fmt::Display for Status {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{} runs: {} done, {} failed, {} missing",
            self.total, self.done, self.failed, self.missing
        )
    }
}

pub(crate) fn dir_error(path: &Path, message: impl Into<String>) -> SweepError {
    SweepError::Dir {
        path: path.to_path_buf(),
        message: message.into(),
    }
}

impl Plan {
    /// The plan of `sweep`, `chunk` runs per array task.
    pub fn of(sweep: &Sweep, chunk: usize) -> Self {
        let mut axes: Vec<String> = sweep.axes.iter().map(|a| a.key.clone()).collect();
        if sweep.repeats > 1 {
            axes.push("seed".into());
        }
        Plan {
            build: build_id(),
            axes,
            chunk: chunk.max(1),
            sampling: sweep.sampling,
            runs: sweep
                .runs
                .iter()
                .map(|r| PlanEntry {
                    index: r.index,
                    name: r.name.clone(),
                    params: r
                        .params
                        .iter()
                        .map(|(k, v)| {
                            (
                                k.clone(),
                                serde_json::to_value(v).expect("a TOML value is JSON"),
                            )
                        })
                        .collect(),
                    config: r.scenario.to_toml(),
                    hash: r.hash.clone(),
                })
                .collect(),
        }
    }

    /// Reads `dir/plan.json`, as any input: within its budget, a regular file, and every run
    /// in it checked (its index, its name, its config's hash), since each names a path and a
    /// run to make.
    pub fn read(dir: &Path) -> Result<Self, SweepError> {
        let path = dir.join("plan.json");
        let text = match crate::input::read_text(&path, "sweep plan", PLAN_BYTES) {
            Ok(text) => text,
            Err(crate::input::InputError::Read { source, .. })
                if source.kind() == std::io::ErrorKind::NotFound =>
            {
                return Err(dir_error(&path, format!("{source}: not a sweep directory")))
            }
            Err(e) => return Err(SweepError::Input(Box::new(e))),
        };
        let plan: Plan =
            serde_json::from_str(&text).map_err(|e| dir_error(&path, e.to_string()))?;
        for (i, e) in plan.runs.iter().enumerate() {
            if e.index != i {
                return Err(dir_error(
                    &path,
                    format!(
                        "run {i} has index {}: plan.json must be as floatsim wrote it",
                        e.index
                    ),
                ));
            }
            crate::sweep::run_name::check(i, &e.name).map_err(|m| dir_error(&path, m))?;
            if config_hash(&e.config) != e.hash {
                return Err(dir_error(
                    &path,
                    format!(
                        "run {i} ({}): its config does not have its planned hash {} (the plan was edited): plan.json must be as floatsim wrote it; to run another config, sweep into a new --out",
                        e.name, e.hash
                    ),
                ));
            }
        }
        Ok(plan)
    }

    /// Reads `dir/plan.json` to run more of it: refused if another build planned it, since its
    /// table would then mix two programs' results.
    pub fn read_to_run(dir: &Path) -> Result<Self, SweepError> {
        let plan = Self::read(dir)?;
        plan.check_build(dir)?;
        Ok(plan)
    }

    fn check_build(&self, dir: &Path) -> Result<(), SweepError> {
        let here = build_id();
        if self.build != here {
            let was = if self.build.is_empty() {
                "an older floatsim that did not record its build".to_string()
            } else {
                self.build.clone()
            };
            return Err(dir_error(
                &dir.join("plan.json"),
                format!(
                    "planned by {was}, and this is {here}: its runs would mix the results of two builds in one table; finish the sweep with the build that planned it, or sweep into a new --out"
                ),
            ));
        }
        Ok(())
    }

    /// The number of Slurm array tasks.
    pub fn chunks(&self) -> usize {
        self.runs.len().div_ceil(self.chunk)
    }
}

/// Makes `out` the directory of `sweep` (new, or one made for the same plan before: a resume).
pub fn prepare(
    sweep: &Sweep,
    spec_text: &str,
    out: &Path,
    chunk: usize,
) -> Result<Plan, SweepError> {
    let plan = Plan::of(sweep, chunk);
    if out.join("plan.json").exists() {
        let old = Plan::read_to_run(out)?;
        if old.runs != plan.runs {
            return Err(dir_error(
                out,
                "holds another sweep (its plan.json differs from this spec's): choose a new --out",
            ));
        }
        if old.chunk != plan.chunk {
            // The runs are the same; only the array's shape changes.
            write_atomic(&out.join("plan.json"), plan_json(&plan).as_bytes())?;
        }
        return Ok(plan);
    }
    if out.exists() && std::fs::read_dir(out).map_or(true, |mut d| d.next().is_some()) {
        return Err(dir_error(
            out,
            "exists and is not a sweep directory: choose a new --out",
        ));
    }
    std::fs::create_dir_all(out.join("runs")).map_err(|e| dir_error(out, e.to_string()))?;
    write_atomic(&out.join("spec.toml"), spec_text.as_bytes())?;
    write_atomic(&out.join("plan.json"), plan_json(&plan).as_bytes())?;
    Ok(plan)
}

/// Removes a sweep directory that [`prepare`] made and no run has started in (a submission
/// that failed): its files, then it; a directory holding anything else is left as it is.
pub fn discard_unstarted(dir: &Path) -> std::io::Result<()> {
    let gone = |r: std::io::Result<()>| match r {
        Err(e) if e.kind() != std::io::ErrorKind::NotFound => Err(e),
        _ => Ok(()),
    };
    // `runs/` first: removing it fails, and so stops here, if a run has started.
    gone(std::fs::remove_dir(dir.join("runs")))?;
    for file in ["sweep.sbatch", "plan.json", "spec.toml"] {
        gone(std::fs::remove_file(dir.join(file)))?;
    }
    gone(std::fs::remove_dir(dir.join("slurm")))?;
    // The scripts of the submission that failed: no task of theirs ever ran.
    gone(std::fs::remove_dir_all(dir.join("sbatch")))?;
    std::fs::remove_dir(dir)
}

fn plan_json(plan: &Plan) -> String {
    serde_json::to_string_pretty(plan).expect("serializes") + "\n"
}

/// Where run `e` of a sweep stands, from its files alone.
#[derive(Debug, Clone, PartialEq)]
pub enum RunState {
    /// Complete and successful: its summary.
    Done(Box<Summary>),
    /// Complete (every file written, the planned config) but failed, such as a QP that failed
    /// at every tick: its summary and why. Runs are deterministic, so it is not run again.
    FailedComplete(Box<Summary>, String),
    /// Ended with an error before its files were complete (`failed/<index>.txt` says why):
    /// run again on resume.
    Failed(String),
    /// Not run, or not finished.
    Missing,
}

impl RunState {
    /// Its status word in `sweep.csv`: done, failed or missing.
    pub fn word(&self) -> &'static str {
        match self {
            RunState::Done(_) => "done",
            RunState::FailedComplete(..) | RunState::Failed(_) => "failed",
            RunState::Missing => "missing",
        }
    }

    /// Whether the run needs no other attempt (done, or failed with complete files).
    pub fn is_complete(&self) -> bool {
        matches!(self, RunState::Done(_) | RunState::FailedComplete(..))
    }
}

/// A file of a run, read as input: `None` if it does not exist; refused (a pipe, a directory,
/// too large, not text) with an error naming it, rather than waiting on it or reading it whole.
fn read_run_file(path: &Path) -> Result<Option<String>, SweepError> {
    match crate::input::read_text(path, "run file", RUN_FILE_BYTES) {
        Ok(text) => Ok(Some(text)),
        Err(crate::input::InputError::Read { source, .. })
            if source.kind() == std::io::ErrorKind::NotFound =>
        {
            Ok(None)
        }
        Err(e) => Err(SweepError::Input(Box::new(e))),
    }
}

/// The summary of run `e` of the sweep in `dir` if its files are complete: its summary is
/// complete (not interrupted, not stopped early), its config has the planned hash, its timing
/// is written and its claim is gone (which its run lets go only once every file is synced).
fn complete_summary(dir: &Path, e: &PlanEntry) -> Result<Option<Summary>, SweepError> {
    let run = dir.join("runs").join(&e.name);
    let Some(text) = read_run_file(&run.join("summary.json"))? else {
        return Ok(None);
    };
    let Ok(summary) = serde_json::from_str::<Summary>(&text) else {
        return Ok(None);
    };
    let Some(config) = read_run_file(&run.join("config.toml"))? else {
        return Ok(None);
    };
    Ok((!summary.interrupted
        && summary.stopped_early.is_none()
        && config_hash(&config) == e.hash
        && run.join("timing.json").is_file()
        && !crate::report::run_dir::claimed(&run))
    .then_some(summary))
}

/// Where run `e` of the sweep in `dir` stands; a file of it that is not one (a pipe, too
/// large) is an error naming it.
pub fn run_state(dir: &Path, e: &PlanEntry) -> Result<RunState, SweepError> {
    if let Some(summary) = complete_summary(dir, e)? {
        return Ok(match summary.failure() {
            Some(why) => RunState::FailedComplete(Box::new(summary), why),
            None => RunState::Done(Box::new(summary)),
        });
    }
    let failed = dir.join("failed").join(format!("{}.txt", e.index));
    Ok(match read_run_file(&failed)? {
        Some(why) => RunState::Failed(why.trim().to_string()),
        None => RunState::Missing,
    })
}

/// Whether run `e` of the sweep in `dir` needs no other attempt.
pub fn is_complete(dir: &Path, e: &PlanEntry) -> Result<bool, SweepError> {
    Ok(run_state(dir, e)?.is_complete())
}

/// Counts what `dir` holds.
pub fn status(dir: &Path) -> Result<Status, SweepError> {
    let plan = Plan::read(dir)?;
    let mut s = Status {
        total: plan.runs.len(),
        ..Status::default()
    };
    for e in &plan.runs {
        match run_state(dir, e)? {
            RunState::Done(_) => s.done += 1,
            RunState::FailedComplete(..) | RunState::Failed(_) => s.failed += 1,
            RunState::Missing => s.missing += 1,
        }
    }
    Ok(s)
}

/// What one run did.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub enum RunOutcome {
    /// Already complete: skipped.
    Skipped,
    /// Run now, complete.
    Done,
    /// Stopped by a signal: to be run again.
    Interrupted,
    /// Failed, with the message (also in `failed/<index>.txt`).
    Failed(String),
    /// Being run by another process, which holds its claim: left to it.
    Taken,
}

/// Runs entry `e` into `dir/runs/<name>` unless it is complete; an incomplete directory of an
/// earlier attempt is replaced. Only under the run's claim: a run another process holds is
/// [`RunOutcome::Taken`] (`wait` false) or waited for (`wait` true), then skipped if that
/// process completed it.
pub fn run_entry(
    dir: &Path,
    e: &PlanEntry,
    interrupt: &AtomicBool,
    wait: bool,
) -> Result<RunOutcome, SweepError> {
    run_entry_with(dir, e, interrupt, wait, || {})
}

/// As [`run_entry`], calling `started` once the run is claimed and its attempt recorded.
pub fn run_entry_with(
    dir: &Path,
    e: &PlanEntry,
    interrupt: &AtomicBool,
    wait: bool,
    started: impl FnOnce(),
) -> Result<RunOutcome, SweepError> {
    if is_complete(dir, e)? {
        return Ok(RunOutcome::Skipped);
    }
    let _claim = match claim_incomplete(dir, e, interrupt, wait)? {
        Ok(c) => c,
        Err(outcome) => return Ok(outcome),
    };
    crate::sweep::attempts::started(dir, e.index)?;
    started();
    let run = dir.join("runs").join(&e.name);
    if std::fs::symlink_metadata(&run).is_ok() {
        // Under the claim, an incomplete directory is an attempt that ended: no process
        // writes into it. A link is removed, never followed.
        let gone = if std::fs::symlink_metadata(&run).is_ok_and(|m| m.is_dir()) {
            std::fs::remove_dir_all(&run)
        } else {
            std::fs::remove_file(&run)
        };
        gone.map_err(|err| dir_error(&run, err.to_string()))?;
    }
    let failed = dir.join("failed").join(format!("{}.txt", e.index));
    let scenario = Scenario::from_toml(&e.config)
        .map_err(|m| dir_error(&dir.join("plan.json"), format!("run {}: {m}", e.index)))?;
    let run_dir = RunDir::create(&run)?;
    let outcome = match run_experiment(scenario, &run_dir, interrupt, |_| {}) {
        Ok(o) if o.summary.interrupted => RunOutcome::Interrupted,
        Ok(o) => match o.summary.failure().or(o.summary.stopped_early.clone()) {
            Some(why) => RunOutcome::Failed(why),
            None => RunOutcome::Done,
        },
        Err(err) => RunOutcome::Failed(err.to_string()),
    };
    let how = match &outcome {
        RunOutcome::Done | RunOutcome::Skipped => "done",
        // Not after a claim held: listed for the match only.
        RunOutcome::Interrupted | RunOutcome::Taken => "interrupted",
        RunOutcome::Failed(_) => "failed",
    };
    crate::sweep::attempts::ended(dir, e.index, how)?;
    match &outcome {
        RunOutcome::Failed(why) => record_failure(dir, e.index, why)?,
        RunOutcome::Done => {
            let _ = std::fs::remove_file(&failed);
        }
        _ => {}
    }
    Ok(outcome)
}

/// Claims run `e` (waiting while another process holds it if `wait`), then checks it is still
/// incomplete: the claim, or the outcome that ends the attempt here (another process holds
/// it, interrupted while waiting, completed by another process between the check and the
/// claim).
pub(crate) fn claim_incomplete(
    dir: &Path,
    e: &PlanEntry,
    interrupt: &AtomicBool,
    wait: bool,
) -> Result<Result<RunClaim, RunOutcome>, SweepError> {
    let claimed = if wait {
        RunClaim::claim(dir, e.index, interrupt)
    } else {
        RunClaim::try_claim(dir, e.index)
    };
    let claim = match claimed {
        Ok(c) => c,
        Err(ClaimError::Taken) => return Ok(Err(RunOutcome::Taken)),
        Err(ClaimError::Interrupted) => return Ok(Err(RunOutcome::Interrupted)),
        Err(ClaimError::Io(path, err)) => return Err(dir_error(&path, err.to_string())),
    };
    if is_complete(dir, e)? {
        return Ok(Err(RunOutcome::Skipped));
    }
    Ok(Ok(claim))
}

/// Writes why run `index` failed to `failed/<index>.txt`.
pub(crate) fn record_failure(dir: &Path, index: usize, why: &str) -> Result<(), SweepError> {
    std::fs::create_dir_all(dir.join("failed")).map_err(|err| dir_error(dir, err.to_string()))?;
    write_atomic(
        &dir.join("failed").join(format!("{index}.txt")),
        format!("{why}\n").as_bytes(),
    )?;
    Ok(())
}

/// Runs array task `task` of the plan in `dir` (runs `task·chunk` … `(task+1)·chunk − 1`), as
/// `floatsim sweep run-one` does under Slurm.
pub fn run_task(
    dir: &Path,
    task: usize,
    interrupt: &AtomicBool,
) -> Result<Vec<(usize, RunOutcome)>, SweepError> {
    let plan = Plan::read_to_run(dir)?;
    if task >= plan.chunks() {
        return Err(dir_error(
            &dir.join("plan.json"),
            format!(
                "--index {task}: the sweep has array tasks 0 to {}",
                plan.chunks().saturating_sub(1)
            ),
        ));
    }
    let mut out = Vec::new();
    for e in plan.runs.iter().skip(task * plan.chunk).take(plan.chunk) {
        if interrupt.load(Ordering::SeqCst) {
            break;
        }
        out.push((e.index, run_entry(dir, e, interrupt, true)?));
    }
    Ok(out)
}
