//! The co-simulation loop: MuJoCo steps the physics, the camera renders what the robot sees,
//! the controller turns features into `q̇*`, and MuJoCo's ground truth is recorded.

use std::sync::atomic::{AtomicBool, Ordering};

use image::RgbImage;
use nalgebra::{UnitQuaternion, Vector3};

use crate::control::context::Observation;
use crate::control::error::ControlError;
use crate::control::qp::{QpStatus, SolvePath};
use crate::control::tasks::visual_servo::FeatureMeasurement;
use crate::mujoco::{
    take_warnings, Data, Frame, MujocoError, ObjectId, OffscreenRenderer, RenderQuality, View,
};
use crate::report::record::{append, header, Row};
use crate::report::summary::{Summary, SummaryBuilder};
use crate::robot::centroidal::subtree_momentum;
use crate::robot::coman::{self, Coman};
use crate::robot::frames::{isometry_from_pos_quat, yaw};
use crate::sim::setup::Setup;
use crate::vision::features::{Blob, FeatureExtractor, FeatureSettings, VisionError};
use crate::vision::pixel::PixelPoint;

/// A joint faster than this [rad/s] means the physics has run away.
const RUNAWAY_SPEED: f64 = 100.0;

/// At most this many frames in the animation (a 60 s run at 10 Hz keeps every other one).
const ANIMATION_FRAMES: usize = 600;

/// A camera frame kept for the report, with what was detected in it.
#[derive(Debug, Clone)]
pub struct Snapshot {
    /// Simulated time [s].
    pub time: f64,
    /// The image.
    pub image: RgbImage,
    /// Detected features, if any.
    pub detected: Option<[PixelPoint; 4]>,
}

/// What a run produced (the files are written by `report::run_dir`).
pub struct RunResult {
    /// The figures.
    pub summary: Summary,
    /// `timeseries.csv`.
    pub csv: String,
    /// First and last camera frames.
    pub first_frame: Option<Snapshot>,
    /// The last camera frame.
    pub last_frame: Option<Snapshot>,
    /// Downscaled camera frames for the animation.
    pub animation: Vec<RgbImage>,
    /// External views at a few instants (time, image).
    pub external: Vec<(f64, RgbImage)>,
    /// The hinge names (columns of the CSV).
    pub hinges: Vec<String>,
    /// Wall time of each control tick [µs] (controller step only).
    pub control_tick_us: Vec<f64>,
}

/// Trouble that ends a run early (the files written so far stay valid).
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// The renderer.
    #[error(transparent)]
    Mujoco(#[from] MujocoError),
    /// The feature extractor's settings.
    #[error(transparent)]
    Vision(#[from] VisionError),
}

/// Callbacks a caller can hook into a run.
pub trait Observer {
    /// Called every simulated second with the time [s].
    fn progress(&mut self, _t: f64) {}
    /// Called with the CSV and summary so far, every `checkpoint_s` of simulated time.
    fn checkpoint(&mut self, _csv: &str, _summary: &Summary) {}
}

/// An observer that does nothing.
pub struct Silent;
impl Observer for Silent {}

/// Ground truth at one instant, from MuJoCo.
#[derive(Clone)]
struct Measured {
    base: [f64; 7],
    com: Vector3<f64>,
    linear: f64,
    angular: f64,
    camera_heading: f64,
}

fn measure(physics: &mut Data, robot: &Coman) -> Measured {
    // After mj_step the positions are new but the derived quantities are not: recompute
    // just what the ground truth reads (no collision or constraint work).
    physics.kinematics();
    physics.com_pos();
    physics.com_vel();
    physics.subtree_vel();
    // The camera pose too: the frame rendered at this tick must be seen from this state.
    physics.camlight();
    let b = robot.base.index();
    let q = physics.qpos();
    let base: [f64; 7] = std::array::from_fn(|i| q[robot.base_qpos + i]);
    let c = &physics.subtree_com()[3 * b..3 * b + 3];
    let h = subtree_momentum(physics, robot.base);
    let cam = robot.camera.index();
    let m = &physics.cam_xmat()[9 * cam..9 * cam + 9];
    // Line of sight is the camera's −z axis (third column of the row-major matrix).
    let heading = (-m[5]).atan2(-m[2]);
    Measured {
        base,
        com: Vector3::new(c[0], c[1], c[2]),
        linear: h.fixed_rows::<3>(0).norm(),
        angular: h.fixed_rows::<3>(3).norm(),
        camera_heading: heading,
    }
}

/// Keeps an angle continuous across ±π.
#[derive(Debug, Clone, Copy)]
struct Unwrap {
    last: f64,
    total: f64,
}

impl Unwrap {
    fn new(a: f64) -> Self {
        Unwrap { last: a, total: a }
    }
    fn update(&mut self, a: f64) -> f64 {
        let d = (a - self.last + std::f64::consts::PI).rem_euclid(2.0 * std::f64::consts::PI)
            - std::f64::consts::PI;
        self.last = a;
        self.total += d;
        self.total
    }
}

fn quat(p: &[f64; 7]) -> UnitQuaternion<f64> {
    isometry_from_pos_quat(&p[..3], &p[3..]).rotation
}

fn status_word(path: SolvePath, almost: bool) -> String {
    match (path, almost) {
        (SolvePath::FastPath, _) => "fast".into(),
        (SolvePath::ActiveSet, _) => "active-set".into(),
        (SolvePath::Clarabel, false) => "clarabel".into(),
        (SolvePath::Clarabel, true) => "clarabel-almost".into(),
    }
}

/// Depth at a pixel of a frame [m] (nearest pixel, clamped to the image).
fn depth_at(frame: &Frame, p: PixelPoint) -> f64 {
    frame.depth_at(p.u.round().max(0.0) as usize, p.v.round().max(0.0) as usize)
}

/// Runs the experiment to its end, to an interruption, or to physics trouble.
pub fn run(
    setup: Setup,
    interrupt: &AtomicBool,
    observer: &mut dyn Observer,
) -> Result<RunResult, RunError> {
    let Setup {
        scenario,
        stack,
        physics_model,
        mut physics,
        robot,
        clock,
        camera,
        goal,
        mut controller,
        feet_held,
        mut contacts,
    } = setup;
    let quality = if scenario.render_quality_high {
        RenderQuality::High
    } else {
        RenderQuality::Fast
    };
    let (w, h) = (camera.width, camera.height);
    let mut renderer = OffscreenRenderer::new(physics_model.clone(), w, h, quality)?;
    let mut extractor = FeatureExtractor::new(FeatureSettings::default())?;
    extractor.reset_to(goal.desired_px);

    let hinges: Vec<String> = robot.hinges.iter().map(|h| h.name.clone()).collect();
    let levels = stack.levels.len();
    let mut csv = header(&hinges, levels);
    let mut builder = SummaryBuilder::new(stack.to_string());
    let torso_yaw = robot
        .hinge(coman::TORSO_YAW)
        .map_err(RunError::Mujoco)?
        .clone();
    let torso_limit = torso_yaw.range.0.abs().max(torso_yaw.range.1.abs());
    let feet: Vec<usize> = if feet_held {
        coman::FEET
            .iter()
            .filter_map(|f| physics_model.body(f).ok())
            .map(|b| b.index())
            .collect()
    } else {
        Vec::new()
    };
    let feet0: Vec<Vector3<f64>> = feet
        .iter()
        .map(|&b| Vector3::from_column_slice(&physics.xpos()[3 * b..3 * b + 3]))
        .collect();

    let total_ticks = clock.ticks(scenario.duration);
    let m0 = measure(&mut physics, &robot);
    let com0 = m0.com;
    let cmd_com0 = controller.configuration().com(robot.base);
    let mut cmd_yaw = Unwrap::new(yaw(&quat(&m0.base)));
    let mut meas_yaw = Unwrap::new(yaw(&quat(&m0.base)));
    let mut cam_heading = Unwrap::new(m0.camera_heading);
    let heading0 = m0.camera_heading;

    let mut features: Option<FeatureMeasurement> = None;
    let mut detected_px: Option<[PixelPoint; 4]>;
    let mut feature_errors = [f64::NAN; 4];
    let mut visual_error = f64::NAN;
    let mut last_status: Vec<String> = vec!["-".into(); levels];
    let mut commanded_momentum = 0.0;
    let mut first_frame = None;
    let mut last_frame = None;
    let mut animation = Vec::new();
    let external_every = total_ticks / 3;
    let mut external = Vec::new();
    let checkpoint_every = clock.ticks(10.0).max(1);
    let mut lost = false;
    let mut tick_us: Vec<f64> =
        Vec::with_capacity(total_ticks as usize / clock.control_every as usize + 1);
    let mut animation_stride: u64 = 2;
    let mut failing = false;

    let mut tick: u64 = 0;
    loop {
        let t = clock.time(tick);
        let m = if tick == 0 {
            m0.clone()
        } else {
            measure(&mut physics, &robot)
        };
        // Physics trouble ends the run with what was recorded so far.
        let warnings = take_warnings();
        let diverged = physics
            .qpos()
            .iter()
            .chain(physics.qvel())
            .any(|v| !v.is_finite());
        let runaway = robot
            .hinges
            .iter()
            .find(|h| physics.qvel()[h.dof].abs() > RUNAWAY_SPEED);
        if diverged || runaway.is_some() || !warnings.is_empty() {
            builder.summary.stopped_early = Some(if !warnings.is_empty() {
                format!("MuJoCo warning at t = {t} s: {}", warnings.join("; "))
            } else if diverged {
                format!("the physics state became NaN/infinite at t = {t} s")
            } else {
                let h = runaway.expect("checked above");
                format!(
                    "joint {} ran away (|q̇| = {:.0} rad/s > {RUNAWAY_SPEED} rad/s) at t = {t} s",
                    h.name,
                    physics.qvel()[h.dof].abs()
                )
            });
            break;
        }
        let at_end = tick >= total_ticks;
        let interrupted = interrupt.load(Ordering::Relaxed);

        // Camera: what the robot sees in the physics state.
        if tick.is_multiple_of(clock.camera_every) {
            let frame = renderer.render(&mut physics, View::Camera(robot.camera), true)?;
            let image =
                RgbImage::from_raw(w as u32, h as u32, frame.rgb.clone()).expect("frame is w·h·3");
            match extractor.extract(&image) {
                Ok(blobs) => {
                    let px: [PixelPoint; 4] = blobs.map(|b: Blob| b.centre);
                    let points = px.map(|p| camera.normalize(p));
                    let depths = px.map(|p| depth_at(&frame, p));
                    features = Some(FeatureMeasurement { points, depths });
                    detected_px = Some(px);
                    feature_errors = std::array::from_fn(|i| px[i].distance(goal.desired_px[i]));
                    visual_error = feature_errors.iter().sum::<f64>() / 4.0;
                    builder.visual_error(t, visual_error);
                    if lost {
                        builder.event(t, "features back: visual servoing resumes".into());
                    }
                    lost = false;
                }
                Err(VisionError::FeaturesLost { found }) => {
                    if !lost {
                        builder.event(
                            t,
                            format!("features lost: {found} blobs in view; VS dropped"),
                        );
                    }
                    lost = true;
                    features = None;
                    detected_px = None;
                    feature_errors = [f64::NAN; 4];
                    visual_error = f64::NAN;
                }
                Err(e) => return Err(e.into()),
            }
            let snap = || Snapshot {
                time: t,
                image: image.clone(),
                detected: detected_px,
            };
            if first_frame.is_none() {
                first_frame = Some(snap());
            }
            last_frame = Some(snap());
            let frame_index = tick / clock.camera_every;
            if scenario.images && frame_index.is_multiple_of(animation_stride) {
                animation.push(image::imageops::thumbnail(
                    &image,
                    w as u32 / 2,
                    h as u32 / 2,
                ));
                // Bounded memory on long runs: past the cap keep every other frame and
                // halve the frame rate from then on.
                if animation.len() >= ANIMATION_FRAMES {
                    let mut k = 0;
                    animation.retain(|_| {
                        k += 1;
                        k % 2 == 1
                    });
                    animation_stride *= 2;
                }
            }
        }
        if scenario.images
            && (tick == 0 || at_end || (external_every > 0 && tick.is_multiple_of(external_every)))
            && external.len() < 4
        {
            // From the front-left inside the cabin (it is 4 m across), looking at the CoM.
            let c = m.com;
            let view = View::Orbit {
                lookat: [c.x, c.y, c.z + 0.1],
                distance: 1.9,
                azimuth: 150.0,
                elevation: -15.0,
            };
            let frame = renderer.render(&mut physics, view, false)?;
            external.push((
                t,
                RgbImage::from_raw(w as u32, h as u32, frame.rgb).expect("frame is w·h·3"),
            ));
        }

        // Ground truth vs command, every control tick.
        let cfg_q = controller.configuration().qpos();
        let commanded_base: [f64; 7] = std::array::from_fn(|i| cfg_q[robot.base_qpos + i]);
        let (qc, qm) = (quat(&commanded_base), quat(&m.base));
        let cy = cmd_yaw.update(yaw(&qc)).to_degrees();
        let my = meas_yaw.update(yaw(&qm)).to_degrees();
        let orientation_error = (qc * qm.inverse()).angle().to_degrees();
        let camera_yaw = (cam_heading.update(m.camera_heading) - heading0).to_degrees();
        let torso = physics.qpos()[torso_yaw.qpos];
        let pairs = contacts.pairs(&physics);
        let feet_drift = feet
            .iter()
            .zip(&feet0)
            .map(|(&b, p0)| {
                (Vector3::from_column_slice(&physics.xpos()[3 * b..3 * b + 3]) - p0).norm() * 1000.0
            })
            .fold(if feet.is_empty() { f64::NAN } else { 0.0 }, f64::max);
        {
            let s = &mut builder.summary;
            s.sim_time_s = t;
            SummaryBuilder::max(&mut s.max_base_yaw_error_deg, (cy - my).abs());
            SummaryBuilder::max(&mut s.max_base_orientation_error_deg, orientation_error);
            s.final_base_yaw_commanded_deg = cy;
            s.final_base_yaw_measured_deg = my;
            s.final_camera_yaw_measured_deg = camera_yaw;
            SummaryBuilder::max(&mut s.com_drift_mm, (m.com - com0).norm() * 1000.0);
            SummaryBuilder::max(
                &mut s.commanded_com_drift_mm,
                (controller.configuration().com(robot.base) - cmd_com0).norm() * 1000.0,
            );
            SummaryBuilder::max(&mut s.max_linear_momentum, m.linear);
            SummaryBuilder::max(&mut s.max_angular_momentum, m.angular);
            SummaryBuilder::max(&mut s.max_torso_yaw_rad, torso.abs());
            s.max_torso_yaw_ratio = s.max_torso_yaw_rad / torso_limit;
            if !feet.is_empty() {
                let f = s.feet_drift_mm.get_or_insert(0.0);
                SummaryBuilder::max(f, feet_drift);
            }
        }
        builder.contacts(&pairs);

        let log_now = tick.is_multiple_of(clock.log_every) || at_end || interrupted;
        if log_now {
            let q = physics.qpos();
            let cq = controller.configuration().qpos();
            let row = Row {
                time: t,
                commanded_base,
                measured_base: m.base,
                commanded_base_yaw_deg: cy,
                measured_base_yaw_deg: my,
                base_orientation_error_deg: orientation_error,
                measured_com: [m.com.x, m.com.y, m.com.z],
                measured_linear_momentum: m.linear,
                measured_angular_momentum: m.angular,
                commanded_momentum,
                visual_error_px: visual_error,
                feature_errors_px: feature_errors,
                features_lost: lost,
                qp_status: last_status.clone(),
                contacts: (pairs.len(), pairs.join(";")),
                measured_joints: robot.hinges.iter().map(|h| q[h.qpos]).collect(),
                commanded_joints: robot.hinges.iter().map(|h| cq[h.qpos]).collect(),
                feet_drift_mm: feet_drift,
            };
            append(&mut csv, &row, levels);
        }
        if at_end || interrupted {
            builder.summary.interrupted = interrupted && !at_end;
            break;
        }
        if tick > 0 && tick.is_multiple_of(checkpoint_every) {
            observer.checkpoint(&csv, &builder.summary);
        }
        if tick.is_multiple_of(clock.physics_hz) {
            observer.progress(t);
        }

        // Control: solve on the controller's own configuration, integrate, send joint references.
        if tick.is_multiple_of(clock.control_every) {
            if lost {
                builder.summary.features_lost_ticks += 1;
            }
            let started = std::time::Instant::now();
            let stepped = controller.step(&Observation { features });
            // Wall-clock only: it goes to timing.json, never into the repeatable outputs.
            tick_us.push(started.elapsed().as_secs_f64() * 1e6);
            match stepped {
                Ok(cmd) => {
                    last_status = (0..levels)
                        .map(|l| {
                            cmd.levels
                                .get(l)
                                .and_then(|r| r.as_ref())
                                .map_or("-".to_string(), |r| {
                                    status_word(r.path, r.status == QpStatus::AlmostSolved)
                                })
                        })
                        .collect();
                    if failing {
                        builder.event(t, "QP solved again: control resumes".into());
                        failing = false;
                    }
                    commanded_momentum = cmd.momentum.norm();
                    SummaryBuilder::max(
                        &mut builder.summary.max_commanded_momentum,
                        commanded_momentum,
                    );
                }
                Err(ControlError::Qp { level, source }) => {
                    let message = source.to_string();
                    // Hold: zero velocity this tick (the commanded posture stays), log, go on.
                    builder.summary.qp_failures += 1;
                    // One event per streak of failures (all of them are counted).
                    if !failing {
                        builder.event(t, format!("QP failed at level {level}: {message}; holding"));
                    }
                    failing = true;
                    last_status = vec!["hold".into(); levels];
                    commanded_momentum = 0.0;
                }
                Err(other) => {
                    builder.summary.stopped_early =
                        Some(format!("controller error at t = {t} s: {other}"));
                    break;
                }
            }
            let cq = controller.configuration().qpos();
            let ctrl = physics.ctrl_mut();
            for h in &robot.hinges {
                ctrl[h.actuator] = cq[h.qpos];
            }
        }
        physics.step();
        tick += 1;
    }
    Ok(RunResult {
        control_tick_us: tick_us,
        summary: builder.finish(),
        csv,
        first_frame,
        last_frame,
        animation,
        external,
        hinges,
    })
}
