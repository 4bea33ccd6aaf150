//! `floatsim reproduce`: the paper's four stacks in parallel, and one report comparing them.

use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};

use floatsim::config::options::RunOptions;
use floatsim::config::scenario::Scenario;
use floatsim::config::setup::Setup;
use floatsim::report::run_dir::RunDir;
use floatsim::report::verdict::Verdict;
use floatsim::runs::reproduce::{
    combined_summary, reproduce, scenarios, write_report, Progress, StackRun,
};

#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(flatten)]
    options: RunOptions,
    /// Output directory (new or empty); default: runs/reproduce-NNN.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Worker threads, at least 1 (each run is single-threaded; results do not depend on
    /// this); at most one per stack is used; default: the cores.
    #[arg(long, value_parser = clap::value_parser!(u16).range(1..))]
    threads: Option<u16>,
}

pub fn run(a: Args) -> Result<()> {
    let runs = checked_runs(&a)?;
    let dir = match &a.out {
        Some(p) => RunDir::create(p)?,
        None => RunDir::next_free(Path::new("runs"), "reproduce")?,
    };
    super::install_interrupt();
    // More workers than stacks would idle; the count reported is the one used.
    let threads = a
        .threads
        .map(usize::from)
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(2, |n| n.get()))
        .min(runs.len());
    let start = std::time::Instant::now();
    let runs = run_with_progress(&runs, &dir, threads)?;
    let wall = start.elapsed().as_secs_f64();
    dir.write("summary.json", combined_summary(&runs).as_bytes())?;
    write_report(&dir, &runs, wall, threads)?;
    dir.release();
    super::outln!("{}", dir.path().display());
    print_results(&runs)?;
    super::outln!(
        "wall time {wall:.1} s on {threads} threads; report: {}",
        dir.file("report.html").display()
    );
    exit_status(&runs, dir.path())
}

/// The six stacks' scenarios from the options, refused where the options choose what
/// reproduce chooses itself; every stack's setup checked before a directory is made (as in
/// `run`).
fn checked_runs(a: &Args) -> Result<Vec<(&'static str, Scenario)>> {
    if a.options.stack.is_some() {
        bail!("reproduce runs its six stacks (the paper's four and two with SCA); use `floatsim run --stack ...` for another one");
    }
    if a.options.mjcf.is_some() {
        bail!(
            "reproduce runs the built-in scenes (free-floating, and feet-held for S_VS-CONT); use --controller-mjcf for a model-mismatch study, or `floatsim run --mjcf ... --stack ...` for one stack in another scene"
        );
    }
    let (scenario, keys) = a.options.scenario_and_file_keys()?;
    for key in [
        "stack",
        "mjcf",
        "scene",
        "controller_exec",
        "controller_deadline",
    ] {
        if keys.iter().any(|k| k == key) {
            bail!(
                "config file '{}' sets '{key}', which reproduce chooses itself (its six stacks in the built-in scenes, feet held for S_VS-CONT); use `floatsim run --config ...` for one stack",
                a.options.config.as_deref().unwrap_or(Path::new("")).display()
            );
        }
    }
    let runs = scenarios(&scenario);
    for (name, s) in &runs {
        Setup::new(s.clone()).with_context(|| format!("cannot set up {name} = {}", s.stack))?;
    }
    Ok(runs)
}

/// Runs the stacks with one line per stack (queued, running with its own clock, or done) and a
/// total; all of them cleared at the end, when the results table replaces them.
fn run_with_progress(
    runs: &[(&'static str, Scenario)],
    dir: &RunDir,
    threads: usize,
) -> Result<Vec<StackRun>> {
    let multi = indicatif::MultiProgress::new();
    let per_stack = runs.first().map_or(0.0, |(_, s)| s.duration);
    let bars: Vec<(String, indicatif::ProgressBar)> = runs
        .iter()
        .map(|(n, _)| {
            let bar = multi.add(super::queued_bar(per_stack, n));
            bar.set_message("queued");
            (n.to_string(), bar)
        })
        .collect();
    let total = multi.add(super::queued_bar(per_stack * runs.len() as f64, "total"));
    let done = std::sync::Mutex::new(vec![0.0f64; runs.len()]);
    let runs = reproduce(runs, dir, threads, &super::INTERRUPT, &|name, event| {
        let Some(i) = bars.iter().position(|(n, _)| n == name) else {
            return;
        };
        let b = &bars[i].1;
        let mut done = done.lock().unwrap_or_else(|p| p.into_inner());
        match event {
            Progress::Started => {
                b.reset_elapsed();
                b.reset_eta();
                b.set_message("running");
            }
            Progress::At(t) => {
                b.set_position((t * 10.0).round() as u64);
                done[i] = t;
                b.set_message(format!("{t:.0}/{per_stack:.0} sim s"));
            }
            Progress::Finished(wall) => {
                b.set_position(b.length().unwrap_or(0));
                done[i] = per_stack;
                b.set_message(format!("done in {wall:.1} s"));
                b.tick();
                b.abandon();
            }
        }
        let sum: f64 = done.iter().sum();
        total.set_position((sum * 10.0).round() as u64);
    })?;
    total.finish_and_clear();
    let _ = multi.clear();
    Ok(runs)
}

/// One line of figures per stack.
fn print_results(runs: &[StackRun]) -> Result<()> {
    use floatsim::report::metrics::*;
    for r in runs {
        match &r.outcome {
            Ok(o) => {
                let s = &o.summary;
                super::outln!(
                    "{:<15} error {:>6} → {:>7} px  converged {:>6}  base yaw cmd {:>8} meas {:>8}  torso yaw/limit {:>5}  CoM drift {}  {}",
                    r.name,
                    INITIAL_VISUAL_ERROR.text(s),
                    FINAL_VISUAL_ERROR.text(s),
                    CONVERGED_AT.with_unit(s),
                    FINAL_BASE_YAW_COMMANDED.with_unit(s),
                    FINAL_BASE_YAW_MEASURED.with_unit(s),
                    MAX_TORSO_YAW_RATIO.text(s),
                    COM_DRIFT.with_unit(s),
                    Verdict::of(o)
                );
            }
            Err(e) => super::outln!("{:<15} FAILED: {e}", r.name),
        }
    }
    Ok(())
}

/// An error if a stack failed; the interruption's message if one was interrupted.
fn exit_status(runs: &[StackRun], dir: &Path) -> Result<()> {
    let mut failed = false;
    for r in runs {
        match &r.outcome {
            Err(_) => failed = true,
            Ok(o) => {
                if let Some(why) = o.summary.failure() {
                    super::warnln!("floatsim: {}: {why}", r.name);
                    failed = true;
                }
            }
        }
    }
    if failed {
        bail!("some runs failed (see above)");
    }
    if let Some(t) = runs
        .iter()
        .filter_map(|r| r.outcome.as_ref().ok())
        .filter(|o| o.summary.interrupted)
        .map(|o| o.summary.sim_time_s)
        .reduce(f64::min)
    {
        return super::interrupted(t, dir);
    }
    Ok(())
}
