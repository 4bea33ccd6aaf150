//! View: a picture of a scene at its initial state from one of its cameras, with the task's
//! desired and detected features drawn over it on request (the paper's Fig. 3); and pictures of
//! a logged run's instants from any camera or an orbit around the robot.

use std::sync::Arc;

use image::RgbImage;

use crate::config::goal::{goal, GoalSpec};
use crate::config::setup::SetupError;
use crate::mujoco::{
    Data, Frame, Model, MujocoError, ObjectId, OffscreenRenderer, RenderQuality, View,
};
use crate::report::image_io::frame_rgb;
use crate::robot::coman;
use crate::robot::parts::Robot;
use crate::vision::features::{extract_full_frame, match_to, FeatureSettings};
use crate::vision::overlay::draw_features;
use crate::vision::pinhole::CameraModel;

/// The farthest an orbit camera may be from the CoM [m], as far as goal positions may be:
/// much farther, the robot is below a pixel or past the far clipping plane.
const MAX_ORBIT_DISTANCE: f64 = 100.0;

/// Why a view cannot be rendered.
#[derive(Debug, thiserror::Error)]
pub enum ViewError {
    /// The model or the renderer.
    #[error(transparent)]
    Mujoco(#[from] MujocoError),
    /// The goal of the overlay.
    #[error(transparent)]
    Goal(#[from] SetupError),
    /// Anything else about the request.
    #[error("{0}")]
    Request(String),
    /// The logged run.
    #[error(transparent)]
    Replay(#[from] crate::runs::replay::ReplayError),
    /// Its scene.
    #[error(transparent)]
    Scene(#[from] crate::scene::SceneError),
    /// The scene around its robot.
    #[error(transparent)]
    Compose(#[from] crate::scene::compose::ComposeError),
}

/// Where a logged instant is seen from.
#[derive(Debug, Clone, PartialEq)]
pub enum Viewpoint {
    /// A camera of the model, by name (None: the robot's on-board camera).
    Camera(Option<String>),
    /// A free camera `distance` [m] from the robot's CoM, at `azimuth` and `elevation` [deg]
    /// (MuJoCo's convention: azimuth about world z, elevation negative when looking down).
    Orbit {
        /// [deg]
        azimuth: f64,
        /// [deg]
        elevation: f64,
        /// [m]
        distance: f64,
    },
}

impl Viewpoint {
    /// From a command line: `--orbit AZ EL DIST` if given, else the camera (None: the robot's).
    pub fn from_args(orbit: Option<&[f64]>, camera: Option<String>) -> Self {
        match orbit {
            Some([azimuth, elevation, distance]) => Viewpoint::Orbit {
                azimuth: *azimuth,
                elevation: *elevation,
                distance: *distance,
            },
            _ => Viewpoint::Camera(camera),
        }
    }
}

impl std::fmt::Display for Viewpoint {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Viewpoint::Camera(Some(name)) => write!(f, "camera {name}"),
            Viewpoint::Camera(None) => write!(f, "the robot's camera"),
            Viewpoint::Orbit {
                azimuth,
                elevation,
                distance,
            } => write!(
                f,
                "orbit camera at azimuth {azimuth}°, elevation {elevation}°, {distance} m from the CoM"
            ),
        }
    }
}

/// Renders a logged run's instants: its scene, a state to restore rows into, a renderer.
pub struct LoggedRenderer {
    names: crate::robot::parts::RobotNames,
    data: Data,
    renderer: OffscreenRenderer,
    view: Resolved,
    base: crate::mujoco::BodyId,
}

/// A viewpoint with its camera looked up.
enum Resolved {
    Camera(crate::mujoco::CameraId),
    /// Azimuth, elevation [deg], distance [m].
    Orbit(f64, f64, f64),
}

impl LoggedRenderer {
    /// For `run`, seen from `view`, `width × height` px at `quality`.
    pub fn new(
        run: &crate::runs::replay::LoggedRun,
        view: Viewpoint,
        width: usize,
        height: usize,
        quality: RenderQuality,
    ) -> Result<Self, ViewError> {
        let stack = crate::control::stack::Stack::parse(
            &run.scenario.stack,
            &crate::control::controller::vocabulary(),
        )
        .map_err(|e| ViewError::Request(e.to_string()))?;
        let scale = if quality == RenderQuality::High { 2 } else { 1 };
        let source = run.scenario.scene_source(&stack)?;
        let names = source.robot_names();
        let model = Arc::new(source.load_sized(
            Some(run.scenario.self_collision_mode()),
            (width * scale, height * scale),
        )?);
        let resolved = match view {
            Viewpoint::Camera(name) => {
                let cam = model.camera(name.as_deref().unwrap_or(&names.camera))?;
                model.pinhole_fovy_deg(cam)?;
                Resolved::Camera(cam)
            }
            Viewpoint::Orbit {
                azimuth,
                elevation,
                distance,
            } => {
                if !(distance.is_finite()
                    && distance > 0.0
                    && azimuth.is_finite()
                    && elevation.is_finite())
                {
                    return Err(ViewError::Request(format!(
                        "an orbit needs a finite azimuth and elevation [deg] and a distance > 0 [m], got {azimuth}, {elevation}, {distance}"
                    )));
                }
                if distance > MAX_ORBIT_DISTANCE {
                    return Err(ViewError::Request(format!(
                        "an orbit's distance {} m is out of range: valid > 0 and ≤ {MAX_ORBIT_DISTANCE} m",
                        crate::input::shown(distance)
                    )));
                }
                Resolved::Orbit(azimuth, elevation, distance)
            }
        };
        run.check_model(&model)?;
        let base = model.body(&names.base)?;
        let renderer = OffscreenRenderer::new(model.clone(), width, height, quality)?;
        Ok(LoggedRenderer {
            names,
            data: Data::new(model),
            renderer,
            view: resolved,
            base,
        })
    }

    /// The names of the run's robot.
    pub fn names(&self) -> &crate::robot::parts::RobotNames {
        &self.names
    }

    /// Puts `state` into the renderer's physics state, without rendering.
    pub fn restore(&mut self, state: &crate::runs::replay::LoggedState) {
        state.restore(&mut self.data);
    }

    /// The physics state last restored (body poses, camera poses).
    pub fn data(&self) -> &Data {
        &self.data
    }

    /// The picture of `state`.
    pub fn render(
        &mut self,
        state: &crate::runs::replay::LoggedState,
        with_depth: bool,
    ) -> Result<Frame, ViewError> {
        state.restore(&mut self.data);
        // External views with shadows (the robot's on the floor shows that it floats); a
        // model camera as the run rendered it.
        let shadows = matches!(self.view, Resolved::Orbit(..));
        let view = match self.view {
            Resolved::Camera(cam) => View::Camera(cam),
            Resolved::Orbit(azimuth, elevation, distance) => {
                let c = &self.data.subtree_com()[3 * self.base.index()..];
                View::Orbit {
                    lookat: [c[0], c[1], c[2]],
                    distance,
                    azimuth,
                    elevation,
                }
            }
        };
        Ok(self
            .renderer
            .render_lit(&mut self.data, view, with_depth, shadows)?)
    }
}

/// A state at the initial posture: keyframe `initial` if the model has it, else qpos0; after mj_forward.
pub fn initial_data(model: &Arc<Model>) -> Data {
    let mut data = Data::new(model.clone());
    if let Ok(key) = model.key(coman::INITIAL_KEY) {
        data.reset_to_key(key)
            .expect("the key id comes from this model");
    }
    data.forward();
    data
}

/// The rendered frame and the image to save (the frame's RGB, with the overlay if asked).
pub struct Rendered {
    /// RGB and depth as rendered.
    pub frame: Frame,
    /// The picture to save.
    pub image: RgbImage,
}

/// Renders `camera` of `model` at its initial state, `width × height` px at `quality`; with
/// `overlay_yaw_target` [rad], draws the desired features of that task (red) and the detected
/// ones (green), paired as the servo pairs them.
pub fn render_initial(
    model: &Arc<Model>,
    names: &crate::robot::parts::RobotNames,
    camera: Option<&str>,
    width: usize,
    height: usize,
    quality: RenderQuality,
    with_depth: bool,
    overlay_yaw_target: Option<f64>,
) -> Result<Rendered, ViewError> {
    let cam = model.camera(camera.unwrap_or(&names.camera))?;
    model.pinhole_fovy_deg(cam)?;
    let mut data = initial_data(model);
    let mut renderer = OffscreenRenderer::new(model.clone(), width, height, quality)?;
    let frame = renderer.render(&mut data, View::Camera(cam), with_depth)?;
    let mut image = frame_rgb(&frame);
    if let Some(yaw_target) = overlay_yaw_target {
        let robot = Robot::new(model.clone(), names)?;
        if cam != robot.camera {
            return Err(ViewError::Request(format!(
                "--overlay draws the on-board camera's features: use --camera {}",
                names.camera
            )));
        }
        if !yaw_target.is_finite() {
            return Err(ViewError::Request(format!(
                "--yaw-target {yaw_target} must be a finite angle [rad]"
            )));
        }
        let intrinsics = CameraModel::from_fovy(model.camera_fovy_deg(cam), width, height);
        let goal = goal(&data, &robot, &intrinsics, GoalSpec::Yaw(yaw_target))?;
        let detected = extract_full_frame(&image, &FeatureSettings::default())
            .ok()
            .map(|b| match_to(b, &goal.desired_px).map(|b| b.centre));
        image = draw_features(&image, &goal.desired_px, detected.as_ref());
    }
    Ok(Rendered { frame, image })
}
