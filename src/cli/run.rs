//! `floatsim run`: one stack, into a new run directory.

use std::path::{Path, PathBuf};

use anyhow::{bail, Result};

use floatsim::config::options::RunOptions;
use floatsim::config::setup::Setup;
use floatsim::control::command_source::CommandSource;
use floatsim::lockstep::LockstepClient;
use floatsim::report::run_dir::{slug, RunDir};
use floatsim::report::verdict::Verdict;

#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(flatten)]
    options: RunOptions,
    /// Output directory (new or empty); default: runs/<stack>-NNN (runs/external-NNN with
    /// --controller-exec).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Your own controller in the stack's place: starts "CMD ARGS" (through sh) and exchanges
    /// one JSON line per control tick over its stdin/stdout (the README's "Lockstep protocol").
    #[arg(long, value_name = "CMD ARGS")]
    controller_exec: Option<String>,
    /// Seconds the --controller-exec process has for each reply before the run ends [s].
    #[arg(
        long,
        default_value_t = 1.0,
        allow_hyphen_values = true,
        value_name = "S"
    )]
    controller_deadline: f64,
}

pub fn run(a: Args) -> Result<()> {
    let scenario = a.options.scenario()?;
    // Check everything (stack, models, rates, goal) before creating a directory: bad input
    // must not leave a half-made run behind, which would also block that --out next time.
    let setup = Setup::new(scenario.clone())?;
    // The client's handshake is part of the checks: a client that cannot start leaves nothing.
    let source: Option<Box<dyn CommandSource>> = match &a.controller_exec {
        Some(command) => {
            let hello = floatsim::lockstep::Hello::of(&setup);
            let client = LockstepClient::start(command, &hello, a.controller_deadline)?;
            Some(Box::new(setup.user_controller(client)?))
        }
        None => None,
    };
    let name = if source.is_some() {
        "external".to_string()
    } else {
        slug(&scenario.stack)
    };
    let dir = match &a.out {
        Some(p) => RunDir::create(p)?,
        None => RunDir::next_free(Path::new("runs"), &name)?,
    };
    super::install_interrupt();
    let outcome = super::run_with_bar(setup, source, &dir, "run")?;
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
