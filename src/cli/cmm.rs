//! `floatsim cmm`: the centroidal momentum matrix A(q) and h = A q̇ at a state given as JSON.

use std::path::PathBuf;

use anyhow::Result;

use floatsim::robot::state::{MomentumReport, State};
use floatsim::scene::SceneSource;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// JSON file `{"qpos": [nq numbers], "qvel": [nv numbers]}`, MuJoCo's convention.
    #[arg(long)]
    state: PathBuf,
    /// An MJCF scene on disk instead of the built-in cabin.
    #[arg(long)]
    mjcf: Option<PathBuf>,
}

pub fn run(a: Args) -> Result<()> {
    let model = SceneSource::from_option(a.mjcf.as_deref()).load()?;
    let state = State::from_file(&a.state, &model)?;
    let report = MomentumReport::new(&model, &state)?;
    super::outln!("{}", serde_json::to_string_pretty(&report)?);
    Ok(())
}
