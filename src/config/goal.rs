//! Goal: the task's geometry — where the camera starts, where it should end, and what it should see there.

use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};

use crate::config::setup::SetupError;
use crate::control::tasks::visual_servo::FeatureMeasurement;
use crate::mujoco::{Data, ObjectId};
use crate::robot::coman;
use crate::robot::frames::isometry_from_mujoco;
use crate::robot::parts::Robot;
use crate::vision::features::angle_order;
use crate::vision::pinhole::{mujoco_camera_from_optical, CameraModel, ImagePoint};
use crate::vision::pixel::PixelPoint;

/// The task's geometry: where the camera starts, where it should end, and what it should see there.
#[derive(Debug, Clone)]
pub struct Goal {
    /// Optical-frame pose of the camera at the start.
    pub world_from_optical_initial: Isometry3<f64>,
    /// Optical-frame pose the task asks for: the initial one turned by the yaw target about the
    /// world vertical through the initial CoM.
    pub world_from_optical_goal: Isometry3<f64>,
    /// The pattern's dots in the world [m], in feature order.
    pub dots_world: [Point3<f64>; 4],
    /// `s_d` with depths `Z_d`.
    pub desired: FeatureMeasurement,
    /// `s_d` in pixels.
    pub desired_px: [PixelPoint; 4],
}

/// Where the task wants the camera.
#[derive(Debug, Clone, Copy)]
pub enum GoalSpec {
    /// The initial camera pose turned by this angle [rad] about the world vertical through the initial CoM.
    Yaw(f64),
    /// A camera pose in the world, MuJoCo's camera convention (looks along −z, y up).
    CameraPose(Isometry3<f64>),
}

impl GoalSpec {
    /// The goal a run's parameters ask for: its goal camera pose, else its yaw target.
    pub fn of(scenario: &crate::config::scenario::Scenario) -> Self {
        match scenario.goal_camera_pose {
            Some(p) => GoalSpec::CameraPose(crate::robot::frames::isometry_from_pos_quat(
                &p[..3],
                &p[3..],
            )),
            None => GoalSpec::Yaw(scenario.yaw_target),
        }
    }
}

impl std::fmt::Display for GoalSpec {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            GoalSpec::Yaw(yaw) => write!(f, "yaw target {yaw} rad"),
            GoalSpec::CameraPose(p) => write!(
                f,
                "goal camera pose at {:?} m",
                p.translation.vector.as_slice()
            ),
        }
    }
}

/// Optical-frame pose of a MuJoCo camera in the world (from `cam_xpos`, `cam_xmat`).
pub fn camera_optical_pose(data: &Data, camera: usize) -> Isometry3<f64> {
    isometry_from_mujoco(
        &data.cam_xpos()[3 * camera..],
        &data.cam_xmat()[9 * camera..],
    ) * mujoco_camera_from_optical()
}

/// The goal camera pose and the desired features, from the physics state at t = 0.
pub fn goal(
    physics: &Data,
    robot: &Robot,
    camera: &CameraModel,
    spec: GoalSpec,
) -> Result<Goal, SetupError> {
    let initial = camera_optical_pose(physics, robot.camera.index());
    let goal_pose = match spec {
        GoalSpec::Yaw(yaw_target) => {
            let c = &physics.subtree_com()[3 * robot.base.index()..];
            let com = Vector3::new(c[0], c[1], c[2]);
            let turn = Translation3::from(com)
                * UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw_target)
                * Translation3::from(-com);
            Isometry3::from(turn) * initial
        }
        GoalSpec::CameraPose(world_from_camera) => world_from_camera * mujoco_camera_from_optical(),
    };
    let sites = robot.pattern_dots()?;
    let dots: [Point3<f64>; 4] = std::array::from_fn(|i| {
        let p = &physics.site_xpos()[3 * sites[i].index()..];
        Point3::new(p[0], p[1], p[2])
    });
    let mut projected = Vec::new();
    for (i, d) in dots.iter().enumerate() {
        let (p, z) = camera.project(&goal_pose, d).ok_or_else(|| {
            SetupError::Scene(format!(
                "pattern dot {} is behind the goal camera pose ({spec})",
                coman::PATTERN_DOTS[i]
            ))
        })?;
        if !camera.contains(camera.to_pixel(p)) {
            return Err(SetupError::Scene(format!(
                "pattern dot {} is outside the image at the goal camera pose ({spec}): the task is not feasible",
                coman::PATTERN_DOTS[i]
            )));
        }
        projected.push((p, z));
    }
    let px: [PixelPoint; 4] = std::array::from_fn(|i| camera.to_pixel(projected[i].0));
    let order = angle_order(&px);
    let points: [ImagePoint; 4] = order.map(|i| projected[i].0);
    let depths: [f64; 4] = order.map(|i| projected[i].1);
    Ok(Goal {
        world_from_optical_initial: initial,
        world_from_optical_goal: goal_pose,
        dots_world: order.map(|i| dots[i]),
        desired: FeatureMeasurement { points, depths },
        desired_px: order.map(|i| px[i]),
    })
}
