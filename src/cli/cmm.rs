//! `floatsim cmm`: the centroidal momentum matrix A(q) and h = A q̇ at a state given as JSON.

use std::path::PathBuf;

use anyhow::Result;

use floatsim::robot::state::{MomentumReport, State};

#[derive(Debug, clap::Args)]
pub struct Args {
    /// JSON file `{"qpos": [nq numbers], "qvel": [nv numbers]}`, MuJoCo's convention.
    #[arg(long)]
    state: PathBuf,
    /// An MJCF scene on disk instead of the built-in cabin.
    #[arg(long)]
    mjcf: Option<PathBuf>,
    /// A robot profile (TOML), in the cabin floatsim builds around it.
    #[arg(long, conflicts_with = "mjcf")]
    robot: Option<PathBuf>,
}

pub fn run(a: Args) -> Result<()> {
    let source = floatsim::config::model_choice::ModelChoice::from_flags(
        a.mjcf.as_deref(),
        a.robot.as_deref(),
    )
    .scene_source(false)?;
    let model = source.load()?;
    let state = State::from_file(&a.state, &model)?;
    let report = MomentumReport::new(&model, &source.robot_names(), &state)?;
    super::outln!("{}", serde_json::to_string_pretty(&report)?);
    Ok(())
}
