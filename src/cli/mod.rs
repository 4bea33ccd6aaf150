//! The command line (clap): one subcommand per file, each a thin layer over the library that
//! parses, prints and chooses the exit status.

mod bench;
mod cmm;
mod features;
mod model;
mod render;
mod reproduce;
mod run;

use anyhow::Result;
use clap::{Parser, Subcommand};

/// floatsim: the COMAN humanoid floating in a space cabin, a visual-servoing whole-body QP with
/// centroidal momentum conservation, and MuJoCo's ground truth.
#[derive(Debug, Parser)]
#[command(name = "floatsim", version, about, long_about = None)]
pub struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Print the model: sizes, mass, joints with ranges and actuators, bodies, cameras.
    Model(model::Args),
    /// Render a camera's view at the initial state (after mj_forward) to PNG.
    Render(render::Args),
    /// Run one stack in the cabin and write its results into a new directory.
    Run(run::Args),
    /// Run the paper's four stacks and the two with self-collision avoidance (in parallel), and
    /// write one report comparing them.
    Reproduce(reproduce::Args),
    /// Find the four green dots in an image: pixels (u right, v down, top-left pixel centre at 0,0).
    /// Exit status 0 with four points, 3 when the features are lost, 2 when the file is not a readable image.
    Features(features::Args),
    /// Time the pieces of a run (median, p90, p99) and the experiments' speed.
    Bench(bench::Args),
    /// Centroidal momentum matrix A(q) (6 × nv) and h = A q̇ at a state given as JSON.
    Cmm(cmm::Args),
}

/// Runs the parsed command.
pub fn run(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Model(a) => model::run(a),
        Command::Render(a) => render::run(a),
        Command::Run(a) => run::run(a),
        Command::Reproduce(a) => reproduce::run(a),
        Command::Features(a) => features::run(a),
        Command::Bench(a) => bench::run(a),
        Command::Cmm(a) => cmm::run(a),
    }
}

/// An error that asks for a specific exit status (e.g. 3 for `features lost`).
#[derive(Debug, thiserror::Error)]
#[error("exit status {0}")]
pub struct ExitCode(pub i32);

/// Set by Ctrl-C: the run stops at the next tick and writes complete files.
static INTERRUPT: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

fn install_interrupt() {
    let _ = ctrlc::set_handler(|| {
        if INTERRUPT.swap(true, std::sync::atomic::Ordering::SeqCst) {
            // A second Ctrl-C: the user really wants out.
            std::process::exit(130);
        }
        eprintln!("\nfloatsim: interrupted; finishing the files of what was simulated (Ctrl-C again to quit at once)");
    });
}

fn progress_bar(total: f64, label: &str) -> indicatif::ProgressBar {
    let bar = indicatif::ProgressBar::new((total * 10.0).round() as u64);
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "{prefix:>12} [{bar:30}] {msg} sim s, {elapsed} wall",
        )
        .expect("valid template")
        .progress_chars("=> "),
    );
    bar.set_prefix(label.to_string());
    bar
}

/// Exit status of an interrupted run (128 + SIGINT, as shells report it), after saying so.
fn interrupted(t: f64, dir: &std::path::Path) -> Result<()> {
    eprintln!(
        "floatsim: interrupted at t = {t} s; the files in {} are complete up to then (\"interrupted\": true in summary.json)",
        dir.display()
    );
    Err(ExitCode(130).into())
}

/// Refuses an output file whose directory does not exist (before any work is done).
fn check_output_dir(path: &std::path::Path) -> Result<()> {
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
