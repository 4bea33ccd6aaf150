//! `run`, `reproduce` and `sweep` as functions: the CLI's workflows on the floatsim crate, with
//! the GIL released while they run; each returns the directory it wrote.

use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;

use pyo3::prelude::*;
use pyo3::types::PyDict;

use floatsim::config::setup::Setup;
use floatsim::report::run_dir::RunDir;

use crate::{config_text, guard, scenario_of, ConfigError, RunError};

/// Runs from Python are not interrupted by a signal: Python owns SIGINT.
static NEVER: AtomicBool = AtomicBool::new(false);

/// What went wrong off the GIL, as the exception to raise.
enum Failure {
    Config(String),
    Run(String),
}

impl Failure {
    fn raise(self) -> PyErr {
        match self {
            Failure::Config(m) => ConfigError::new_err(m),
            Failure::Run(m) => RunError::new_err(m),
        }
    }
}

fn config(e: impl std::error::Error + 'static) -> Failure {
    Failure::Config(crate::words(&e))
}

fn run(e: impl std::error::Error + 'static) -> Failure {
    Failure::Run(crate::words(&e))
}

/// A run's preparation failed: its input (a config error) or its directory or client.
fn prepared(e: floatsim::runs::experiment::ExperimentError) -> Failure {
    match e {
        floatsim::runs::experiment::ExperimentError::Setup(e) => config(e),
        e => run(e),
    }
}

/// `floatsim run`: one run into `out` (new or empty; default runs/<stack>-NNN).
#[pyfunction]
#[pyo3(signature = (config=None, out=None, **kwargs))]
pub fn _run(
    py: Python<'_>,
    config: Option<&Bound<'_, PyDict>>,
    out: Option<PathBuf>,
    kwargs: Option<&Bound<'_, PyDict>>,
) -> PyResult<String> {
    guard(|| {
        let (scenario, _) = scenario_of(&config_text(config, kwargs)?)?;
        py.detach(move || -> Result<String, Failure> {
            // As the CLI: every check before a directory is made.
            let floatsim::runs::experiment::PreparedRun { setup, source, dir } =
                floatsim::runs::experiment::PreparedRun::new(scenario, out.as_deref())
                    .map_err(prepared)?;
            let outcome =
                floatsim::runs::experiment::run_setup_with(setup, source, &dir, &NEVER, |_| {})
                    .map_err(self::run)?;
            if let Some(why) = outcome.summary.failure() {
                return Err(Failure::Run(format!(
                    "{why} (files in {} are complete up to t = {} s)",
                    dir.path().display(),
                    outcome.summary.sim_time_s
                )));
            }
            Ok(dir.path().display().to_string())
        })
        .map_err(Failure::raise)
    })
}

/// `floatsim reproduce`: the six stacks on `threads` workers into `out`.
#[pyfunction]
#[pyo3(signature = (config=None, out=None, threads=None, **kwargs))]
pub fn _reproduce(
    py: Python<'_>,
    config: Option<&Bound<'_, PyDict>>,
    out: Option<PathBuf>,
    threads: Option<usize>,
    kwargs: Option<&Bound<'_, PyDict>>,
) -> PyResult<String> {
    guard(|| {
        let (scenario, keys) = scenario_of(&config_text(config, kwargs)?)?;
        if keys
            .iter()
            .any(|k| k == "stack" || k == "controller_exec" || k == "controller_deadline")
        {
            return Err(ConfigError::new_err("reproduce runs its six stacks (the paper's four and two with SCA); use `floatsim run --stack ...` for another one"));
        }
        if keys.iter().any(|k| k == "mjcf" || k == "scene") {
            return Err(ConfigError::new_err("reproduce runs the built-in scenes (free-floating, and feet-held for S_VS-CONT); use --controller-mjcf for a model-mismatch study, or `floatsim run --mjcf ... --stack ...` for one stack in another scene"));
        }
        if threads == Some(0) {
            return Err(ConfigError::new_err("threads must be at least 1"));
        }
        py.detach(move || -> Result<String, Failure> {
            use floatsim::runs::reproduce::{combined_summary, reproduce, scenarios, write_report};
            let runs = scenarios(&scenario);
            for (name, s) in &runs {
                Setup::new(s.clone()).map_err(|e| {
                    Failure::Config(format!(
                        "cannot set up {name} = {}: {}",
                        s.stack,
                        crate::words(&e)
                    ))
                })?;
            }
            let dir = match &out {
                Some(p) => RunDir::create(p),
                None => RunDir::next_free(Path::new("runs"), "reproduce"),
            }
            .map_err(self::run)?;
            let threads = threads
                .unwrap_or_else(|| std::thread::available_parallelism().map_or(2, |n| n.get()))
                .min(runs.len());
            let start = std::time::Instant::now();
            let done = reproduce(&runs, &dir, threads, &NEVER, &|_, _| {}).map_err(self::run)?;
            let wall = start.elapsed().as_secs_f64();
            dir.write("summary.json", combined_summary(&done).as_bytes())
                .map_err(self::run)?;
            write_report(&dir, &done, wall, threads).map_err(self::run)?;
            dir.release();
            let failed: Vec<String> = done
                .iter()
                .filter_map(|r| match &r.outcome {
                    Err(e) => Some(format!("{}: FAILED: {e}", r.name)),
                    Ok(o) => o.summary.failure().map(|why| format!("{}: {why}", r.name)),
                })
                .collect();
            if !failed.is_empty() {
                return Err(Failure::Run(format!(
                    "some runs failed ({}): {}",
                    dir.path().display(),
                    failed.join("; ")
                )));
            }
            Ok(dir.path().display().to_string())
        })
        .map_err(Failure::raise)
    })
}

/// `floatsim sweep SPEC --jobs N`: a spec file, or its TOML text, on a local pool into `out`
/// (new, or the same spec's directory to resume); merged.
#[pyfunction]
#[pyo3(signature = (spec_path=None, spec_text=None, out=None, jobs=None))]
pub fn _sweep(
    py: Python<'_>,
    spec_path: Option<PathBuf>,
    spec_text: Option<String>,
    out: Option<PathBuf>,
    jobs: Option<usize>,
) -> PyResult<String> {
    guard(|| {
        if jobs == Some(0) {
            return Err(ConfigError::new_err("jobs must be at least 1"));
        }
        py.detach(move || -> Result<String, Failure> {
            use floatsim::sweep::{engine, merge::merge, spec::Sweep};
            let (text, path) = match (spec_text, spec_path) {
                (Some(t), _) => (t, PathBuf::from("<sweep spec dict>")),
                (None, Some(p)) => (
                    floatsim::input::read_text(&p, "sweep spec", floatsim::input::CONFIG_BYTES)
                        .map_err(self::config)?,
                    p,
                ),
                (None, None) => {
                    return Err(Failure::Config(
                        "give a sweep spec: a path or a dict".into(),
                    ))
                }
            };
            let sweep = Sweep::parse(&text, &path).map_err(self::config)?;
            let out = out.unwrap_or_else(|| {
                (1..)
                    .map(|n| Path::new("runs").join(format!("sweep-{n:03}")))
                    .find(|p| !p.exists())
                    .expect("a free name")
            });
            let out = std::path::absolute(out).map_err(self::run)?;
            let plan = engine::prepare(&sweep, &text, &out, 1).map_err(self::config)?;
            let jobs =
                jobs.unwrap_or_else(|| std::thread::available_parallelism().map_or(2, |n| n.get()));
            engine::run_local(
                &out,
                &plan,
                jobs,
                engine::Workers::Threads,
                &NEVER,
                &|_, _| {},
            )
            .map_err(self::run)?;
            let status = merge(&out).map_err(self::run)?;
            if status.failed > 0 {
                return Err(Failure::Run(format!(
                    "{} of {} runs failed (failed/<index>.txt in {})",
                    status.failed,
                    status.total,
                    out.display()
                )));
            }
            Ok(out.display().to_string())
        })
        .map_err(Failure::raise)
    })
}
