//! Setup: everything a run needs, built and checked from a Scenario before the first step.

use std::sync::Arc;

use crate::control::controller::{vocabulary, Controller, ControllerSettings};
use crate::control::stack::Stack;
use crate::control::tasks::visual_servo::VisualServoTask;
use crate::mujoco::{Data, Model, MujocoError, ObjectId};
use crate::robot::coman::{self, Coman};
use crate::robot::configuration::FrameRef;
use crate::robot::frames::isometry_from_pos_quat;
use crate::scene::SceneSource;
use crate::sim::clock::Clock;
use crate::sim::contact_probe::ContactProbe;
use crate::sim::goal::{goal, Goal, GoalSpec};
use crate::sim::scenario::Scenario;
use crate::vision::camera::{mujoco_camera_from_optical, CameraModel, IMAGE_SIZE};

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
    /// A scene file.
    #[error(transparent)]
    SceneFile(#[from] crate::scene::SceneError),
    /// A controller model that does not match the physics model.
    #[error("the controller model does not match the physics model: {0}")]
    Mismatch(String),
    /// Anything else about the scene.
    #[error("{0}")]
    Scene(String),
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

impl Setup {
    /// Builds and checks everything; the first problem found is returned.
    pub fn new(scenario: Scenario) -> Result<Self, SetupError> {
        scenario.validate()?;
        let stack = Stack::parse(&scenario.stack, &vocabulary())?;
        let uses_contact = stack.constraints.iter().any(|c| c == "CONT");
        let source = scenario.scene_source(&stack);
        let mut physics_owned = source.load_owned(Some(scenario.self_collision_mode()))?;
        // Contacts that can only be reported need not slow every RK4 stage: the physics runs
        // without collision detection and a probe model detects them once per control tick.
        let contacts = if crate::scene::contacts_can_push(&physics_owned) {
            ContactProbe::in_physics(&physics_owned)
        } else {
            let probe = ContactProbe::separate(Arc::new(
                source.load_owned(Some(scenario.self_collision_mode()))?,
            ));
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
        check_camera(&physics_model, &robot)?;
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
            self_collision: scenario.self_collision_settings(),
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

/// The on-board camera must ride on the robot (a camera on the world body does not move with
/// anything the controller commands) and see through a field of view a pinhole can have.
fn check_camera(model: &Model, robot: &Coman) -> Result<(), SetupError> {
    let cam = robot.camera;
    let name = model.name_of(crate::mujoco::ObjectKind::Camera, cam.index());
    let body = model.camera_body(cam);
    if model.body_root(body) != robot.base {
        return Err(SetupError::Scene(format!(
            "camera '{name}' is on body '{}', which is not part of the robot (its base is '{}'): the robot cannot move it; attach it to a robot body",
            model.name_of(crate::mujoco::ObjectKind::Body, body.index()),
            model.name_of(crate::mujoco::ObjectKind::Body, robot.base.index())
        )));
    }
    model.pinhole_fovy_deg(cam)?;
    Ok(())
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
