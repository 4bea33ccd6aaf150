//! The command line (clap): one subcommand per job, each a thin layer over the library.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use anyhow::{bail, Context, Result};
use clap::{Parser, Subcommand};

use floatsim::mujoco::{Data, Model, RenderQuality, View};
use floatsim::report::image_io::{frame_rgb, write_depth_png, write_png};
use floatsim::robot::centroidal::CentroidalMomentum;
use floatsim::robot::coman::{self, Coman};
use floatsim::robot::configuration::Configuration;
use floatsim::robot::summary::ModelSummary;
use floatsim::scene::SceneSource;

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
    Model {
        /// An MJCF scene on disk instead of the built-in cabin.
        #[arg(long)]
        mjcf: Option<PathBuf>,
        /// Print JSON instead of a table.
        #[arg(long)]
        json: bool,
    },
    /// Render a camera's view at the initial state (after mj_forward) to PNG.
    Render {
        /// An MJCF scene on disk instead of the built-in cabin.
        #[arg(long)]
        mjcf: Option<PathBuf>,
        /// Camera name (default: the robot's camera, `xtion`).
        #[arg(long, default_value = coman::CAMERA)]
        camera: String,
        /// Image width [px].
        #[arg(long, default_value_t = 640)]
        width: usize,
        /// Image height [px].
        #[arg(long, default_value_t = 480)]
        height: usize,
        /// Output PNG (RGB).
        #[arg(long)]
        out: PathBuf,
        /// Also write metric depth: a 16-bit grayscale PNG in millimetres.
        #[arg(long)]
        depth: Option<PathBuf>,
        /// Render quality: fast (default) or high (shadows, reflections, supersampling).
        #[arg(long, default_value = "fast", value_parser = parse_quality)]
        render_quality: RenderQuality,
    },
    /// Centroidal momentum matrix A(q) (6 × nv) and h = A q̇ at a state given as JSON.
    Cmm {
        /// JSON file `{"qpos": [nq numbers], "qvel": [nv numbers]}`, MuJoCo's convention.
        #[arg(long)]
        state: PathBuf,
        /// An MJCF scene on disk instead of the built-in cabin.
        #[arg(long)]
        mjcf: Option<PathBuf>,
    },
}

fn parse_quality(s: &str) -> Result<RenderQuality, String> {
    match s {
        "fast" => Ok(RenderQuality::Fast),
        "high" => Ok(RenderQuality::High),
        other => Err(format!("unknown render quality '{other}'; valid: fast, high")),
    }
}

/// Runs the parsed command.
pub fn run(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Model { mjcf, json } => model(mjcf.as_deref(), json),
        Command::Render { mjcf, camera, width, height, out, depth, render_quality } => {
            render(mjcf.as_deref(), &camera, width, height, &out, depth.as_deref(), render_quality)
        }
        Command::Cmm { state, mjcf } => cmm(&state, mjcf.as_deref()),
    }
}

fn load(mjcf: Option<&Path>) -> Result<(Arc<Model>, SceneSource)> {
    let source = SceneSource::from_option(mjcf);
    let model = source.load()?;
    Ok((model, source))
}

fn model(mjcf: Option<&Path>, json: bool) -> Result<()> {
    let (model, source) = load(mjcf)?;
    let summary = ModelSummary::new(&model, &source.describe())?;
    if json {
        println!("{}", serde_json::to_string_pretty(&summary)?);
    } else {
        print!("{summary}");
    }
    Ok(())
}

/// A state at the initial posture: keyframe `initial` if the model has it, else qpos0; after mj_forward.
fn initial_data(model: &Arc<Model>) -> Data {
    let mut data = Data::new(model.clone());
    if let Ok(key) = model.key(coman::INITIAL_KEY) {
        data.reset_to_key(key).expect("the key id comes from this model");
    }
    data.forward();
    data
}

fn check_output_dir(path: &Path) -> Result<()> {
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        if !dir.is_dir() {
            bail!("cannot write '{}': directory '{}' does not exist", path.display(), dir.display());
        }
    }
    Ok(())
}

fn render(
    mjcf: Option<&Path>,
    camera: &str,
    width: usize,
    height: usize,
    out: &Path,
    depth: Option<&Path>,
    quality: RenderQuality,
) -> Result<()> {
    check_output_dir(out)?;
    if let Some(d) = depth {
        check_output_dir(d)?;
    }
    let (model, _) = load(mjcf)?;
    let cam = model.camera(camera)?;
    let mut data = initial_data(&model);
    let mut renderer = floatsim::mujoco::OffscreenRenderer::new(model.clone(), width, height, quality)?;
    let frame = renderer.render(&mut data, View::Camera(cam), depth.is_some())?;
    write_png(out, &frame_rgb(&frame))?;
    if let Some(d) = depth {
        write_depth_png(d, &frame)?;
    }
    eprintln!("wrote {}{}", out.display(), depth.map_or(String::new(), |d| format!(" and {}", d.display())));
    Ok(())
}

#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct StateFile {
    qpos: Vec<f64>,
    qvel: Vec<f64>,
}

fn cmm(state: &Path, mjcf: Option<&Path>) -> Result<()> {
    let (model, _) = load(mjcf)?;
    let text = std::fs::read_to_string(state).with_context(|| format!("cannot read state file '{}'", state.display()))?;
    let s: StateFile = serde_json::from_str(&text).with_context(|| format!("'{}' is not a state {{\"qpos\": [..], \"qvel\": [..]}}", state.display()))?;
    if s.qpos.len() != model.nq() || s.qvel.len() != model.nv() {
        bail!(
            "'{}': qpos has {} numbers and qvel {}, the model needs nq = {} and nv = {}",
            state.display(),
            s.qpos.len(),
            s.qvel.len(),
            model.nq(),
            model.nv()
        );
    }
    if let Some(i) = s.qpos.iter().chain(&s.qvel).position(|v| !v.is_finite()) {
        bail!("'{}': entry {i} of qpos/qvel is not a finite number", state.display());
    }
    let robot = Coman::new(model.clone())?;
    let cfg = Configuration::new(model.clone(), &s.qpos)?;
    let map = CentroidalMomentum::new(robot.base).compute(&cfg);
    let qdot = nalgebra::DVector::from_vec(s.qvel);
    let h = map.momentum(&qdot);
    let rows: Vec<Vec<f64>> = (0..6).map(|r| map.matrix.row(r).iter().copied().collect()).collect();
    let out = serde_json::json!({
        "total_mass": map.mass,
        "com": [map.com.x, map.com.y, map.com.z],
        "A": rows,
        "h": h.as_slice(),
        "rows": ["p_x", "p_y", "p_z", "L_x", "L_y", "L_z"],
        "columns": robot.dof_names(),
        "units": {"A_linear": "kg (p = A q̇ in kg·m/s)", "A_angular": "kg·m² about the CoM, world axes", "com": "m"},
    });
    println!("{}", serde_json::to_string_pretty(&out)?);
    Ok(())
}

/// An error that asks for a specific exit status (e.g. 3 for `features lost`).
#[derive(Debug, thiserror::Error)]
#[error("exit status {0}")]
pub struct ExitCode(pub i32);
