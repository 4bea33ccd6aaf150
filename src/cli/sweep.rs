//! `floatsim sweep`: many runs from one spec, on a local pool of workers or as a Slurm job
//! array; `run-one`, `status` and `merge` for the Slurm side and for resuming.

use std::path::{Path, PathBuf};
use std::sync::atomic::Ordering;

use anyhow::{bail, Context, Result};

use floatsim::sweep::arrays::{self, Limits};
use floatsim::sweep::engine::{self, Plan, RunOutcome, Workers};
use floatsim::sweep::merge::merge;
use floatsim::sweep::queue;
use floatsim::sweep::slurm::{self, SlurmOptions};
use floatsim::sweep::spec::Sweep;
use floatsim::sweep::worker_process;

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
    /// Workers of the local pool (each run single-threaded; more than one run in processes of
    /// their own); default: the cores.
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
    /// With --slurm: runs per array task (more if the tasks would pass MaxJobCount).
    #[arg(long, requires = "slurm", default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..))]
    array_chunk: u32,
    /// With --slurm: print the sbatch script of every array, submit nothing.
    #[arg(long, requires = "slurm")]
    dry_run: bool,
    /// With --slurm: wait for the arrays to end, then merge.
    #[arg(long, requires = "slurm", conflicts_with = "dry_run")]
    wait: bool,
    /// With --slurm: Slurm's MaxArraySize (array indices 0 to N − 1); default: from
    /// `scontrol show config`.
    #[arg(long, requires = "slurm", value_parser = clap::value_parser!(u64).range(2..))]
    max_array_size: Option<u64>,
    /// With --slurm: the most array tasks to submit (Slurm's MaxJobCount; less to leave room
    /// for other jobs); default: from `scontrol show config`.
    #[arg(long, requires = "slurm", value_parser = clap::value_parser!(u64).range(1..))]
    max_job_count: Option<u64>,
}

/// How a sweep's arrays are submitted (`sweep --slurm`, `sweep resubmit`).
#[derive(Debug, clap::Args)]
struct Submit {
    /// Print the sbatch script of every array, submit nothing.
    #[arg(long)]
    dry_run: bool,
    /// Wait for the arrays to end, then merge.
    #[arg(long, conflicts_with = "dry_run")]
    wait: bool,
    /// Slurm's MaxArraySize (array indices 0 to N − 1); default: from `scontrol show config`.
    #[arg(long, value_parser = clap::value_parser!(u64).range(2..))]
    max_array_size: Option<u64>,
    /// The most array tasks to submit (Slurm's MaxJobCount; less to leave room for other
    /// jobs); default: from `scontrol show config`.
    #[arg(long, value_parser = clap::value_parser!(u64).range(1..))]
    max_job_count: Option<u64>,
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
    /// A local sweep's worker process: runs the plan entries its parent sends on standard input.
    #[command(hide = true)]
    Worker {
        /// The sweep's process, whose end interrupts the worker.
        #[arg(long)]
        parent: u32,
    },
    /// Count the done, failed and missing runs of a sweep directory, and name the runs whose
    /// attempts were lost (and redone).
    Status {
        /// The sweep directory.
        dir: PathBuf,
    },
    /// Submit to Slurm only the array tasks of a sweep directory whose runs are not complete
    /// (after a lost node, a time limit, a cancelled array).
    Resubmit {
        /// The sweep directory.
        dir: PathBuf,
        /// The partition.
        #[arg(long)]
        partition: Option<String>,
        /// The time limit of an array task (Slurm's format).
        #[arg(long)]
        time: Option<String>,
        #[command(flatten)]
        submit: Submit,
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
        (Some(SweepCommand::Worker { parent }), _) => {
            super::install_worker_interrupt();
            worker_process::follow_parent(parent)?;
            worker_process::serve(
                &super::INTERRUPT,
                std::io::stdin().lock(),
                std::io::stdout().lock(),
            )?;
            Ok(())
        }
        (Some(SweepCommand::Status { dir }), _) => {
            super::outln!("{}", engine::status(&dir)?);
            let lost = lost(&dir)?;
            if !lost.is_empty() {
                super::outln!("{lost}");
            }
            Ok(())
        }
        (Some(SweepCommand::Resubmit {
            dir,
            partition,
            time,
            submit,
        }), _) => resubmit(&dir, SlurmOptions { partition, time }, &submit),
        (Some(SweepCommand::Merge { dir }), _) => {
            let s = merge(&dir)?;
            super::outln!("{}", dir.join("sweep.html").display());
            super::outln!("{s}");
            Ok(())
        }
        (None, Some(start)) => start_sweep(start),
        (None, None) => bail!(
            "give a sweep spec (floatsim sweep SPEC.toml) or a subcommand (run-one, status, resubmit, merge)"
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
    let submit = Submit {
        dry_run: a.dry_run,
        wait: a.wait,
        max_array_size: a.max_array_size,
        max_job_count: a.max_job_count,
    };
    let out = std::path::absolute(a.out.clone().unwrap_or_else(next_free))?;
    if a.slurm {
        let limits = limits(&submit)?;
        let chunk = limits.chunk(sweep.runs.len(), a.array_chunk as usize);
        // A script first: a value it cannot carry is refused before anything is written.
        let exe =
            std::env::current_exe().context("finding the floatsim binary for the array tasks")?;
        let planned = Plan::of(&sweep, chunk);
        let first = arrays::split(&[0], &limits);
        slurm::script(&out, &exe, &planned, &options, &first[0]).map_err(anyhow::Error::msg)?;
        let fresh = !out.join("plan.json").exists();
        let plan = engine::prepare(&sweep, &text, &out, chunk)?;
        let tasks: Vec<usize> = (0..plan.chunks()).collect();
        let made = Made {
            fresh,
            spec: &a.spec,
        };
        return submit_arrays(&out, &plan, &tasks, &options, &limits, &submit, Some(&made));
    }
    let plan = engine::prepare(&sweep, &text, &out, a.array_chunk as usize)?;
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
    // One worker in this process; more in processes of their own (see `worker_process`).
    let exe =
        worker_process::this_binary().context("finding the floatsim binary for the workers")?;
    let workers = if jobs > 1 {
        Workers::Processes(&exe)
    } else {
        Workers::Threads
    };
    let start = std::time::Instant::now();
    let outcomes = engine::run_local(&out, &plan, jobs, workers, &super::INTERRUPT, &|done, _| {
        bar.set_position(done as u64)
    });
    let wall = start.elapsed().as_secs_f64();
    worker_process::WorkerProcess::end_idle();
    bar.finish_and_clear();
    let outcomes = outcomes?;
    let status = merge(&out)?;
    super::outln!("{}", out.display());
    super::outln!(
        "{} runs: {} done ({} were complete already), {} failed, {} missing; {wall:.1} s on {jobs} {}; results: {}",
        status.total,
        status.done,
        outcomes
            .iter()
            .filter(|(_, o)| *o == RunOutcome::Skipped)
            .count(),
        status.failed,
        status.missing,
        if jobs > 1 { "worker processes" } else { "worker" },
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

/// The cluster's array limits: the flags, else `scontrol show config`, else Slurm's defaults
/// (said on stderr, since a sweep split for the wrong limits is refused at submission).
fn limits(a: &Submit) -> Result<Limits> {
    let read = || -> Result<Limits, String> {
        let o = std::process::Command::new("scontrol")
            .args(["show", "config"])
            .output()
            .map_err(|e| format!("running scontrol: {e}"))?;
        if !o.status.success() {
            let err = String::from_utf8_lossy(&o.stderr);
            return Err(format!(
                "scontrol show config: {}",
                err.trim().lines().last().unwrap_or_default()
            ));
        }
        Limits::from_show_config(&String::from_utf8_lossy(&o.stdout))
    };
    let mut limits = match (a.max_array_size, a.max_job_count) {
        (Some(_), Some(_)) => Limits::default(),
        _ => read().unwrap_or_else(|why| {
            let d = Limits::default();
            super::warnln!(
                "floatsim: the cluster's limits are unknown ({why}); using Slurm's defaults MaxArraySize = {}, MaxJobCount = {} (--max-array-size, --max-job-count set them)",
                d.max_array_size,
                d.max_job_count
            );
            d
        }),
    };
    if let Some(n) = a.max_array_size {
        limits.max_array_size = n as usize;
    }
    if let Some(n) = a.max_job_count {
        limits.max_job_count = n as usize;
    }
    limits.check().map_err(anyhow::Error::msg)?;
    Ok(limits)
}

/// The runs of `dir` whose attempts were lost, by `sweep status`.
fn lost(dir: &Path) -> Result<floatsim::sweep::attempts::Lost> {
    let plan = Plan::read(dir)?;
    Ok(floatsim::sweep::attempts::lost(dir, |i| {
        plan.runs
            .get(i)
            .is_some_and(|e| engine::is_complete(dir, e).unwrap_or(false))
    }))
}

/// Submits the array tasks of `dir` whose runs are not all complete.
fn resubmit(dir: &Path, options: SlurmOptions, a: &Submit) -> Result<()> {
    slurm::check(&options).map_err(anyhow::Error::msg)?;
    let dir = std::path::absolute(dir)?;
    let plan = Plan::read_to_run(&dir)?;
    if !a.dry_run {
        let queued = queue::queued(&queue::submitted(&dir)).map_err(anyhow::Error::msg)?;
        if !queued.is_empty() {
            bail!(
                "job arrays {} of {} are still queued or running: resubmitting now would run their runs twice; wait for them (squeue) or scancel them",
                queued.join(", "),
                dir.display()
            );
        }
    }
    let tasks: Vec<usize> = (0..plan.chunks())
        .filter(|&t| {
            plan.runs
                .iter()
                .skip(t * plan.chunk)
                .take(plan.chunk)
                .any(|e| !matches!(engine::is_complete(&dir, e), Ok(true)))
        })
        .collect();
    if tasks.is_empty() {
        super::outln!(
            "{}: every run is complete; nothing to resubmit",
            dir.display()
        );
        return Ok(());
    }
    let limits = limits(a)?;
    super::outln!(
        "{} of {} array tasks have runs that are not complete",
        tasks.len(),
        plan.chunks()
    );
    submit_arrays(&dir, &plan, &tasks, &options, &limits, a, None)
}

/// How a sweep directory being submitted came to be: what a failed first submission leaves
/// depends on whether this command made it.
struct Made<'a> {
    /// Made by this command (not a resume).
    fresh: bool,
    spec: &'a Path,
}

impl Made<'_> {
    /// Why the submission failed, and what is left: nothing when this command made the
    /// directory (no run has started), else the directory as it was, resumable.
    fn failed(&self, dir: &Path, why: String) -> anyhow::Error {
        if self.fresh && engine::discard_unstarted(dir).is_ok() {
            anyhow::anyhow!(
                "{why}; nothing was submitted, and nothing is left in {}",
                dir.display()
            )
        } else {
            anyhow::anyhow!(
                "{why}; nothing was submitted: {} is as it was, and resumable with floatsim sweep {} --slurm --out {}",
                dir.display(),
                self.spec.display(),
                dir.display()
            )
        }
    }
}

fn submit_arrays(
    dir: &Path,
    plan: &Plan,
    tasks: &[usize],
    options: &SlurmOptions,
    limits: &Limits,
    a: &Submit,
    made: Option<&Made>,
) -> Result<()> {
    let exe = std::env::current_exe().context("finding the floatsim binary for the array tasks")?;
    let arrays = arrays::split(tasks, limits);
    let count: usize = arrays.iter().map(|a| a.tasks()).sum();
    if count > limits.max_job_count {
        bail!(
            "{count} array tasks pass MaxJobCount = {}: give a larger --array-chunk",
            limits.max_job_count
        );
    }
    let scripts: Vec<String> = arrays
        .iter()
        .map(|array| slurm::script(dir, &exe, plan, options, array))
        .collect::<Result<_, String>>()
        .map_err(anyhow::Error::msg)?;
    if a.dry_run {
        for (k, (array, script)) in arrays.iter().zip(&scripts).enumerate() {
            super::outln!(
                "# array {} of {}: {} tasks, sweep tasks {} + index (MaxArraySize = {})",
                k + 1,
                arrays.len(),
                array.tasks(),
                array.offset,
                limits.max_array_size
            );
            super::outln!("{script}");
        }
        return Ok(());
    }
    std::fs::create_dir_all(dir.join("slurm"))?;
    let mut jobs = Vec::new();
    for (array, script) in arrays.iter().zip(&scripts) {
        match queue::sbatch(dir, array, script) {
            Ok(job) => jobs.push(job),
            Err(why) => {
                if let (Some(m), true) = (made, jobs.is_empty()) {
                    return Err(m.failed(dir, why));
                }
                let done = if jobs.is_empty() {
                    String::new()
                } else {
                    format!(
                        " (arrays {} were submitted; `floatsim sweep resubmit {}` submits the rest once they end)",
                        jobs.join(", "),
                        dir.display()
                    )
                };
                bail!("{why}{done}");
            }
        }
    }
    let plural = |n: usize, one: &str, many: &str| {
        if n == 1 {
            format!("1 {one}")
        } else {
            format!("{n} {many}")
        }
    };
    super::outln!(
        "submitted {} ({}): {}, {} each ({} in the sweep)",
        plural(jobs.len(), "job array", "job arrays"),
        jobs.join(", "),
        plural(count, "array task", "array tasks"),
        plural(plan.chunk, "run", "runs"),
        plural(plan.runs.len(), "run", "runs")
    );
    if !a.wait {
        super::outln!(
            "then: floatsim sweep status {0}; floatsim sweep merge {0}",
            dir.display()
        );
        return Ok(());
    }
    queue::wait(&jobs).map_err(anyhow::Error::msg)?;
    let s = merge(dir)?;
    super::outln!(
        "{} runs: {} done, {} failed, {} missing; results: {}",
        s.total,
        s.done,
        s.failed,
        s.missing,
        dir.join("sweep.html").display()
    );
    let lost = lost(dir)?;
    if !lost.is_empty() {
        super::outln!("{lost}");
    }
    if s.missing > 0 {
        bail!(
            "{} of {} runs are missing: their array tasks ended without finishing them (a lost node, a time limit, a cancelled task); `floatsim sweep resubmit {}` submits only those",
            s.missing,
            s.total,
            dir.display()
        );
    }
    if s.failed > 0 {
        bail!(
            "{} of {} runs failed (failed/<index>.txt in {})",
            s.failed,
            s.total,
            dir.display()
        );
    }
    Ok(())
}

/// `floatsim bench --sweep-bookkeeping`: the figures of [`floatsim::sweep::bookkeeping`].
pub fn print_bookkeeping(exe: &Path) -> Result<()> {
    let steps = floatsim::sweep::bookkeeping::measure(exe).map_err(anyhow::Error::msg)?;
    super::outln!(
        "{:<48} {:>9} {:>9} {:>11}",
        "sweep bookkeeping",
        "wall [s]",
        "CPU [s]",
        "peak [MiB]"
    );
    for s in &steps {
        super::outln!(
            "{:<48} {:>9.2} {:>9.2} {:>11.0}",
            s.what,
            s.wall_s,
            s.cpu_s,
            s.peak_mib
        );
    }
    let cpu = |what: &str| {
        steps
            .iter()
            .find(|s| s.what == what)
            .map_or(f64::NAN, |s| s.cpu_s)
    };
    super::outln!(
        "CPU time of a merge of 10000 complete runs / of 1000: {:.1}× (10× is linear)",
        cpu("merge of 10000 complete runs") / cpu("merge of 1000 complete runs")
    );
    Ok(())
}
