//! `floatsim run`: one stack, into a new run directory.

use std::path::{Path, PathBuf};

use anyhow::{bail, Result};

use floatsim::report::run_dir::{slug, RunDir};
use floatsim::report::verdict::Verdict;
use floatsim::sim::options::RunOptions;
use floatsim::sim::setup::Setup;

#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(flatten)]
    options: RunOptions,
    /// Output directory (new or empty); default: runs/<stack>-NNN.
    #[arg(long)]
    out: Option<PathBuf>,
}

pub fn run(a: Args) -> Result<()> {
    let scenario = a.options.scenario()?;
    // Check everything (stack, models, rates, goal) before creating a directory: bad input
    // must not leave a half-made run behind, which would also block that --out next time.
    let setup = Setup::new(scenario.clone())?;
    let dir = match &a.out {
        Some(p) => RunDir::create(p)?,
        None => RunDir::next_free(Path::new("runs"), &slug(&scenario.stack))?,
    };
    super::install_interrupt();
    let outcome = super::run_with_bar(setup, &dir, "run")?;
    let s = &outcome.summary;
    super::outln!("{}", dir.path().display());
    super::outln!(
        "{}: {}; visual error {:.1} → {:.2} px{}, base yaw commanded {:.1}° / measured {:.1}°, max |torso yaw|/limit {:.2}, CoM drift {:.3} mm{}",
        s.stack,
        Verdict::of(&outcome),
        s.initial_visual_error_px,
        s.final_visual_error_px,
        s.converged_at_s.map_or(String::from(" (not converged)"), |t| format!(" (< 2 px from {t:.1} s)")),
        s.final_base_yaw_commanded_deg,
        s.final_base_yaw_measured_deg,
        s.max_torso_yaw_ratio,
        s.com_drift_mm,
        if s.interrupted { " — INTERRUPTED" } else { "" }
    );
    // Apart from the speed (its own line), the output repeats bit for bit.
    super::outln!(
        "{:.1} s simulated in {:.1} s of wall time ({:.1}× real time)",
        s.sim_time_s,
        outcome.timing.wall_time_s,
        outcome.timing.realtime_factor
    );
    if let Some(why) = s.failure() {
        bail!(
            "{why} (files in {} are complete up to t = {} s)",
            dir.path().display(),
            s.sim_time_s
        );
    }
    if s.interrupted {
        return super::interrupted(s.sim_time_s, dir.path());
    }
    Ok(())
}
