//! View: a picture of a scene at its initial state from one of its cameras, with the task's
//! desired and detected features drawn over it on request (the paper's Fig. 3).

use std::sync::Arc;

use image::RgbImage;

use crate::mujoco::{Data, Frame, Model, MujocoError, OffscreenRenderer, RenderQuality, View};
use crate::report::image_io::frame_rgb;
use crate::robot::coman::{self, Coman};
use crate::sim::goal::{goal, GoalSpec};
use crate::sim::setup::SetupError;
use crate::vision::camera::CameraModel;
use crate::vision::features::{extract_full_frame, match_to, FeatureSettings};
use crate::vision::overlay::draw_features;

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
    camera: &str,
    width: usize,
    height: usize,
    quality: RenderQuality,
    with_depth: bool,
    overlay_yaw_target: Option<f64>,
) -> Result<Rendered, ViewError> {
    let cam = model.camera(camera)?;
    model.pinhole_fovy_deg(cam)?;
    let mut data = initial_data(model);
    let mut renderer = OffscreenRenderer::new(model.clone(), width, height, quality)?;
    let frame = renderer.render(&mut data, View::Camera(cam), with_depth)?;
    let mut image = frame_rgb(&frame);
    if let Some(yaw_target) = overlay_yaw_target {
        let robot = Coman::new(model.clone())?;
        if cam != robot.camera {
            return Err(ViewError::Request(format!(
                "--overlay draws the on-board camera's features: use --camera {}",
                coman::CAMERA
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
