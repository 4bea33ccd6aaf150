//! Setup: everything a run needs, built and checked from a Scenario before the first step.

use std::sync::Arc;

use crate::config::clock::Clock;
use crate::config::goal::{goal, Goal, GoalSpec};
use crate::config::scenario::Scenario;
use crate::control::controller::{vocabulary, Controller, ControllerSettings};
use crate::control::settings::SceneFacts;
use crate::control::stack::Stack;
use crate::mujoco::{Data, Model, MujocoError, ObjectId};
use crate::robot::parts::Robot;
use crate::scene::contact_probe::ContactProbe;
use crate::scene::SceneSource;
use crate::vision::pinhole::{CameraModel, IMAGE_SIZE};

/// What can go wrong before a run starts.
#[derive(Debug, thiserror::Error)]
pub enum SetupError {
    /// A parameter.
    #[error(transparent)]
    Scenario(#[from] crate::config::scenario::ScenarioError),
    /// A rate.
    #[error(transparent)]
    Clock(#[from] crate::config::clock::ClockError),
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
    /// The scene around a profile's robot.
    #[error(transparent)]
    Compose(#[from] crate::scene::compose::ComposeError),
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
    /// The physics state at t = 0 (initial keyframe, with the scenario's initial base twist —
    /// at rest without one — after mj_forward).
    pub physics: Data,
    /// The robot in the physics model.
    pub robot: Robot,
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
        let scenario = scenario.effective();
        let stack = Stack::parse(&scenario.stack, &vocabulary())?;
        let source = scenario.scene_source(&stack)?;
        let names = source.robot_names();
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
        let robot = Robot::new(physics_model.clone(), &names)?;
        // The controller's own scene, composed once: another model for a mismatch study, or a
        // copy of the physics' with scaled links for a model error, or the physics model itself.
        let controller_source = scenario.controller_scene_source(&stack)?;
        let controller_names = controller_source
            .as_ref()
            .map_or_else(|| names.clone(), SceneSource::robot_names);
        let scaled = !(scenario.controller_mass_scale.is_identity()
            && scenario.controller_inertia_scale.is_identity());
        let controller_model = match (&controller_source, scaled) {
            (None, false) => physics_model.clone(),
            (Some(c), false) => c.load()?,
            (c, true) => {
                let c = c.as_ref().unwrap_or(&source);
                let reference = c.load()?;
                let mut owned = c.load_owned(None)?;
                scale_links(&mut owned, &reference, &controller_names, &scenario)?;
                Arc::new(owned)
            }
        };
        let controller_robot = Robot::new(controller_model.clone(), &controller_names)?;
        check_same_robot(&robot, &controller_robot)?;
        let clock = Clock::new(
            physics_model.timestep(),
            scenario.control_rate,
            scenario.camera_rate,
            scenario.log_rate.unwrap_or(scenario.camera_rate),
        )?;

        let mut physics = Data::new(physics_model.clone());
        physics.reset_to_key(robot.initial_key)?;
        // A start with the base moving (at rest without a twist).
        physics.qvel_mut()[robot.base_dof..robot.base_dof + 6]
            .copy_from_slice(&scenario.initial_base_twist);
        physics.forward();
        // h₀ for CMC: the measured state through the controller's own A(q₀), so that the
        // measured initial velocity satisfies A q̇ = h₀ on the model the controller solves on
        // (MuJoCo's momentum of the same state differs when that model is wrong).
        let h0 = {
            let cfg = crate::robot::configuration::Configuration::new(
                controller_model.clone(),
                physics.qpos(),
            )?;
            let a = crate::robot::centroidal::CentroidalMomentum::new(controller_robot.base)
                .compute(&cfg);
            a.momentum(&nalgebra::DVector::from_column_slice(physics.qvel()))
        };
        let feet_held = physics_model.neq() > 0
            && physics_model
                .id::<crate::mujoco::EqualityId>("foot_restraint_left")
                .is_ok();

        let cam = robot.camera;
        check_camera(&physics_model, &robot)?;
        let (w, h) = IMAGE_SIZE;
        let camera = CameraModel::from_fovy(physics_model.camera_fovy_deg(cam), w, h);
        let goal = goal(&physics, &robot, &camera, GoalSpec::of(&scenario))?;

        let initial = robot.initial_qpos();
        let settings = ControllerSettings {
            dt: clock.control_dt(),
            epsilon: scenario.epsilon,
            tasks: scenario.task_tables(),
            scene: SceneFacts {
                desired_features: Some(goal.desired),
                initial_posture: initial.clone(),
            },
            qp: crate::control::qp::QpOptions {
                fast_path: scenario.solver == crate::config::scenario::Solver::Auto,
                active_set: scenario.solver == crate::config::scenario::Solver::Auto,
                ..Default::default()
            },
            robot: controller_names.clone(),
            initial_momentum: std::array::from_fn(|i| h0[i]),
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

impl Setup {
    /// A user's controller in the stack's place: `client`'s commands integrated on a copy of
    /// the controller's model from the initial posture, with the momentum h₀ the robot starts
    /// with (the measured state through the controller's own `A(q₀)`, as the stack's `CMC`
    /// learns it).
    pub fn user_controller<C: crate::control::user::CommandClient>(
        &self,
        client: C,
    ) -> Result<crate::control::user::UserController<C>, SetupError> {
        let cfg = crate::robot::configuration::Configuration::new(
            self.controller.model().clone(),
            self.controller.configuration().qpos(),
        )?;
        Ok(crate::control::user::UserController::new(
            client,
            cfg,
            self.controller.robot().clone(),
            self.clock.control_dt(),
            self.controller.initial_momentum(),
        ))
    }
}

/// Scales the controller model's links by group: legs (limbs that end in a foot, or off the base
/// for a robot without named feet), arms (the other limbs that do not start at the base) and
/// torso (the rest: the base, the chain to the arms and the chain that carries the camera). The groups are found on `reference`, a copy of the same model.
fn scale_links(
    model: &mut Model,
    reference: &Arc<Model>,
    names: &crate::robot::parts::RobotNames,
    s: &Scenario,
) -> Result<(), SetupError> {
    let robot = Robot::new(reference.clone(), names)?;
    let parents = reference.body_parents();
    let in_subtree = |mut b: usize, root: usize| loop {
        if b == root {
            return true;
        }
        if b == 0 {
            return false;
        }
        b = parents[b] as usize;
    };
    let (mut legs, mut arms) = (Vec::new(), Vec::new());
    for limb in robot.limbs() {
        let root = reference.body(&limb.root)?.index();
        let bodies: Vec<usize> = (1..reference.nbody())
            .filter(|&b| in_subtree(b, root))
            .collect();
        let off_base = parents[root] as usize == robot.base.index();
        let has_foot = robot.feet.iter().any(|f| bodies.contains(&f.index()));
        // The chain that carries the camera (a head) is the torso's, never an arm.
        if bodies.contains(&robot.torso.index()) {
            continue;
        }
        // Legs end in a named foot; a robot that names no feet has its legs off the base.
        if has_foot || (robot.feet.is_empty() && off_base) {
            legs.extend(bodies);
        } else if !off_base {
            arms.extend(bodies);
        }
    }
    for b in 1..model.nbody() {
        let body: crate::mujoco::BodyId = model.checked(b)?;
        if model.body_root(body) != robot.base {
            continue;
        }
        let (m, i) = if legs.contains(&b) {
            (
                s.controller_mass_scale.legs,
                s.controller_inertia_scale.legs,
            )
        } else if arms.contains(&b) {
            (
                s.controller_mass_scale.arms,
                s.controller_inertia_scale.arms,
            )
        } else {
            (
                s.controller_mass_scale.torso,
                s.controller_inertia_scale.torso,
            )
        };
        model.scale_body(body, m, i)?;
    }
    Ok(())
}

/// The on-board camera must ride on the robot (a camera on the world body does not move with
/// anything the controller commands) and see through a field of view a pinhole can have.
fn check_camera(model: &Model, robot: &Robot) -> Result<(), SetupError> {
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
fn check_same_robot(physics: &Robot, controller: &Robot) -> Result<(), SetupError> {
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
