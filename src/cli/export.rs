//! `floatsim export`: a run directory as one MCAP file for Foxglove.

use std::path::PathBuf;

use anyhow::Result;

use floatsim::runs::export::export;
use floatsim::runs::replay::LoggedRun;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// The run directory.
    run: PathBuf,
    /// The new MCAP file; default: DIR/run.mcap.
    #[arg(long)]
    out: Option<PathBuf>,
}

pub fn run(a: Args) -> Result<()> {
    let out = a.out.unwrap_or_else(|| a.run.join("run.mcap"));
    super::check_output_dir(&out)?;
    let run = LoggedRun::open(&a.run)?;
    let counts = export(&run, &out)?;
    super::outln!("{}", out.display());
    for (topic, n) in &counts.messages {
        super::outln!("  {topic}: {n} messages");
    }
    Ok(())
}
