//! `floatsim run`: one stack, into a new run directory.

use std::path::PathBuf;

use anyhow::{bail, Result};

use floatsim::config::options::RunOptions;
use floatsim::report::verdict::Verdict;
use floatsim::runs::experiment::PreparedRun;

#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(flatten)]
    options: RunOptions,
    /// Output directory (new or empty); default: runs/<stack>-NNN (runs/external-NNN with
    /// --controller-exec).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Your own controller in the stack's place: starts "CMD ARGS" (through sh) and exchanges
    /// one JSON line per control tick over its stdin/stdout (the README's "Lockstep protocol");
    /// config key `controller_exec`.
    #[arg(long, value_name = "CMD ARGS")]
    controller_exec: Option<String>,
    /// Seconds the --controller-exec process has for each reply before the run ends [s]
    /// (default 1; config key `controller_deadline`).
    #[arg(long, allow_hyphen_values = true, value_name = "S")]
    controller_deadline: Option<f64>,
}

pub fn run(a: Args) -> Result<()> {
    let mut scenario = a.options.scenario()?;
    if a.controller_exec.is_some() {
        scenario.controller_exec = a.controller_exec;
    }
    if a.controller_deadline.is_some() {
        scenario.controller_deadline = a.controller_deadline;
    }
    // Checks everything, the client's handshake included, before creating a directory.
    let PreparedRun { setup, source, dir } = PreparedRun::new(scenario, a.out.as_deref())?;
    super::install_interrupt();
    let outcome = super::run_with_bar(setup, source, &dir, "run")?;
    let s = &outcome.summary;
    super::outln!("{}", dir.path().display());
    {
        use floatsim::report::metrics::*;
        let converged = match s.converged_at_s {
            Some(_) => format!(" (< 2 px from {})", CONVERGED_AT.with_unit(s)),
            None => " (not converged)".into(),
        };
        super::outln!(
            "{}: {}; visual error {} → {}{converged}, base yaw commanded {} / measured {}, max |torso yaw|/limit {}, CoM drift {}{}",
            s.stack,
            Verdict::of(&outcome),
            INITIAL_VISUAL_ERROR.text(s),
            FINAL_VISUAL_ERROR.with_unit(s),
            FINAL_BASE_YAW_COMMANDED.with_unit(s),
            FINAL_BASE_YAW_MEASURED.with_unit(s),
            MAX_TORSO_YAW_RATIO.text(s),
            COM_DRIFT.with_unit(s),
            if s.interrupted { " — INTERRUPTED" } else { "" }
        );
    }
    for note in &s.controller_notes {
        super::outln!("note: {note}");
    }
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
