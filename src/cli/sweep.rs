//! `floatsim sweep`: many runs from one spec, on a local pool of workers or as a Slurm job
//! array; `run-one`, `status` and `merge` for the Slurm side and for resuming.

use std::path::{Path, PathBuf};
use std::sync::atomic::Ordering;

use anyhow::{bail, Context, Result};

use floatsim::sweep::engine::{self, Plan, RunOutcome};
use floatsim::sweep::merge::merge;
use floatsim::sweep::slurm::{self, SlurmOptions};
use floatsim::sweep::spec::Sweep;

#[derive(Debug, clap::Args)]
#[command(args_conflicts_with_subcommands = true)]
pub struct Args {
    #[command(subcommand)]
    command: Option<SweepCommand>,
    #[command(flatten)]
    start: Option<Start>,
}

#[derive(Debug, clap::Args)]
struct Start {
    /// The sweep spec (TOML): [base] a run config, [axes] lists or { from, to, steps } ranges of
    /// run parameters, [sampling] mode = "grid" | "random" (samples, seed), repeats = seeds.
    spec: PathBuf,
    /// The sweep directory: new, or one of the same spec to resume; default: runs/sweep-NNN.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Worker threads of the local pool (each run single-threaded); default: the cores.
    #[arg(long, value_parser = clap::value_parser!(u16).range(1..))]
    jobs: Option<u16>,
    /// Submit a Slurm job array instead of running here.
    #[arg(long)]
    slurm: bool,
    /// With --slurm: the partition.
    #[arg(long, requires = "slurm")]
    partition: Option<String>,
    /// With --slurm: the time limit of an array task (Slurm's format).
    #[arg(long, requires = "slurm")]
    time: Option<String>,
    /// With --slurm: runs per array task.
    #[arg(long, requires = "slurm", default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..))]
    array_chunk: u32,
    /// With --slurm: print the sbatch script, submit nothing.
    #[arg(long, requires = "slurm")]
    dry_run: bool,
    /// With --slurm: wait for the array to end (sbatch --wait), then merge.
    #[arg(long, requires = "slurm", conflicts_with = "dry_run")]
    wait: bool,
}

#[derive(Debug, clap::Subcommand)]
enum SweepCommand {
    /// Run array task INDEX of a sweep directory (what each Slurm task calls).
    RunOne {
        /// The sweep directory.
        dir: PathBuf,
        /// The array task ($SLURM_ARRAY_TASK_ID).
        #[arg(long)]
        index: usize,
    },
    /// Count the done, failed and missing runs of a sweep directory.
    Status {
        /// The sweep directory.
        dir: PathBuf,
    },
    /// Build sweep.csv, sweep.json and sweep.html from a sweep directory's runs.
    Merge {
        /// The sweep directory.
        dir: PathBuf,
    },
}

pub fn run(a: Args) -> Result<()> {
    match (a.command, a.start) {
        (Some(SweepCommand::RunOne { dir, index }), _) => {
            super::install_interrupt();
            for (i, outcome) in engine::run_task(&dir, index, &super::INTERRUPT)? {
                super::outln!("run {i}: {}", describe(&outcome));
            }
            Ok(())
        }
        (Some(SweepCommand::Status { dir }), _) => {
            super::outln!("{}", engine::status(&dir)?);
            Ok(())
        }
        (Some(SweepCommand::Merge { dir }), _) => {
            let s = merge(&dir)?;
            super::outln!("{}", dir.join("sweep.html").display());
            super::outln!("{s}");
            Ok(())
        }
        (None, Some(start)) => start_sweep(start),
        (None, None) => bail!(
            "give a sweep spec (floatsim sweep SPEC.toml) or a subcommand (run-one, status, merge)"
        ),
    }
}

fn describe(o: &RunOutcome) -> String {
    match o {
        RunOutcome::Skipped => "complete already, skipped".into(),
        RunOutcome::Done => "done".into(),
        RunOutcome::Interrupted => "interrupted".into(),
        RunOutcome::Failed(why) => format!("FAILED: {why}"),
        RunOutcome::Taken => "being run by another process".into(),
    }
}

fn next_free() -> PathBuf {
    (1..)
        .map(|n| Path::new("runs").join(format!("sweep-{n:03}")))
        .find(|p| !p.exists())
        .expect("a free name")
}

fn start_sweep(a: Start) -> Result<()> {
    let text = floatsim::input::read_text(&a.spec, "sweep spec", floatsim::input::CONFIG_BYTES)?;
    let sweep = Sweep::parse(&text, &a.spec)?;
    let options = SlurmOptions {
        partition: a.partition.clone(),
        time: a.time.clone(),
    };
    slurm::check(&options).map_err(anyhow::Error::msg)?;
    let out = std::path::absolute(a.out.clone().unwrap_or_else(next_free))?;
    // The script first: a value it cannot carry is refused before anything is written.
    let script = if a.slurm {
        let exe =
            std::env::current_exe().context("finding the floatsim binary for the array tasks")?;
        let planned = Plan::of(&sweep, a.array_chunk as usize);
        Some(slurm::script(&out, &exe, &planned, &options).map_err(anyhow::Error::msg)?)
    } else {
        None
    };
    let fresh = !out.join("plan.json").exists();
    let plan = engine::prepare(&sweep, &text, &out, a.array_chunk as usize)?;
    if let Some(script) = script {
        let submission = Submission {
            dir: &out,
            spec: &a.spec,
            script,
            fresh,
        };
        return submit(&submission, &plan, a.dry_run, a.wait);
    }
    super::install_interrupt();
    let jobs = a
        .jobs
        .map(usize::from)
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(2, |n| n.get()));
    // Labelled before it is shown, so no first frame is left behind (see `queued_bar`).
    let bar = indicatif::ProgressBar::with_draw_target(
        Some(plan.runs.len() as u64),
        indicatif::ProgressDrawTarget::hidden(),
    );
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "{prefix:>8} [{bar:30}] {pos}/{len} runs  {elapsed} wall, ETA {eta}",
        )
        .expect("valid template")
        .progress_chars("=> "),
    );
    bar.set_prefix("sweep");
    bar.set_draw_target(indicatif::ProgressDrawTarget::stderr());
    let start = std::time::Instant::now();
    let outcomes = engine::run_local(&out, &plan, jobs, &super::INTERRUPT, &|done, _| {
        bar.set_position(done as u64)
    })?;
    bar.finish_and_clear();
    let wall = start.elapsed().as_secs_f64();
    let status = merge(&out)?;
    super::outln!("{}", out.display());
    super::outln!(
        "{} runs: {} done ({} were complete already), {} failed, {} missing; {wall:.1} s on {jobs} workers; results: {}",
        status.total,
        status.done,
        outcomes
            .iter()
            .filter(|(_, o)| *o == RunOutcome::Skipped)
            .count(),
        status.failed,
        status.missing,
        out.join("sweep.html").display()
    );
    for (i, o) in &outcomes {
        if let RunOutcome::Failed(why) = o {
            super::warnln!("floatsim: run {i} failed: {why}");
        }
    }
    if super::INTERRUPT.load(Ordering::SeqCst) {
        return super::interrupted_sweep(&out);
    }
    if status.failed > 0 {
        bail!(
            "{} of {} runs failed (failed/<index>.txt in {})",
            status.failed,
            status.total,
            out.display()
        );
    }
    Ok(())
}

/// A sweep directory being submitted: what a failed submission leaves depends on whether
/// this command made it.
struct Submission<'a> {
    dir: &'a Path,
    spec: &'a Path,
    script: String,
    /// Made by this command (not a resume).
    fresh: bool,
}

impl Submission<'_> {
    /// Why the submission failed, and what is left: nothing when this command made the
    /// directory (no run has started), else the directory as it was, resumable.
    fn failed(&self, why: String) -> anyhow::Error {
        if self.fresh && floatsim::sweep::engine::discard_unstarted(self.dir).is_ok() {
            anyhow::anyhow!(
                "{why}; nothing was submitted, and nothing is left in {}",
                self.dir.display()
            )
        } else {
            anyhow::anyhow!(
                "{why}; nothing was submitted: {} is as it was, and resumable with floatsim sweep {} --slurm --out {}",
                self.dir.display(),
                self.spec.display(),
                self.dir.display()
            )
        }
    }
}

fn submit(s: &Submission, plan: &Plan, dry_run: bool, wait: bool) -> Result<()> {
    let dir = s.dir;
    if dry_run {
        super::outln!("{}", s.script);
        return Ok(());
    }
    let path = dir.join("sweep.sbatch");
    std::fs::create_dir_all(dir.join("slurm")).map_err(|e| {
        s.failed(format!(
            "cannot create '{}': {e}",
            dir.join("slurm").display()
        ))
    })?;
    floatsim::report::atomic::write_atomic(&path, s.script.as_bytes())
        .map_err(|e| s.failed(e.to_string()))?;
    let mut cmd = std::process::Command::new("sbatch");
    cmd.arg("--parsable");
    if wait {
        cmd.arg("--wait");
    }
    let o = cmd.arg(&path).output().map_err(|e| {
        s.failed(if e.kind() == std::io::ErrorKind::NotFound {
            "sbatch is not on PATH: is Slurm installed and this a submit host?".to_string()
        } else {
            format!("cannot run sbatch: {e}")
        })
    })?;
    if !o.status.success() && String::from_utf8_lossy(&o.stdout).trim().is_empty() {
        return Err(s.failed(format!(
            "sbatch failed ({}): {}",
            o.status,
            String::from_utf8_lossy(&o.stderr).trim()
        )));
    }
    let job = String::from_utf8_lossy(&o.stdout).trim().to_string();
    super::outln!(
        "submitted job array {job}: {} tasks of {} runs ({} runs)",
        plan.chunks(),
        plan.chunk,
        plan.runs.len()
    );
    if wait {
        let s = merge(dir)?;
        super::outln!(
            "{} runs: {} done, {} failed, {} missing; results: {}",
            s.total,
            s.done,
            s.failed,
            s.missing,
            dir.join("sweep.html").display()
        );
        if !o.status.success() {
            bail!(
                "job array {job} ended with {} ({s}): floatsim sweep status {} names the runs; submitting again runs only those",
                o.status,
                dir.display()
            );
        }
    } else {
        super::outln!(
            "then: floatsim sweep status {0}; floatsim sweep merge {0}",
            dir.display()
        );
    }
    Ok(())
}
