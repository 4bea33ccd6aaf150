//! `floatsim model`: the model's sizes, mass, joints, bodies and cameras.

use std::path::PathBuf;

use anyhow::Result;

use floatsim::robot::description::ModelSummary;
use floatsim::scene::SceneSource;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// An MJCF scene on disk instead of the built-in cabin.
    #[arg(long)]
    mjcf: Option<PathBuf>,
    /// A robot profile (TOML): what it resolves to, in the cabin floatsim builds around it.
    #[arg(long, conflicts_with = "mjcf")]
    robot: Option<PathBuf>,
    /// Print JSON instead of a table.
    #[arg(long)]
    json: bool,
}

pub fn run(a: Args) -> Result<()> {
    let source = floatsim::config::model_choice::ModelChoice::from_flags(
        a.mjcf.as_deref(),
        a.robot.as_deref(),
    )
    .scene_source(false)?;
    let model = source.load()?;
    let mut summary = ModelSummary::new(&model, &source.describe(), &source.robot_names())?;
    if let SceneSource::Composed(scene) = &source {
        summary.notes = scene.notes.clone();
    }
    if a.json {
        super::outln!("{}", serde_json::to_string_pretty(&summary)?);
    } else {
        super::print(format_args!("{summary}"))?;
    }
    Ok(())
}
