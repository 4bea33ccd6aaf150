//! Setup: everything a run needs, built and checked from a Scenario before the first step.

use std::sync::Arc;

use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};

use crate::control::controller::{vocabulary, Controller, ControllerSettings};
use crate::control::stack::Stack;
use crate::control::tasks::visual_servo::{FeatureMeasurement, VisualServoTask};
use crate::mujoco::{Data, Model, MujocoError};
use crate::robot::coman::{self, Coman};
use crate::robot::configuration::FrameRef;
use crate::robot::frames::{isometry_from_mujoco, isometry_from_pos_quat};
use crate::scene::SceneSource;
use crate::sim::clock::Clock;
use crate::sim::contact_probe::ContactProbe;
use crate::sim::scenario::{Scenario, SceneChoice};
use crate::vision::camera::{mujoco_camera_from_optical, CameraModel, ImagePoint};
use crate::vision::pixel::PixelPoint;

/// Image size of the on-board camera [px] (Xtion RGB, as in the paper).
pub const IMAGE_SIZE: (usize, usize) = (640, 480);

/// What can go wrong before a run starts.
#[derive(Debug, thiserror::Error)]
pub enum SetupError {
    /// A parameter.
    #[error(transparent)]
    Scenario(#[from] crate::sim::scenario::ScenarioError),
    /// A rate.
    #[error(transparent)]
    Clock(#[from] crate::sim::clock::ClockError),
    /// The stack or controller parameters.
    #[error(transparent)]
    Control(#[from] crate::control::error::ControlError),
    /// A task parameter.
    #[error(transparent)]
    Parameter(#[from] crate::control::parameter::ParameterError),
    /// The stack expression.
    #[error(transparent)]
    Stack(#[from] crate::control::stack::StackError),
    /// The model.
    #[error(transparent)]
    Model(#[from] MujocoError),
    /// A controller model that does not match the physics model.
    #[error("the controller model does not match the physics model: {0}")]
    Mismatch(String),
    /// Anything else about the scene.
    #[error("{0}")]
    Scene(String),
}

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

/// A run ready to start.
pub struct Setup {
    /// The parameters.
    pub scenario: Scenario,
    /// The parsed stack.
    pub stack: Stack,
    /// The physics model.
    pub physics_model: Arc<Model>,
    /// The physics state at t = 0 (initial keyframe, at rest, after mj_forward).
    pub physics: Data,
    /// The robot in the physics model.
    pub robot: Coman,
    /// Tick arithmetic.
    pub clock: Clock,
    /// The on-board camera's intrinsics.
    pub camera: CameraModel,
    /// The task geometry.
    pub goal: Goal,
    /// The controller (its own model and configuration).
    pub controller: Controller,
    /// Whether the feet are held (foot restraint in the scene).
    pub feet_held: bool,
    /// Detects the robot's self-contacts.
    pub contacts: ContactProbe,
}

/// Optical-frame pose of a MuJoCo camera in the world (from `cam_xpos`, `cam_xmat`).
pub fn camera_optical_pose(data: &Data, camera: usize) -> Isometry3<f64> {
    isometry_from_mujoco(
        &data.cam_xpos()[3 * camera..],
        &data.cam_xmat()[9 * camera..],
    ) * mujoco_camera_from_optical()
}

/// Orders four pixel points clockwise on screen starting from the left, as the feature extractor does.
pub fn angle_order(points: &[PixelPoint; 4]) -> [usize; 4] {
    let (cu, cv) = points
        .iter()
        .fold((0.0, 0.0), |(u, v), p| (u + p.u / 4.0, v + p.v / 4.0));
    let mut idx = [0, 1, 2, 3];
    // Angle measured from −u, clockwise on screen (v down), in [0, 2π).
    let key = |p: &PixelPoint| {
        let a = (p.v - cv).atan2(p.u - cu) - std::f64::consts::PI;
        a.rem_euclid(2.0 * std::f64::consts::PI)
    };
    idx.sort_by(|&a, &b| key(&points[a]).total_cmp(&key(&points[b])));
    idx
}

impl Setup {
    /// Builds and checks everything; the first problem found is returned.
    pub fn new(scenario: Scenario) -> Result<Self, SetupError> {
        scenario.validate()?;
        let stack = Stack::parse(&scenario.stack, &vocabulary())?;
        let uses_contact = stack.constraints.iter().any(|c| c == "CONT");
        let scene_choice = scenario.scene.clone().unwrap_or(if uses_contact {
            SceneChoice::CabinFeetHeld
        } else {
            SceneChoice::Cabin
        });
        let source = match (&scenario.mjcf, &scene_choice) {
            (Some(p), _) => SceneSource::File(p.clone()),
            (None, SceneChoice::Cabin) => SceneSource::Cabin,
            (None, SceneChoice::CabinFeetHeld) => SceneSource::CabinFeetHeld,
        };
        let mut physics_owned = source.load_owned(scenario.self_collision)?;
        // Contacts that can only be reported need not slow every RK4 stage: the physics runs
        // without collision detection and a probe model detects them once per control tick.
        let contacts = if crate::scene::contacts_can_push(&physics_owned) {
            ContactProbe::in_physics(&physics_owned)
        } else {
            let probe =
                ContactProbe::separate(Arc::new(source.load_owned(scenario.self_collision)?));
            physics_owned.set_contacts_enabled(false);
            probe
        };
        let physics_model = Arc::new(physics_owned);
        let robot = Coman::new(physics_model.clone())?;
        let controller_model = match &scenario.controller_mjcf {
            Some(p) => SceneSource::File(p.clone()).load()?,
            None => physics_model.clone(),
        };
        check_same_robot(&robot, &Coman::new(controller_model.clone())?)?;
        let clock = Clock::new(
            physics_model.timestep(),
            scenario.control_rate,
            scenario.camera_rate,
            scenario.log_rate.unwrap_or(scenario.camera_rate),
        )?;

        let mut physics = Data::new(physics_model.clone());
        physics.reset_to_key(robot.initial_key)?;
        physics.forward();
        let feet_held = physics_model.neq() > 0
            && physics_model
                .id::<crate::mujoco::EqualityId>("foot_restraint_left")
                .is_ok();

        let cam = robot.camera;
        let (w, h) = IMAGE_SIZE;
        let camera = CameraModel::from_fovy(physics_model.camera_fovy_deg(cam), w, h);
        let spec = match scenario.goal_camera_pose {
            Some(p) => GoalSpec::CameraPose(crate::robot::frames::isometry_from_pos_quat(
                &p[..3],
                &p[3..],
            )),
            None => GoalSpec::Yaw(scenario.yaw_target),
        };
        let goal = goal(&physics, &robot, &camera, spec)?;

        let body_from_camera = isometry_from_pos_quat(
            &physics_model.camera_pos(cam),
            &physics_model.camera_quat(cam),
        );
        let optical_from_body = (body_from_camera * mujoco_camera_from_optical()).inverse();
        let uses_vs = stack.tasks().any(|t| t.name == "VS");
        let visual_servo = if uses_vs {
            Some(VisualServoTask::new(
                controller_model.camera_body(cam),
                optical_from_body,
                goal.desired,
                scenario.vs_gain,
                scenario.vs_weight,
                scenario.vs_depth,
            )?)
        } else {
            None
        };
        let mut posture_weights = vec![scenario.posture_weight_joints; physics_model.nv()];
        for w in &mut posture_weights[robot.base_dof..robot.base_dof + 6] {
            *w = scenario.posture_weight_base;
        }
        posture_weights[robot.hinge(coman::TORSO_YAW)?.dof] = scenario.posture_weight_torso_yaw;
        let contact_frames = if uses_contact {
            coman::FEET
                .iter()
                .map(|f| controller_model.body(f).map(FrameRef::Body))
                .collect::<Result<Vec<_>, _>>()?
        } else {
            Vec::new()
        };
        let initial = robot.initial_qpos();
        let settings = ControllerSettings {
            dt: clock.control_dt(),
            epsilon: scenario.epsilon,
            visual_servo,
            posture_gain: scenario.posture_gain,
            posture_weights,
            posture_target: initial.clone(),
            max_joint_velocity: scenario.max_joint_velocity,
            joint_limit_margin: scenario.joint_limit_margin,
            contact_frames,
            qp: crate::control::qp::QpOptions {
                fast_path: scenario.solver == crate::sim::scenario::Solver::Auto,
                active_set: scenario.solver == crate::sim::scenario::Solver::Auto,
                ..Default::default()
            },
        };
        let controller = Controller::new(stack.clone(), controller_model, &initial, settings)?;
        Ok(Setup {
            scenario,
            stack,
            physics_model,
            physics,
            robot,
            clock,
            camera,
            goal,
            controller,
            feet_held,
            contacts,
        })
    }
}

/// The joints of both models must be the same, in the same order.
fn check_same_robot(physics: &Coman, controller: &Coman) -> Result<(), SetupError> {
    let a: Vec<&str> = physics.hinges.iter().map(|h| h.name.as_str()).collect();
    let b: Vec<&str> = controller.hinges.iter().map(|h| h.name.as_str()).collect();
    if a != b {
        let missing: Vec<&&str> = a.iter().filter(|n| !b.contains(n)).collect();
        let extra: Vec<&&str> = b.iter().filter(|n| !a.contains(n)).collect();
        return Err(SetupError::Mismatch(format!(
            "joints differ (physics has {}, controller {}); missing in the controller: {missing:?}; not in the physics: {extra:?}{}",
            a.len(),
            b.len(),
            if missing.is_empty() && extra.is_empty() { "; the order differs" } else { "" }
        )));
    }
    if physics.model().nq() != controller.model().nq()
        || physics.model().nv() != controller.model().nv()
    {
        return Err(SetupError::Mismatch("nq/nv differ".into()));
    }
    Ok(())
}

/// The goal camera pose and the desired features, from the physics state at t = 0.
pub fn goal(
    physics: &Data,
    robot: &Coman,
    camera: &CameraModel,
    spec: GoalSpec,
) -> Result<Goal, SetupError> {
    let model = physics.model();
    let initial = camera_optical_pose(physics, crate::mujoco::ObjectId::index(robot.camera));
    let goal_pose = match spec {
        GoalSpec::Yaw(yaw_target) => {
            let c = &physics.subtree_com()[3 * crate::mujoco::ObjectId::index(robot.base)..];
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
        let p = &physics.site_xpos()[3 * crate::mujoco::ObjectId::index(sites[i])..];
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
    let _ = model;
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
