//! `floatsim export`: a run directory as one MCAP file for Foxglove.

use std::path::PathBuf;

use anyhow::Result;

use floatsim::runs::export::export;
use floatsim::runs::replay::LoggedRun;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// The run directory.
    run: PathBuf,
    /// The new MCAP file; default: DIR.mcap, beside the run.
    #[arg(long)]
    out: Option<PathBuf>,
}

pub fn run(a: Args) -> Result<()> {
    // Beside the run, not in it: floatsim never writes into an earlier run.
    let out = match a.out {
        Some(out) => out,
        None => {
            let run: PathBuf = std::path::absolute(&a.run)?.components().collect();
            let mut name = run.into_os_string();
            name.push(".mcap");
            PathBuf::from(name)
        }
    };
    super::check_output_dir(&out)?;
    let run = LoggedRun::open(&a.run)?;
    run.check_rows()?;
    let counts = export(&run, &out)?;
    super::outln!("{}", out.display());
    for (topic, n) in &counts.messages {
        super::outln!("  {topic}: {n} messages");
    }
    Ok(())
}
