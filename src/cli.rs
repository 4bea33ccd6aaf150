//! The command line (clap): one subcommand per job, each a thin layer over the library.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use anyhow::{bail, Context, Result};
use clap::{Parser, Subcommand};

use floatsim::mujoco::{Data, Model, RenderQuality, View};
use floatsim::report::image_io::{frame_rgb, write_depth_png, write_png};
use floatsim::report::run_dir::{slug, RunDir};
use floatsim::robot::centroidal::CentroidalMomentum;
use floatsim::robot::coman::{self, Coman};
use floatsim::robot::configuration::Configuration;
use floatsim::robot::summary::ModelSummary;
use floatsim::scene::SceneSource;
use floatsim::sim::experiment::{run_experiment, run_setup};
use floatsim::sim::scenario::Scenario;
use floatsim::sim::setup::Setup;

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
        #[arg(long, value_enum, default_value_t = RenderQuality::Fast)]
        render_quality: RenderQuality,
        /// Draw the desired features (red circles) and the detected ones (green), as in the paper's Fig. 3.
        #[arg(long)]
        overlay: bool,
        /// With --overlay: the task's camera rotation about the world vertical [rad].
        #[arg(long, default_value_t = 0.8, allow_negative_numbers = true)]
        yaw_target: f64,
    },
    /// Run one stack in the cabin and write its results into a new directory.
    Run {
        #[command(flatten)]
        params: RunParams,
        /// Output directory (new or empty); default: runs/<stack>-NNN.
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Run the paper's four stacks (in parallel) and write one report comparing them.
    Reproduce {
        #[command(flatten)]
        params: RunParams,
        /// Output directory (new or empty); default: runs/reproduce-NNN.
        #[arg(long)]
        out: Option<PathBuf>,
        /// Worker threads (each run is single-threaded; results do not depend on this); default: the cores.
        #[arg(long)]
        threads: Option<usize>,
    },
    /// Find the four green dots in an image: pixels (u right, v down, top-left pixel centre at 0,0).
    /// Exit status 0 with four points, 3 when the features are lost, 2 when the file is not a readable image.
    Features {
        /// The image (PNG).
        image: PathBuf,
        /// Print JSON `{"points": [{"u", "v", "area_px"}, ...]}`.
        #[arg(long)]
        json: bool,
    },
    /// Time the pieces of a run (median, p90, p99) and the experiments' speed.
    Bench {
        /// Print JSON instead of a table.
        #[arg(long)]
        json: bool,
        /// Skip the timing of a whole `reproduce` (about a minute).
        #[arg(long)]
        quick: bool,
        /// Samples per workload (the render and features workloads take a tenth).
        #[arg(long, default_value_t = 2000)]
        samples: usize,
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

/// The parameters of a run; each flag overrides the `--config` file, which overrides the paper's defaults.
#[derive(Debug, clap::Args)]
struct RunParams {
    // Numbers take `allow_hyphen_values`: `-5`, `-inf` and `-1*VS` must reach our checks, which
    // say what is wrong, rather than clap's "unexpected argument '-i' found".
    /// A TOML file with any of the parameters below (unknown keys are rejected).
    #[arg(long)]
    config: Option<PathBuf>,
    /// The stack, e.g. "(VS / P) << (CMC + JOINTS)" (run only).
    #[arg(long, allow_hyphen_values = true)]
    stack: Option<String>,
    /// Simulated time [s].
    #[arg(long, allow_hyphen_values = true)]
    duration: Option<f64>,
    /// Camera rotation about the world vertical that the task asks for [rad].
    #[arg(long, allow_hyphen_values = true)]
    yaw_target: Option<f64>,
    /// Goal camera pose instead of --yaw-target: x y z [m] qw qx qy qz, MuJoCo's camera convention.
    #[arg(long, num_args = 7, value_names = ["X", "Y", "Z", "QW", "QX", "QY", "QZ"], allow_negative_numbers = true)]
    goal_camera_pose: Option<Vec<f64>>,
    /// Controller rate [Hz].
    #[arg(long, allow_hyphen_values = true)]
    control_rate: Option<f64>,
    /// Camera rate [Hz].
    #[arg(long, allow_hyphen_values = true)]
    camera_rate: Option<f64>,
    /// Rows per second in timeseries.csv (up to the control rate).
    #[arg(long, allow_hyphen_values = true)]
    log_rate: Option<f64>,
    /// Regularization ε.
    #[arg(long, allow_hyphen_values = true)]
    epsilon: Option<f64>,
    /// Visual-servo gain λ_VS [1/s].
    #[arg(long, allow_hyphen_values = true)]
    vs_gain: Option<f64>,
    /// Depth in the interaction matrix: current, desired or mean.
    #[arg(long, value_enum)]
    vs_depth: Option<floatsim::vision::interaction::DepthChoice>,
    /// Postural gain λ_P [1/s].
    #[arg(long, allow_hyphen_values = true)]
    posture_gain: Option<f64>,
    /// Joint velocity limit [rad/s].
    #[arg(long, allow_hyphen_values = true)]
    max_joint_velocity: Option<f64>,
    /// Physics MJCF instead of the built-in cabin.
    #[arg(long)]
    mjcf: Option<PathBuf>,
    /// Controller MJCF (model mismatch studies); default: the physics model.
    #[arg(long)]
    controller_mjcf: Option<PathBuf>,
    /// QP solver: auto (exact fast paths, clarabel when needed) or clarabel (every level).
    #[arg(long, value_enum)]
    solver: Option<floatsim::sim::scenario::Solver>,
    /// Self-collisions: detect (reported, no force; the built-in default, as in the paper) or physical.
    #[arg(long, value_enum)]
    self_collision: Option<floatsim::scene::SelfCollision>,
    /// Render quality of the camera: fast (default) or high.
    #[arg(long, value_enum)]
    render_quality: Option<RenderQuality>,
    /// Skip the image files (frames, animation, external views).
    #[arg(long)]
    no_images: bool,
}

impl RunParams {
    fn scenario(&self) -> Result<Scenario> {
        let mut s = match &self.config {
            Some(p) => {
                let text = std::fs::read_to_string(p)
                    .with_context(|| format!("cannot read config file '{}'", p.display()))?;
                let mut s = Scenario::from_toml(&text)
                    .map_err(|e| anyhow::anyhow!("config file '{}': {e}", p.display()))?;
                // A config file's paths are relative to the file, as in Cargo.toml.
                let base = p.parent().unwrap_or(Path::new(""));
                for path in [&mut s.mjcf, &mut s.controller_mjcf].into_iter().flatten() {
                    *path = absolute(&base.join(&*path))?;
                }
                s
            }
            None => Scenario::default(),
        };
        macro_rules! set {
            ($($f:ident),*) => { $( if let Some(v) = &self.$f { s.$f = v.clone(); } )* };
        }
        set!(
            stack,
            duration,
            yaw_target,
            control_rate,
            camera_rate,
            epsilon,
            vs_gain,
            vs_depth,
            posture_gain,
            max_joint_velocity
        );
        if let Some(p) = &self.goal_camera_pose {
            s.goal_camera_pose = Some(
                p.as_slice()
                    .try_into()
                    .map_err(|_| anyhow::anyhow!("--goal-camera-pose takes 7 numbers"))?,
            );
        }
        if self.log_rate.is_some() {
            s.log_rate = self.log_rate;
        }
        // Absolute, so that the run directory's config.toml repeats the run from anywhere.
        if let Some(p) = &self.mjcf {
            s.mjcf = Some(absolute(p)?);
        }
        if let Some(p) = &self.controller_mjcf {
            s.controller_mjcf = Some(absolute(p)?);
        }
        if let Some(solver) = self.solver {
            s.solver = solver;
        }
        if self.self_collision.is_some() {
            s.self_collision = self.self_collision;
        }
        if let Some(q) = self.render_quality {
            s.render_quality_high = q == RenderQuality::High;
        }
        if self.no_images {
            s.images = false;
        }
        s.validate()?;
        Ok(s)
    }
}

fn absolute(path: &Path) -> Result<PathBuf> {
    std::path::absolute(path)
        .with_context(|| format!("cannot resolve the path '{}'", path.display()))
}

/// Runs the parsed command.
pub fn run(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Model { mjcf, json } => model(mjcf.as_deref(), json),
        Command::Render {
            mjcf,
            camera,
            width,
            height,
            out,
            depth,
            render_quality,
            overlay,
            yaw_target,
        } => render(
            mjcf.as_deref(),
            &camera,
            width,
            height,
            &out,
            depth.as_deref(),
            render_quality,
            overlay.then_some(yaw_target),
        ),
        Command::Cmm { state, mjcf } => cmm(&state, mjcf.as_deref()),
        Command::Run { params, out } => run_one(&params, out.as_deref()),
        Command::Reproduce {
            params,
            out,
            threads,
        } => reproduce_all(&params, out.as_deref(), threads),
        Command::Features { image, json } => features(&image, json),
        Command::Bench {
            json,
            quick,
            samples,
        } => bench(json, quick, samples),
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
        data.reset_to_key(key)
            .expect("the key id comes from this model");
    }
    data.forward();
    data
}

fn check_output_dir(path: &Path) -> Result<()> {
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        if !dir.is_dir() {
            bail!(
                "cannot write '{}': '{}' {}",
                path.display(),
                dir.display(),
                if dir.exists() {
                    "is not a directory"
                } else {
                    "does not exist"
                }
            );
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
    overlay_yaw_target: Option<f64>,
) -> Result<()> {
    check_output_dir(out)?;
    if let Some(d) = depth {
        check_output_dir(d)?;
    }
    let (model, _) = load(mjcf)?;
    let cam = model.camera(camera)?;
    let mut data = initial_data(&model);
    let mut renderer =
        floatsim::mujoco::OffscreenRenderer::new(model.clone(), width, height, quality)?;
    let frame = renderer.render(&mut data, View::Camera(cam), depth.is_some())?;
    let mut image = frame_rgb(&frame);
    if let Some(yaw_target) = overlay_yaw_target {
        use floatsim::vision::features::{extract_full_frame, match_to, FeatureSettings};
        let robot = Coman::new(model.clone())?;
        if cam != robot.camera {
            bail!(
                "--overlay draws the on-board camera's features: use --camera {}",
                coman::CAMERA
            );
        }
        if !yaw_target.is_finite() {
            bail!("--yaw-target {yaw_target} must be a finite angle [rad]");
        }
        let camera = floatsim::vision::camera::CameraModel::from_fovy(
            model.camera_fovy_deg(cam),
            width,
            height,
        );
        let goal = floatsim::sim::goal::goal(
            &data,
            &robot,
            &camera,
            floatsim::sim::goal::GoalSpec::Yaw(yaw_target),
        )?;
        // Paired with the desired features as the servo pairs them (squared-distance assignment).
        let detected = extract_full_frame(&image, &FeatureSettings::default())
            .ok()
            .map(|b| match_to(b, &goal.desired_px).map(|b| b.centre));
        image =
            floatsim::vision::overlay::draw_features(&image, &goal.desired_px, detected.as_ref());
    }
    write_png(out, &image)?;
    if let Some(d) = depth {
        write_depth_png(d, &frame)?;
    }
    eprintln!(
        "wrote {}{}",
        out.display(),
        depth.map_or(String::new(), |d| format!(" and {}", d.display()))
    );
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
    let text = std::fs::read_to_string(state)
        .with_context(|| format!("cannot read state file '{}'", state.display()))?;
    let s: StateFile = serde_json::from_str(&text).with_context(|| {
        format!(
            "'{}' is not a state {{\"qpos\": [..], \"qvel\": [..]}}",
            state.display()
        )
    })?;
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
        bail!(
            "'{}': entry {i} of qpos/qvel is not a finite number",
            state.display()
        );
    }
    let robot = Coman::new(model.clone())?;
    let cfg = Configuration::new(model.clone(), &s.qpos)?;
    let map = CentroidalMomentum::new(robot.base).compute(&cfg);
    let qdot = nalgebra::DVector::from_vec(s.qvel);
    let h = map.momentum(&qdot);
    let rows: Vec<Vec<f64>> = (0..6)
        .map(|r| map.matrix.row(r).iter().copied().collect())
        .collect();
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

/// Set by Ctrl-C: the run stops at the next tick and writes complete files.
static INTERRUPT: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

fn install_interrupt() {
    let _ = ctrlc::set_handler(|| {
        if INTERRUPT.swap(true, std::sync::atomic::Ordering::SeqCst) {
            // A second Ctrl-C: the user really wants out.
            std::process::exit(130);
        }
        eprintln!("\nfloatsim: interrupted; finishing the files of what was simulated (Ctrl-C again to quit at once)");
    });
}

fn progress_bar(total: f64, label: &str) -> indicatif::ProgressBar {
    let bar = indicatif::ProgressBar::new((total * 10.0).round() as u64);
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "{prefix:>12} [{bar:30}] {msg} sim s, {elapsed} wall",
        )
        .expect("valid template")
        .progress_chars("=> "),
    );
    bar.set_prefix(label.to_string());
    bar
}

fn run_one(params: &RunParams, out: Option<&Path>) -> Result<()> {
    let scenario = params.scenario()?;
    // Check everything (stack, models, rates, goal) before creating a directory: bad input
    // must not leave a half-made run behind, which would also block that --out next time.
    let setup = Setup::new(scenario.clone())?;
    let dir = match out {
        Some(p) => RunDir::create(p)?,
        None => RunDir::next_free(Path::new("runs"), &slug(&scenario.stack))?,
    };
    install_interrupt();
    let bar = progress_bar(scenario.duration, "run");
    let outcome = run_setup(setup, &dir, &INTERRUPT, |t| {
        bar.set_position((t * 10.0).round() as u64);
        bar.set_message(format!("{t:.0}/{:.0}", scenario.duration));
    })?;
    bar.finish_and_clear();
    let s = &outcome.summary;
    println!("{}", dir.path().display());
    println!(
        "{}: visual error {:.1} → {:.2} px{}, base yaw commanded {:.1}° / measured {:.1}°, max |torso yaw|/limit {:.2}, CoM drift {:.3} mm, {:.1}× real time{}",
        s.stack,
        s.initial_visual_error_px,
        s.final_visual_error_px,
        s.converged_at_s.map_or(String::from(" (not converged)"), |t| format!(" (< 2 px from {t:.1} s)")),
        s.final_base_yaw_commanded_deg,
        s.final_base_yaw_measured_deg,
        s.max_torso_yaw_ratio,
        s.com_drift_mm,
        outcome.timing.realtime_factor,
        if s.interrupted { " — INTERRUPTED" } else { "" }
    );
    if s.qp_failures > 0 || s.features_lost_ticks > 0 {
        println!(
            "faults: {} control ticks held after a QP failure, {} control ticks without the four features (see \"events\" in summary.json)",
            s.qp_failures, s.features_lost_ticks
        );
    }
    if let Some(why) = &s.stopped_early {
        bail!(
            "the run stopped early: {why} (files in {} are complete up to then)",
            dir.path().display()
        );
    }
    if s.interrupted {
        return interrupted(s.sim_time_s, dir.path());
    }
    Ok(())
}

/// Exit status of an interrupted run (128 + SIGINT, as shells report it), after saying so.
fn interrupted(t: f64, dir: &Path) -> Result<()> {
    eprintln!(
        "floatsim: interrupted at t = {t} s; the files in {} are complete up to then (\"interrupted\": true in summary.json)",
        dir.display()
    );
    Err(ExitCode(130).into())
}

fn reproduce_all(params: &RunParams, out: Option<&Path>, threads: Option<usize>) -> Result<()> {
    use floatsim::sim::reproduce::{combined_summary, reproduce, PAPER_STACKS};
    if params.stack.is_some() {
        bail!("reproduce runs the paper's four stacks; use `floatsim run --stack ...` for another one");
    }
    if params.mjcf.is_some() {
        bail!(
            "reproduce runs the built-in scenes (free-floating, and feet-held for S_VS-CONT); use --controller-mjcf for a model-mismatch study, or `floatsim run --mjcf ... --stack ...` for one stack in another scene"
        );
    }
    let scenario = params.scenario()?;
    // As in `run`: every stack's setup is checked before a directory is made.
    for (name, stack) in PAPER_STACKS {
        Setup::new(Scenario {
            stack: stack.to_string(),
            ..scenario.clone()
        })
        .with_context(|| format!("cannot set up {name} = {stack}"))?;
    }
    let dir = match out {
        Some(p) => RunDir::create(p)?,
        None => RunDir::next_free(Path::new("runs"), "reproduce")?,
    };
    install_interrupt();
    let threads =
        threads.unwrap_or_else(|| std::thread::available_parallelism().map_or(2, |n| n.get()));
    let multi = indicatif::MultiProgress::new();
    let bars: Vec<(String, indicatif::ProgressBar)> = PAPER_STACKS
        .iter()
        .map(|(n, _)| (n.to_string(), multi.add(progress_bar(scenario.duration, n))))
        .collect();
    let start = std::time::Instant::now();
    let runs = reproduce(
        &scenario,
        &PAPER_STACKS,
        &dir,
        threads,
        &INTERRUPT,
        &|name, t| {
            if let Some((_, b)) = bars.iter().find(|(n, _)| n == name) {
                b.set_position((t * 10.0).round() as u64);
                b.set_message(format!("{t:.0}/{:.0}", scenario.duration));
            }
        },
    )?;
    let wall = start.elapsed().as_secs_f64();
    for (_, b) in &bars {
        b.finish_and_clear();
    }
    dir.write("summary.json", combined_summary(&runs).as_bytes())?;
    floatsim::sim::reproduce::write_report(&dir, &runs, wall, threads)?;
    println!("{}", dir.path().display());
    for r in &runs {
        match &r.outcome {
            Ok(o) => {
                let s = &o.summary;
                println!(
                    "{:<11} error {:>6.1} → {:>7.2} px  converged {:>6}  base yaw cmd {:>8.1}° meas {:>7.1}°  torso yaw {:>4.0}% of limit  CoM drift {:.3} mm",
                    r.name,
                    s.initial_visual_error_px,
                    s.final_visual_error_px,
                    s.converged_at_s.map_or(String::from("never"), |t| format!("{t:.1} s")),
                    s.final_base_yaw_commanded_deg,
                    s.final_base_yaw_measured_deg,
                    100.0 * s.max_torso_yaw_ratio,
                    s.com_drift_mm
                );
            }
            Err(e) => println!("{:<11} FAILED: {e}", r.name),
        }
    }
    println!(
        "wall time {wall:.1} s on {threads} threads; report: {}",
        dir.file("report.html").display()
    );
    if runs.iter().any(|r| r.outcome.is_err()) {
        bail!("some runs failed (see above)");
    }
    if let Some(t) = runs
        .iter()
        .filter_map(|r| r.outcome.as_ref().ok())
        .filter(|o| o.summary.interrupted)
        .map(|o| o.summary.sim_time_s)
        .reduce(f64::min)
    {
        return interrupted(t, dir.path());
    }
    Ok(())
}

fn features(path: &Path, json: bool) -> Result<()> {
    use floatsim::vision::features::{extract_full_frame, FeatureSettings, VisionError};
    let img = match image::open(path) {
        Ok(i) => i.to_rgb8(),
        Err(e) => {
            eprintln!(
                "floatsim: error: '{}' is not a readable image: {e}",
                path.display()
            );
            return Err(ExitCode(2).into());
        }
    };
    match extract_full_frame(&img, &FeatureSettings::default()) {
        Ok(blobs) => {
            if json {
                let points: Vec<_> = blobs.iter().map(|b| serde_json::json!({"u": b.centre.u, "v": b.centre.v, "area_px": b.area_px})).collect();
                println!(
                    "{}",
                    serde_json::to_string_pretty(&serde_json::json!({ "points": points }))?
                );
            } else {
                for (i, b) in blobs.iter().enumerate() {
                    println!(
                        "{i}: u = {:.3} px, v = {:.3} px, area {:.1} px²",
                        b.centre.u, b.centre.v, b.area_px
                    );
                }
            }
            Ok(())
        }
        Err(VisionError::FeaturesLost { found }) => {
            eprintln!(
                "floatsim: features lost: found {found} green blobs in '{}', need exactly 4",
                path.display()
            );
            Err(ExitCode(3).into())
        }
        Err(e) => Err(e.into()),
    }
}

fn bench(json: bool, quick: bool, samples: usize) -> Result<()> {
    use floatsim::bench::{time, Workloads};
    if samples < 10 {
        bail!("--samples {samples}: at least 10 are needed for percentiles");
    }
    let mut w = Workloads::new()?;
    let mut rows: Vec<(&str, floatsim::bench::Stats)> = vec![
        ("cmm", time(samples, || w.cmm())),
        ("jacobians", time(samples, || w.jacobians())),
        ("qp_level", time(samples, || w.qp_level())),
        (
            "qp_level_clarabel",
            time(samples / 4, || w.qp_level_clarabel()),
        ),
        ("control_tick", time(samples, || w.control_tick())),
        ("features", time(samples / 10, || w.features())),
        ("render", time(samples / 10, || w.render())),
        ("physics_step", time(samples, || w.physics_step())),
    ];
    // A default S_VS-P-CMC run of 20 simulated seconds, images off (they are written after the loop).
    let tmp = std::env::temp_dir().join(format!("floatsim-bench-{}", std::process::id()));
    let dir = RunDir::create(&tmp.join("run"))?;
    let scenario = Scenario {
        duration: 20.0,
        images: false,
        ..Scenario::default()
    };
    let outcome = run_experiment(scenario, &dir, &INTERRUPT, |_| {})?;
    let realtime = outcome.timing.realtime_factor;
    let in_run = outcome.timing.control_tick_us.clone();
    let reproduce_wall = if quick {
        None
    } else {
        let exe = std::env::current_exe()?;
        let start = std::time::Instant::now();
        let status = std::process::Command::new(exe)
            .args(["reproduce", "--out"])
            .arg(tmp.join("reproduce"))
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::null())
            .status()?;
        if !status.success() {
            bail!("`floatsim reproduce` failed during the benchmark");
        }
        Some(start.elapsed().as_secs_f64())
    };
    let _ = std::fs::remove_dir_all(&tmp);
    rows.push((
        "experiment",
        floatsim::bench::Stats {
            median_us: outcome.timing.wall_time_s * 1e6 / 20.0,
            p90_us: f64::NAN,
            p99_us: f64::NAN,
            samples: 1,
        },
    ));
    if json {
        let mut map = serde_json::Map::new();
        for (name, s) in &rows {
            let mut v = serde_json::to_value(s)?;
            if *name == "experiment" {
                v["realtime_factor"] = serde_json::json!(realtime);
                v["reproduce_wall_s"] = serde_json::json!(reproduce_wall);
                v["control_tick_in_run_us"] = serde_json::to_value(&in_run)?;
            }
            map.insert(name.to_string(), v);
        }
        println!("{}", serde_json::to_string_pretty(&map)?);
    } else {
        println!(
            "{:<18} {:>12} {:>12} {:>12}",
            "workload", "median [µs]", "p90 [µs]", "p99 [µs]"
        );
        for (name, s) in &rows {
            if *name == "experiment" {
                continue;
            }
            println!(
                "{:<18} {:>12.1} {:>12.1} {:>12.1}",
                name, s.median_us, s.p90_us, s.p99_us
            );
        }
        println!("experiment: default S_VS-P-CMC at {realtime:.1}× real time (wall per simulated second {:.0} ms)", 1000.0 / realtime);
        println!(
            "control ticks in that run: median {:.1} µs, p90 {:.1}, p99 {:.1}, max {:.1}",
            in_run.median, in_run.p90, in_run.p99, in_run.max
        );
        match reproduce_wall {
            Some(t) => println!("reproduce: {t:.1} s wall for the four 60 s stacks"),
            None => println!("reproduce: not timed (--quick)"),
        }
    }
    Ok(())
}
