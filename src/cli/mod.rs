//! The command line (clap): one subcommand per file, each a thin layer over the library that
//! parses, prints and chooses the exit status.

mod bench;
mod cmm;
mod export;
mod features;
mod model;
mod python_bench;
mod render;
mod reorient;
mod replay;
mod reproduce;
mod run;
mod sweep;

use std::sync::atomic::{AtomicBool, AtomicI32, Ordering};

use anyhow::Result;
use clap::{Parser, Subcommand};

/// floatsim: a humanoid floating in a space cabin (COMAN built in, or any floating robot from a
/// profile), a visual-servoing whole-body QP with centroidal momentum conservation, and MuJoCo's
/// ground truth. `about` is the package's description.
#[derive(Debug, Parser)]
#[command(
    name = "floatsim",
    version,
    about,
    long_about = None,
    after_help = "Start with `floatsim reproduce` (the paper's stacks, one report) or `floatsim run` (one stack; \
                  `floatsim run --help` lists every parameter with its default). Any floating humanoid runs: \
                  --robot PROFILE.toml with an MJCF or URDF. Each run's result line names what must not be missed: \
                  self-contacts, a commanded base that parted from the ground truth and why, QP failures, lost features."
)]
pub struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Print a robot's model (COMAN, or --robot/--mjcf): sizes, mass, joints with ranges and
    /// actuators, bodies, cameras.
    Model(model::Args),
    /// Render a camera's view at the initial state (after mj_forward), or any logged instant of
    /// a run (--run DIR --time T) from any camera or orbit, to PNG.
    Render(render::Args),
    /// Render a run again from its logged states, from any camera or orbit, to a GIF or PNG frames.
    Replay(replay::Args),
    /// Export a run to one MCAP file for Foxglove: time series, body poses, the robot's shapes,
    /// the on-board camera re-rendered from the logged states, its calibration and the features.
    Export(export::Args),
    /// Turn the floating robot to a target attitude (default: 180° yaw) by cyclic joint motions,
    /// then settle with ATT; a run directory with the cycles and the primitive table.
    Reorient(reorient::Args),
    /// Run one stack in the cabin (default: the paper's postural stack, links that push) and
    /// write its results into a new directory.
    Run(run::Args),
    /// Run the paper's four stacks and the two with self-collision avoidance (in parallel), and
    /// write one report comparing them.
    Reproduce(reproduce::Args),
    /// Many runs from one spec (axes over any run parameter, grid or random, seeds), on a local
    /// pool or as a Slurm job array; resumable; merged into sweep.csv, sweep.json, sweep.html.
    Sweep(sweep::Args),
    /// Find the four green dots in an image: pixels (u right, v down, top-left pixel centre at 0,0).
    /// Exit status 0 with four points, 3 when the features are lost, 2 when the file is not a readable image.
    Features(features::Args),
    /// Time the pieces of a run (median, p90, p99) and the experiments' speed.
    Bench(bench::Args),
    /// Centroidal momentum matrix A(q) (6 × nv) and h = A q̇ at a state given as JSON.
    Cmm(cmm::Args),
    /// A lockstep client that answers zero joint velocities (for `floatsim bench`).
    #[command(hide = true)]
    LockstepEcho,
}

/// The command line, with every run parameter's default in its help (from the code's defaults).
pub fn command() -> clap::Command {
    use clap::CommandFactory;
    let mut cmd = Cli::command();
    for (name, run) in [("run", true), ("reproduce", false)] {
        let defaults = floatsim::config::options::flag_defaults(run);
        cmd = cmd.mut_subcommand(name, |mut sub| {
            for (id, value) in &defaults {
                if sub.get_arguments().any(|a| a.get_id() == id.as_str()) {
                    sub = sub.mut_arg(id.as_str(), |a| {
                        let help = a.get_help().map(|h| h.to_string()).unwrap_or_default();
                        a.help(format!("{help} [default: {value}]"))
                    });
                }
            }
            sub
        });
    }
    cmd
}

/// Parses the process's arguments (help and usage errors as clap reports them).
pub fn parse() -> Result<Cli, clap::Error> {
    use clap::FromArgMatches;
    Cli::from_arg_matches(&command().try_get_matches()?)
}

/// Runs the parsed command.
pub fn run(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Model(a) => model::run(a),
        Command::Render(a) => render::run(a),
        Command::Replay(a) => replay::run(a),
        Command::Export(a) => export::run(a),
        Command::Reorient(a) => reorient::run(a),
        Command::Run(a) => run::run(a),
        Command::Reproduce(a) => reproduce::run(a),
        Command::Sweep(a) => sweep::run(a),
        Command::Features(a) => features::run(a),
        Command::Bench(a) => bench::run(a),
        Command::Cmm(a) => cmm::run(a),
        Command::LockstepEcho => Ok(floatsim::runs::bench::lockstep::echo()?),
    }
}

/// An error that asks for a specific exit status (e.g. 3 for `features lost`).
#[derive(Debug, thiserror::Error)]
#[error("exit status {0}")]
pub struct ExitCode(pub i32);

/// Set by SIGINT (Ctrl-C), SIGTERM or SIGHUP: the run stops at the next tick and writes
/// complete files.
static INTERRUPT: AtomicBool = AtomicBool::new(false);
/// The signal that set [`INTERRUPT`] (0: none yet).
static SIGNAL: AtomicI32 = AtomicI32::new(0);

/// The exit status of a run ended by `signal` (128 + its number, as shells report it).
fn signal_status(signal: i32) -> i32 {
    128 + signal
}

fn signal_name(signal: i32) -> &'static str {
    match signal {
        signal_hook::consts::SIGINT => "SIGINT",
        signal_hook::consts::SIGTERM => "SIGTERM",
        signal_hook::consts::SIGHUP => "SIGHUP",
        _ => "a signal",
    }
}

/// Ends runs cleanly on SIGINT, SIGTERM and SIGHUP (`timeout`, `kill`, a CI cancel, a dropped ssh
/// session): the first finishes the files, a second ends the process at once.
fn install_interrupt() {
    install_interrupt_saying(true);
}

/// For a sweep's worker process: each signal only asks it to finish its run's files, silently
/// (its sweep says it). The same signal may come twice, from the terminal or `scancel` to every
/// process and from the sweep passing it on. A worker whose sweep quit at once finishes its
/// run's files, then ends with its input.
fn install_worker_interrupt() {
    install_interrupt_saying(false);
}

fn install_interrupt_saying(say: bool) {
    use signal_hook::consts::{SIGHUP, SIGINT, SIGTERM};
    let Ok(mut signals) = signal_hook::iterator::Signals::new([SIGINT, SIGTERM, SIGHUP]) else {
        return;
    };
    std::thread::spawn(move || {
        for signal in signals.forever() {
            if INTERRUPT.swap(true, Ordering::SeqCst) {
                if !say {
                    continue;
                }
                std::process::exit(signal_status(signal));
            }
            SIGNAL.store(signal, Ordering::SeqCst);
            if !say {
                continue;
            }
            warn(format_args!(
                "\nfloatsim: {} received; finishing the files of what was simulated (send it again to quit at once)",
                signal_name(signal)
            ));
        }
    });
}

/// Writes to standard error, ignoring failures (a closed terminal must not end a run that
/// still has files to write).
pub fn warn(message: std::fmt::Arguments) {
    use std::io::Write;
    let _ = writeln!(std::io::stderr(), "{message}");
}

/// The exit status when standard output is closed early: 128 + SIGPIPE, as a tool killed by it.
pub const CLOSED_PIPE: i32 = 141;

/// Writes to standard output. A closed pipe (`floatsim model | head -3`) ends the command
/// quietly with status 141 (128 + SIGPIPE, as a tool killed by it); a terminal hung up by a
/// SIGHUP is ignored (the run's files say it all); any other failure, such as a full device,
/// is an error that names it.
pub fn print(text: std::fmt::Arguments) -> Result<()> {
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    match out.write_fmt(text).and_then(|_| out.flush()) {
        Ok(()) => Ok(()),
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Err(ExitCode(CLOSED_PIPE).into()),
        Err(_) if SIGNAL.load(Ordering::SeqCst) == signal_hook::consts::SIGHUP => Ok(()),
        Err(e) => Err(anyhow::anyhow!("cannot write to standard output: {e}")),
    }
}

/// `println!` that returns the error of [`print`].
macro_rules! outln {
    ($($t:tt)*) => {
        $crate::cli::print(format_args!("{}\n", format_args!($($t)*)))?
    };
}
pub(crate) use outln;

/// `eprintln!` through [`warn`].
macro_rules! warnln {
    ($($t:tt)*) => {
        $crate::cli::warn(format_args!($($t)*))
    };
}
pub(crate) use warnln;

/// A progress bar of `total` simulated seconds labelled `label`, drawn on standard error when it
/// is a terminal (indicatif draws nothing otherwise, so piped or logged output stays plain lines).
fn progress_bar(total: f64, label: &str) -> indicatif::ProgressBar {
    let bar = queued_bar(total, label);
    bar.set_draw_target(indicatif::ProgressDrawTarget::stderr());
    bar
}

/// The same bar, drawn nowhere until a `MultiProgress` adds it. A bar made on standard error
/// draws itself as soon as it is labelled, and that line stays on the screen above the
/// multi-progress block, which does not know it.
fn queued_bar(total: f64, label: &str) -> indicatif::ProgressBar {
    let bar = indicatif::ProgressBar::with_draw_target(
        Some((total * 10.0).round() as u64),
        indicatif::ProgressDrawTarget::hidden(),
    );
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "{prefix:>15} [{bar:30}] {percent:>3}% {msg}  {elapsed} wall, ETA {eta}",
        )
        .expect("valid template")
        .progress_chars("=> "),
    );
    bar.set_prefix(label.to_string());
    bar
}

/// Runs `setup` into `dir` with a progress bar labelled `label` (percent, simulated time, ETA).
fn run_with_bar(
    setup: floatsim::config::setup::Setup,
    source: Option<Box<dyn floatsim::control::command_source::CommandSource>>,
    dir: &floatsim::report::run_dir::RunDir,
    label: &str,
) -> Result<floatsim::report::outcome::Outcome> {
    let duration = setup.scenario.duration;
    let bar = progress_bar(duration, label);
    let outcome =
        floatsim::runs::experiment::run_setup_with(setup, source, dir, &INTERRUPT, |t| {
            bar.set_position((t * 10.0).round() as u64);
            bar.set_message(format!("{t:.0}/{duration:.0} sim s"));
        })?;
    bar.finish_and_clear();
    Ok(outcome)
}

/// Exit status of an interrupted sweep, after saying how to resume it.
fn interrupted_sweep(dir: &std::path::Path) -> Result<()> {
    let signal = SIGNAL.load(Ordering::SeqCst);
    warn(format_args!(
        "floatsim: sweep interrupted by {}; complete runs are kept: run the same command again to resume ({})",
        signal_name(signal),
        dir.display()
    ));
    Err(ExitCode(signal_status(signal)).into())
}

/// Exit status of an interrupted run (128 + the signal, as shells report it), after saying so.
fn interrupted(t: f64, dir: &std::path::Path) -> Result<()> {
    let signal = SIGNAL.load(Ordering::SeqCst);
    warn(format_args!(
        "floatsim: interrupted by {} at t = {t} s; the files in {} are complete up to then (\"interrupted\": true in summary.json)",
        signal_name(signal),
        dir.display()
    ));
    Err(ExitCode(signal_status(signal)).into())
}

/// Whether two output paths name the same file: through `..`, `.` and symbolic links of their
/// directories, and by inode when both exist (a link to the other).
fn same_file(a: &std::path::Path, b: &std::path::Path) -> bool {
    use std::os::unix::fs::MetadataExt;
    if let (Ok(x), Ok(y)) = (std::fs::metadata(a), std::fs::metadata(b)) {
        return (x.dev(), x.ino()) == (y.dev(), y.ino());
    }
    let resolved = |p: &std::path::Path| {
        let dir = p.parent().filter(|d| !d.as_os_str().is_empty());
        let dir = dir.unwrap_or(std::path::Path::new("."));
        std::fs::canonicalize(dir)
            .unwrap_or_else(|_| dir.to_path_buf())
            .join(p.file_name().unwrap_or_default())
    };
    resolved(a) == resolved(b)
}

/// Refuses an output file whose directory does not exist, or that is inside a run's directory
/// (before any work is done).
fn check_output_dir(path: &std::path::Path) -> Result<()> {
    if let Some(run) = floatsim::report::run_dir::enclosing_run(path) {
        anyhow::bail!(
            "cannot write '{}': it is inside the run '{}', and floatsim never writes into an earlier run: choose an --out outside it",
            path.display(),
            run.display()
        );
    }
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        if !dir.is_dir() {
            anyhow::bail!(
                "cannot write '{}': '{}' {}",
                path.display(),
                dir.display(),
                if dir.exists() {
                    "is not a directory"
                } else {
                    "does not exist"
                }
            );
        }
    }
    Ok(())
}
