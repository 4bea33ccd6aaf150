//! Controller: one tick of the paper's stack — tasks and constraints on the controller's own
//! configuration, the cascade of QPs, and `q̇*` integrated open-loop into the commanded posture.

use std::sync::Arc;

use nalgebra::{DMatrix, DVector};

use crate::control::constraint::LinearConstraint;
use crate::control::constraints::centroidal_momentum::CentroidalMomentumConstraint;
use crate::control::constraints::contact::ContactConstraint;
use crate::control::constraints::joint_limits::JointLimits;
use crate::control::ihqp::{Ihqp, IhqpError, LevelReport};
use crate::control::stack::{Stack, StackError, Vocabulary};
use crate::control::task::{ParameterError, TaskTerm};
use crate::control::tasks::posture::PostureTask;
use crate::control::tasks::visual_servo::{FeatureMeasurement, VisualServoTask};
use crate::mujoco::{Model, MujocoError};
use crate::robot::centroidal::CentroidalMomentum;
use crate::robot::coman::Coman;
use crate::robot::configuration::{Configuration, FrameRef};

/// The task names of the stack language.
pub const TASKS: &[&str] = &["VS", "P"];
/// The constraint names of the stack language.
pub const CONSTRAINTS: &[&str] = &["CMC", "JOINTS", "CONT"];

/// The vocabulary of floatsim's stacks.
pub fn vocabulary() -> Vocabulary {
    Vocabulary::new(TASKS, CONSTRAINTS)
}

/// Errors of the controller.
#[derive(Debug, thiserror::Error)]
pub enum ControlError {
    /// The stack expression is malformed.
    #[error(transparent)]
    Stack(#[from] StackError),
    /// A task or constraint parameter is out of range.
    #[error(transparent)]
    Parameter(#[from] ParameterError),
    /// The model lacks something the controller needs.
    #[error(transparent)]
    Model(#[from] MujocoError),
    /// A level of the cascade could not be solved.
    #[error("QP failed at level {level} of the stack: {message}")]
    QpFailed {
        /// 0-based level index.
        level: usize,
        /// The solver's status.
        message: String,
    },
}

/// The numbers a controller needs besides the stack.
#[derive(Debug, Clone)]
pub struct ControllerSettings {
    /// Control period [s].
    pub dt: f64,
    /// Regularization ε.
    pub epsilon: f64,
    /// The VS task (None if the stack has no VS).
    pub visual_servo: Option<VisualServoTask>,
    /// Postural gain λ_P [1/s].
    pub posture_gain: f64,
    /// Postural weights (nv).
    pub posture_weights: Vec<f64>,
    /// Desired posture (nq).
    pub posture_target: Vec<f64>,
    /// Joint velocity limit [rad/s].
    pub max_joint_velocity: f64,
    /// Position margin inside the joint limits [rad].
    pub joint_limit_margin: f64,
    /// Frames held by `CONT`.
    pub contact_frames: Vec<FrameRef>,
    /// How each level's QP is solved (fast paths on by default).
    pub qp: crate::control::qp::QpOptions,
}

/// What the controller sees at a tick: the latest camera features (None when lost: VS is dropped).
#[derive(Debug, Clone, Copy)]
pub struct Observation {
    /// The matched features, if the camera sees all four dots.
    pub features: Option<FeatureMeasurement>,
}

/// The result of one tick.
#[derive(Debug, Clone)]
pub struct Command {
    /// `q̇*` (nv).
    pub qdot: DVector<f64>,
    /// Per-level solver reports, one per level of the stack (None: the level was empty this
    /// tick, e.g. VS alone while the features are lost).
    pub levels: Vec<Option<LevelReport>>,
    /// Whether VS was part of this tick.
    pub used_vs: bool,
    /// `h = A q̇*` (6) on the controller's model at the solved configuration: linear, angular.
    pub momentum: DVector<f64>,
}

/// The whole-body velocity controller of the paper.
pub struct Controller {
    stack: Stack,
    cfg: Configuration,
    robot: Coman,
    settings: ControllerSettings,
    posture: PostureTask,
    cmc: CentroidalMomentumConstraint,
    joints: JointLimits,
    contact: ContactConstraint,
    cmm: CentroidalMomentum,
    /// This tick's `A(q)` (6 × nv): the CMC constraint and the reported `A q̇*` share it.
    a: DMatrix<f64>,
    solver: Ihqp,
}

impl Controller {
    /// A controller for `stack` on its own copy of `model`, starting at `qpos`.
    pub fn new(
        stack: Stack,
        model: Arc<Model>,
        qpos: &[f64],
        settings: ControllerSettings,
    ) -> Result<Self, ControlError> {
        let robot = Coman::new(model.clone())?;
        if stack.tasks().any(|t| t.name == "VS") && settings.visual_servo.is_none() {
            return Err(ParameterError::Invalid {
                task: "VS",
                message: "the stack uses VS but no visual-servo task was configured".into(),
            }
            .into());
        }
        if !(settings.epsilon.is_finite() && settings.epsilon >= 0.0) {
            return Err(ParameterError::Invalid {
                task: "stack",
                message: format!("regularization ε = {} must be ≥ 0", settings.epsilon),
            }
            .into());
        }
        let posture = PostureTask::new(
            settings.posture_target.clone(),
            settings.posture_gain,
            settings.posture_weights.clone(),
            model.nq(),
            model.nv(),
        )?;
        let joints = JointLimits::new(
            &robot.hinges,
            model.nv(),
            settings.dt,
            settings.joint_limit_margin,
            settings.max_joint_velocity,
        )?;
        let model_nv = model.nv();
        let cfg = Configuration::new(model, qpos)?;
        Ok(Controller {
            cmc: CentroidalMomentumConstraint::new([0.0; 6]),
            a: DMatrix::zeros(6, model_nv),
            cmm: CentroidalMomentum::new(robot.base),
            solver: Ihqp {
                qp: settings.qp.clone(),
                ..Ihqp::new(settings.epsilon)
            },
            contact: ContactConstraint::new(settings.contact_frames.clone()),
            stack,
            cfg,
            robot,
            settings,
            posture,
            joints,
        })
    }

    /// The stack being solved.
    pub fn stack(&self) -> &Stack {
        &self.stack
    }

    /// The controller's own configuration (the commanded posture).
    pub fn configuration(&self) -> &Configuration {
        &self.cfg
    }

    /// The robot's parts.
    pub fn robot(&self) -> &Coman {
        &self.robot
    }

    /// The VS task, if configured.
    pub fn visual_servo(&self) -> Option<&VisualServoTask> {
        self.settings.visual_servo.as_ref()
    }

    /// Momentum `A q̇` that a velocity would carry at the controller's configuration (6).
    pub fn momentum_of(&mut self, qdot: &DVector<f64>) -> DVector<f64> {
        self.cmm.compute(&self.cfg).momentum(qdot)
    }

    /// The QPs the cascade solves at the current configuration, level by level (for benchmarks
    /// and inspection; `solve` does the same work without keeping them).
    pub fn level_problems(
        &mut self,
        obs: &Observation,
    ) -> Result<Vec<crate::control::qp::QpProblem>, ControlError> {
        let (levels, constraints, _, _) = self.assemble(obs)?;
        let mut problems = Vec::new();
        self.solver
            .solve_recording(
                self.cfg.model().nv(),
                &levels,
                &constraints,
                Some(&mut problems),
            )
            .map_err(|e| ControlError::QpFailed {
                level: 0,
                message: e.to_string(),
            })?;
        Ok(problems)
    }

    /// The non-empty levels' task terms, the stack index of each, and the constraints at the
    /// current configuration.
    #[allow(clippy::type_complexity)]
    fn assemble(
        &mut self,
        obs: &Observation,
    ) -> Result<(Vec<Vec<TaskTerm>>, Vec<LinearConstraint>, bool, Vec<usize>), ControlError> {
        self.cmm.compute_into(&self.cfg, &mut self.a);
        let mut constraints: Vec<LinearConstraint> = Vec::new();
        for name in &self.stack.constraints {
            constraints.push(match name.as_str() {
                "CMC" => self.cmc.constraint(&self.a),
                "JOINTS" => self.joints.constraint(&self.cfg),
                "CONT" => self.contact.constraint(&mut self.cfg)?,
                other => unreachable!("the vocabulary admits no constraint '{other}'"),
            });
        }
        let mut levels: Vec<Vec<TaskTerm>> = Vec::new();
        let mut kept = Vec::new();
        let mut used_vs = false;
        for (index, level) in self.stack.levels.iter().enumerate() {
            let mut terms = Vec::new();
            for task in &level.tasks {
                let mut term = match task.name.as_str() {
                    "VS" => match (&self.settings.visual_servo, &obs.features) {
                        (Some(vs), Some(s)) => {
                            used_vs = true;
                            vs.terms(&mut self.cfg, s)?
                        }
                        // Features lost: drop VS for this tick, the rest of the stack still runs.
                        _ => continue,
                    },
                    "P" => self.posture.terms(&self.cfg),
                    other => unreachable!("the vocabulary admits no task '{other}'"),
                };
                if task.weight != 1.0 {
                    term.weight *= task.weight;
                }
                terms.push(term);
            }
            if !terms.is_empty() {
                levels.push(terms);
                kept.push(index);
            }
        }
        Ok((levels, constraints, used_vs, kept))
    }

    /// Solves the stack at the current configuration (does not move it).
    pub fn solve(&mut self, obs: &Observation) -> Result<Command, ControlError> {
        let (levels, constraints, used_vs, kept) = self.assemble(obs)?;
        let mut reports = vec![None; self.stack.levels.len()];
        if levels.is_empty() {
            // Nothing to do this tick (e.g. VS alone and the features lost): hold still.
            let qdot = DVector::zeros(self.cfg.model().nv());
            let momentum = DVector::zeros(6);
            return Ok(Command {
                qdot,
                levels: reports,
                used_vs,
                momentum,
            });
        }
        let solution = self
            .solver
            .solve(self.cfg.model().nv(), &levels, &constraints)
            .map_err(|e| match e {
                // Name the level as the stack numbers it, even when an earlier one was empty.
                IhqpError::Level { level, source } => ControlError::QpFailed {
                    level: kept[level],
                    message: source.to_string(),
                },
                other => ControlError::QpFailed {
                    level: 0,
                    message: other.to_string(),
                },
            })?;
        let momentum = &self.a * &solution.qdot;
        for (report, index) in solution.levels.into_iter().zip(kept) {
            reports[index] = Some(report);
        }
        Ok(Command {
            qdot: solution.qdot,
            levels: reports,
            used_vs,
            momentum,
        })
    }

    /// One control tick: solve, then integrate `q̇*` over dt into the commanded configuration.
    /// On a QP failure the configuration does not move (hold) and the error is returned.
    pub fn step(&mut self, obs: &Observation) -> Result<Command, ControlError> {
        let command = self.solve(obs)?;
        self.cfg
            .integrate(command.qdot.as_slice(), self.settings.dt)?;
        Ok(command)
    }
}
