//! A sweep directory and the engines that fill it: `plan.json` (every run's index, name,
//! parameters, effective config and its hash), `runs/<name>/` (one run directory each) and
//! `failed/<index>.txt`. A run is complete when its summary is complete and its config has the
//! planned hash, so any engine, any number of times, only runs what is missing.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Mutex;

use serde::{Deserialize, Serialize};

use crate::report::atomic::write_atomic;
use crate::report::provenance::build_id;
use crate::report::run_dir::RunDir;
use crate::report::summary::Summary;
use crate::sim::experiment::run_experiment;
use crate::sim::scenario::Scenario;
use crate::sweep::spec::{config_hash, Sweep};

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
}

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

fn dir_error(path: &Path, message: impl Into<String>) -> SweepError {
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

    /// Reads `dir/plan.json`.
    pub fn read(dir: &Path) -> Result<Self, SweepError> {
        let path = dir.join("plan.json");
        let text = std::fs::read_to_string(&path)
            .map_err(|e| dir_error(&path, format!("{e}: not a sweep directory")))?;
        serde_json::from_str(&text).map_err(|e| dir_error(&path, e.to_string()))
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

/// The summary of run `e` of the sweep in `dir` if its files are complete: its summary is
/// complete (not interrupted, not stopped early), its config has the planned hash and its
/// timing is written.
fn complete_summary(dir: &Path, e: &PlanEntry) -> Option<Summary> {
    let run = dir.join("runs").join(&e.name);
    let text = std::fs::read_to_string(run.join("summary.json")).ok()?;
    let summary: Summary = serde_json::from_str(&text).ok()?;
    let config = std::fs::read_to_string(run.join("config.toml")).ok()?;
    (!summary.interrupted
        && summary.stopped_early.is_none()
        && config_hash(&config) == e.hash
        && run.join("timing.json").exists())
    .then_some(summary)
}

/// Where run `e` of the sweep in `dir` stands.
pub fn run_state(dir: &Path, e: &PlanEntry) -> RunState {
    if let Some(summary) = complete_summary(dir, e) {
        return match summary.failure() {
            Some(why) => RunState::FailedComplete(Box::new(summary), why),
            None => RunState::Done(Box::new(summary)),
        };
    }
    match std::fs::read_to_string(dir.join("failed").join(format!("{}.txt", e.index))) {
        Ok(why) => RunState::Failed(why.trim().to_string()),
        Err(_) => RunState::Missing,
    }
}

/// Whether run `e` of the sweep in `dir` needs no other attempt.
pub fn is_complete(dir: &Path, e: &PlanEntry) -> bool {
    run_state(dir, e).is_complete()
}

/// Counts what `dir` holds.
pub fn status(dir: &Path) -> Result<Status, SweepError> {
    let plan = Plan::read(dir)?;
    let mut s = Status {
        total: plan.runs.len(),
        ..Status::default()
    };
    for e in &plan.runs {
        match run_state(dir, e) {
            RunState::Done(_) => s.done += 1,
            RunState::FailedComplete(..) | RunState::Failed(_) => s.failed += 1,
            RunState::Missing => s.missing += 1,
        }
    }
    Ok(s)
}

/// What one run did.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum RunOutcome {
    /// Already complete: skipped.
    Skipped,
    /// Run now, complete.
    Done,
    /// Stopped by a signal: to be run again.
    Interrupted,
    /// Failed, with the message (also in `failed/<index>.txt`).
    Failed(String),
}

/// Runs entry `e` into `dir/runs/<name>` unless it is complete; an incomplete directory of an
/// earlier attempt is replaced.
pub fn run_entry(
    dir: &Path,
    e: &PlanEntry,
    interrupt: &AtomicBool,
) -> Result<RunOutcome, SweepError> {
    if is_complete(dir, e) {
        return Ok(RunOutcome::Skipped);
    }
    crate::sweep::attempts::started(dir, e.index)?;
    let run = dir.join("runs").join(&e.name);
    if run.exists() {
        std::fs::remove_dir_all(&run).map_err(|err| dir_error(&run, err.to_string()))?;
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
        RunOutcome::Interrupted => "interrupted",
        RunOutcome::Failed(_) => "failed",
    };
    crate::sweep::attempts::ended(dir, e.index, how)?;
    match &outcome {
        RunOutcome::Failed(why) => {
            std::fs::create_dir_all(dir.join("failed"))
                .map_err(|err| dir_error(dir, err.to_string()))?;
            write_atomic(&failed, format!("{why}\n").as_bytes())?;
        }
        RunOutcome::Done => {
            let _ = std::fs::remove_file(&failed);
        }
        _ => {}
    }
    Ok(outcome)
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
        out.push((e.index, run_entry(dir, e, interrupt)?));
    }
    Ok(out)
}

/// Runs every incomplete run of the plan in `dir` on `jobs` worker threads (each run single-
/// threaded, so results do not depend on `jobs`); `progress(finished, total)` after each run.
pub fn run_local(
    dir: &Path,
    plan: &Plan,
    jobs: usize,
    interrupt: &AtomicBool,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<Vec<(usize, RunOutcome)>, SweepError> {
    let next = Mutex::new(0usize);
    let results = Mutex::new(Vec::new());
    let first_error: Mutex<Option<SweepError>> = Mutex::new(None);
    let finished = Mutex::new(0usize);
    std::thread::scope(|s| {
        for _ in 0..jobs.max(1).min(plan.runs.len().max(1)) {
            s.spawn(|| loop {
                if interrupt.load(Ordering::SeqCst) {
                    break;
                }
                let i = {
                    let mut n = next.lock().unwrap_or_else(|p| p.into_inner());
                    let i = *n;
                    *n += 1;
                    i
                };
                let Some(e) = plan.runs.get(i) else { break };
                match run_entry(dir, e, interrupt) {
                    Ok(o) => results
                        .lock()
                        .unwrap_or_else(|p| p.into_inner())
                        .push((e.index, o)),
                    Err(err) => {
                        first_error
                            .lock()
                            .unwrap_or_else(|p| p.into_inner())
                            .get_or_insert(err);
                        break;
                    }
                }
                let done = {
                    let mut f = finished.lock().unwrap_or_else(|p| p.into_inner());
                    *f += 1;
                    *f
                };
                progress(done, plan.runs.len());
            });
        }
    });
    if let Some(e) = first_error.into_inner().unwrap_or_else(|p| p.into_inner()) {
        return Err(e);
    }
    let mut r = results.into_inner().unwrap_or_else(|p| p.into_inner());
    r.sort_by_key(|(i, _)| *i);
    Ok(r)
}
