//! `floatsim replay`: a run rendered again from its logged states, from any camera or orbit, as
//! a GIF or a directory of PNG frames.

use std::path::PathBuf;

use anyhow::{bail, Context, Result};

use floatsim::mujoco::RenderQuality;
use floatsim::report::animation::GifWriter;
use floatsim::report::image_io::{frame_rgb, write_png};
use floatsim::report::run_dir::RunDir;
use floatsim::runs::replay::LoggedRun;
use floatsim::runs::view::{LoggedRenderer, Viewpoint};

#[derive(Debug, clap::Args)]
pub struct Args {
    /// The run directory.
    run: PathBuf,
    /// Camera name (default: the robot's on-board camera; COMAN's is `xtion`).
    #[arg(long)]
    camera: Option<String>,
    /// A free camera following the robot's CoM instead of a model camera: azimuth [deg],
    /// elevation [deg] (negative looks down), distance [m].
    #[arg(long, num_args = 3, value_names = ["AZIMUTH", "ELEVATION", "DISTANCE"], allow_negative_numbers = true, conflicts_with = "camera")]
    orbit: Option<Vec<f64>>,
    /// Frames per second of the result (at most the run's log rate: one frame per logged row).
    #[arg(long, default_value_t = 10.0)]
    fps: f64,
    /// Frame width [px].
    #[arg(long, default_value_t = 640)]
    width: usize,
    /// Frame height [px].
    #[arg(long, default_value_t = 480)]
    height: usize,
    /// Render quality.
    #[arg(long, value_enum, default_value_t = RenderQuality::Fast)]
    render_quality: RenderQuality,
    /// `FILE.gif`, or a new directory for `frame_00000.png`… and `frames.csv` (their times).
    #[arg(long)]
    out: PathBuf,
}

pub fn run(a: Args) -> Result<()> {
    if !(a.fps.is_finite() && a.fps > 0.0 && a.fps <= 1000.0) {
        bail!("--fps {} must be a number > 0 and ≤ 1000", a.fps);
    }
    if a.width * a.height > floatsim::mujoco::MAX_PIXELS as usize || a.width == 0 || a.height == 0 {
        bail!(
            "--width {} --height {}: a frame has 1 to {} pixels",
            a.width,
            a.height,
            floatsim::mujoco::MAX_PIXELS
        );
    }
    let gif = a
        .out
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("gif"));
    if gif {
        super::check_output_dir(&a.out)?;
        if a.out.exists() {
            bail!(
                "'{}' exists; floatsim never overwrites a file: choose a new --out",
                a.out.display()
            );
        }
    }
    let run = LoggedRun::open(&a.run)?;
    let view = Viewpoint::from_args(a.orbit.as_deref(), a.camera.clone());
    let mut renderer = LoggedRenderer::new(&run, view, a.width, a.height, a.render_quality)?;
    let frames = if gif {
        None
    } else {
        Some(RunDir::create(&a.out)?)
    };
    let mut animation = if gif {
        Some(GifWriter::new(a.width as u32, a.height as u32, a.fps)?)
    } else {
        None
    };
    let total = run.scenario.duration;
    let bar = super::progress_bar(total, "replay");
    let mut times = String::from("frame,time_s\n");
    let (mut next, mut n) = (f64::NEG_INFINITY, 0usize);
    for state in run.states()? {
        let state = state?;
        // One frame per 1/fps of simulated time, on the logged rows.
        if state.time + 1e-9 < next {
            continue;
        }
        next = state.time + 1.0 / a.fps;
        let image = frame_rgb(&renderer.render(&state, false)?);
        match (&frames, &mut animation) {
            (Some(dir), _) => {
                write_png(&dir.file(&format!("frame_{n:05}.png")), &image)?;
                times.push_str(&format!("{n},{}\n", state.time));
            }
            (None, Some(g)) => g.push(&image).context("encoding the GIF")?,
            (None, None) => {}
        }
        n += 1;
        bar.set_position((state.time * 10.0).round() as u64);
    }
    bar.finish_and_clear();
    if let Some(g) = animation {
        g.finish(&a.out)?;
    }
    if let Some(dir) = &frames {
        dir.write("frames.csv", times.as_bytes())?;
        dir.release();
    }
    super::outln!(
        "{} frames of {} into {}",
        n,
        a.run.display(),
        a.out.display()
    );
    Ok(())
}
