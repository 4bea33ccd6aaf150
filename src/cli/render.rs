//! `floatsim render`: a camera's view at the initial state, or at any logged instant of a run
//! from any camera or orbit, to PNG (and depth in millimetres).

use std::path::PathBuf;

use anyhow::Result;

use floatsim::mujoco::{RenderQuality, MAX_PIXELS};
use floatsim::report::image_io::{frame_rgb, write_depth_png, write_png};
use floatsim::runs::replay::LoggedRun;
use floatsim::runs::view::render_initial;
use floatsim::runs::view::{LoggedRenderer, Viewpoint};
use floatsim::vision::pinhole::IMAGE_SIZE;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// An MJCF scene on disk instead of the built-in cabin.
    #[arg(long, conflicts_with = "run")]
    mjcf: Option<PathBuf>,
    /// A robot profile (TOML): its robot in the cabin floatsim builds around it.
    #[arg(long, conflicts_with_all = ["run", "mjcf"])]
    robot: Option<PathBuf>,
    /// A run directory: render its state at --time instead of a scene's initial state.
    #[arg(long, requires = "time")]
    run: Option<PathBuf>,
    /// With --run: the logged instant to render [s] (a row of its timeseries.csv).
    #[arg(long, requires = "run")]
    time: Option<f64>,
    /// Camera name (default: the robot's on-board camera; COMAN's is `xtion`).
    #[arg(long)]
    camera: Option<String>,
    /// With --run: a free camera looking at the robot's CoM instead of a model camera:
    /// azimuth [deg], elevation [deg] (negative looks down), distance [m].
    #[arg(long, num_args = 3, value_names = ["AZIMUTH", "ELEVATION", "DISTANCE"], allow_negative_numbers = true, requires = "run", conflicts_with = "camera")]
    orbit: Option<Vec<f64>>,
    /// Image width [px].
    #[arg(long, default_value_t = IMAGE_SIZE.0)]
    width: usize,
    /// Image height [px].
    #[arg(long, default_value_t = IMAGE_SIZE.1)]
    height: usize,
    /// Output PNG (RGB).
    #[arg(long)]
    out: PathBuf,
    /// Also write metric depth: a 16-bit grayscale PNG in millimetres.
    #[arg(long)]
    depth: Option<PathBuf>,
    /// Render quality: fast (no shadows or reflections, one sample per pixel) or high (shadows,
    /// reflections, supersampling).
    #[arg(long, value_enum, default_value_t = RenderQuality::Fast)]
    render_quality: RenderQuality,
    /// Draw the desired features (red circles) and the detected ones (green), as in the paper's Fig. 3.
    #[arg(long, conflicts_with = "run")]
    overlay: bool,
    /// With --overlay: the task's camera rotation about the world vertical [rad].
    #[arg(long, default_value_t = 0.8, allow_negative_numbers = true)]
    yaw_target: f64,
}

pub fn run(a: Args) -> Result<()> {
    super::check_output_dir(&a.out)?;
    if let Some(d) = &a.depth {
        super::check_output_dir(d)?;
        if super::same_file(d, &a.out) {
            anyhow::bail!(
                "--depth '{}' is the file --out writes the RGB image to: give the depth image its own name",
                d.display()
            );
        }
    }
    let scale = if a.render_quality == RenderQuality::High {
        2
    } else {
        1
    };
    let pixels = (a.width as u128 * scale) * (a.height as u128 * scale);
    if a.width == 0 || a.height == 0 || pixels > MAX_PIXELS as u128 {
        anyhow::bail!(
            "--width {} --height {}: an image has 1 to {MAX_PIXELS} pixels{}",
            a.width,
            a.height,
            if scale > 1 {
                " (twice that in each direction with --render-quality high)"
            } else {
                ""
            }
        );
    }
    if let (Some(dir), Some(time)) = (&a.run, a.time) {
        let run = LoggedRun::open(dir)?;
        let state = run.state_at(time)?;
        let view = Viewpoint::from_args(a.orbit.as_deref(), a.camera.clone());
        let mut renderer = LoggedRenderer::new(&run, view, a.width, a.height, a.render_quality)?;
        let frame = renderer.render(&state, a.depth.is_some())?;
        return write(&a, &frame_rgb(&frame), &frame);
    }
    let offscreen = (a.width * scale as usize, a.height * scale as usize);
    let source = floatsim::config::model_choice::ModelChoice::from_flags(
        a.mjcf.as_deref(),
        a.robot.as_deref(),
    )
    .scene_source(false)?;
    let model = std::sync::Arc::new(source.load_sized(None, offscreen)?);
    let rendered = render_initial(
        &model,
        &source.robot_names(),
        a.camera.as_deref(),
        a.width,
        a.height,
        a.render_quality,
        a.depth.is_some(),
        a.overlay.then_some(a.yaw_target),
    )?;
    write(&a, &rendered.image, &rendered.frame)
}

/// Writes the picture (and the depth if asked) and says so.
fn write(a: &Args, image: &image::RgbImage, frame: &floatsim::mujoco::Frame) -> Result<()> {
    write_png(&a.out, image)?;
    if let Some(d) = &a.depth {
        write_depth_png(d, frame)?;
    }
    super::warnln!(
        "wrote {}{}",
        a.out.display(),
        a.depth
            .as_ref()
            .map_or(String::new(), |d| format!(" and {}", d.display()))
    );
    Ok(())
}
