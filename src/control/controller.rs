//! Controller: one tick of the paper's stack — tasks and constraints on the controller's own
//! configuration, the cascade of QPs, and `q̇*` integrated open-loop into the commanded posture.

use std::sync::Arc;

use nalgebra::{DMatrix, DVector};

use crate::control::cascade::{CascadeLevel, CascadeWorkspace, Ihqp, IhqpError, LevelReport};
use crate::control::constraint::{Constraint, LinearConstraint};
use crate::control::constraints;
use crate::control::context::{BuildContext, Observation, TickContext};
use crate::control::error::ControlError;
use crate::control::parameter::ParameterError;
use crate::control::qp::QpProblem;
pub use crate::control::settings::ControllerSettings;
use crate::control::stack::{Stack, Vocabulary};
use crate::control::supervisor::{Supervision, Supervisor};
use crate::control::task::Task;
use crate::control::tasks;
use crate::mujoco::Model;
use crate::robot::centroidal::CentroidalMomentum;
use crate::robot::configuration::Configuration;
use crate::robot::parts::Robot;

/// The vocabulary of floatsim's stacks: the registered tasks and constraints.
pub fn vocabulary() -> Vocabulary {
    Vocabulary::new(
        &tasks::REGISTRY.iter().map(|t| t.name).collect::<Vec<_>>(),
        &constraints::REGISTRY
            .iter()
            .map(|c| c.name)
            .collect::<Vec<_>>(),
    )
}

/// The result of one tick.
#[derive(Debug, Clone)]
pub struct Command {
    /// `q̇*` (nv).
    pub qdot: DVector<f64>,
    /// Per-level solver reports, one per level of the stack (None: the level was empty this
    /// tick, e.g. VS alone while the features are lost).
    pub levels: Vec<Option<LevelReport>>,
    /// `h = A q̇*` (6) on the controller's model at the solved configuration: linear, angular.
    pub momentum: DVector<f64>,
    /// `‖A q̇* − h₀‖`: how far the command is from the momentum `CMC` keeps (its residual when
    /// `CMC` is in the stack; ‖A q̇*‖ from rest).
    pub momentum_residual: f64,
    /// Per level, `√(Σ ‖J q̇* − v_r‖²_W)` of its active tasks at the command `q̇*`: how far the
    /// command is from what the level asks (NaN for an empty level).
    pub task_error: Vec<f64>,
}

/// `‖h − h₀‖` of two 6-vectors, without allocating.
pub(crate) fn residual(h: &DVector<f64>, h0: &[f64; 6]) -> f64 {
    h.iter()
        .zip(h0)
        .map(|(a, b)| (a - b) * (a - b))
        .sum::<f64>()
        .sqrt()
}

/// A task of the stack, resolved: the task and its soft-priority weight.
struct ResolvedTask {
    task: Box<dyn Task>,
    weight: f64,
}

/// The whole-body velocity controller of the paper.
pub struct Controller {
    stack: Stack,
    cfg: Configuration,
    robot: Robot,
    dt: f64,
    /// The stack's levels, resolved once: tasks by level, and each level's term buffers.
    tasks: Vec<Vec<ResolvedTask>>,
    levels: Vec<CascadeLevel>,
    constraints: Vec<Box<dyn Constraint>>,
    /// The constraints' buffers, in stack order, as the cascade reads them.
    constraint_rows: Vec<LinearConstraint>,
    cmm: CentroidalMomentum,
    /// This tick's `A(q)` (6 × nv): the CMC constraint and the reported `A q̇*` share it.
    a: DMatrix<f64>,
    solver: Ihqp,
    workspace: CascadeWorkspace,
    command: Command,
    /// h₀, the momentum `CMC` keeps.
    initial_momentum: [f64; 6],
    /// What switches the tasks and feeds them references, if anything does.
    supervisor: Option<Box<dyn Supervisor>>,
    /// The supervisor's switches and references, kept across ticks.
    supervision: Supervision,
}

impl Controller {
    /// A controller for `stack` on its own copy of `model`, starting at `qpos`; every name of
    /// the stack is resolved here, once, to its registered task or constraint.
    pub fn new(
        stack: Stack,
        model: Arc<Model>,
        qpos: &[f64],
        settings: ControllerSettings,
    ) -> Result<Self, ControlError> {
        let robot = Robot::new(model.clone(), &settings.robot)?;
        if !(settings.epsilon.is_finite() && settings.epsilon >= 0.0) {
            return Err(ParameterError::Invalid {
                task: "stack",
                message: format!("regularization ε = {} must be ≥ 0", settings.epsilon),
            }
            .into());
        }
        let nv = model.nv();
        let build = BuildContext {
            model: &model,
            robot: &robot,
            settings: &settings,
        };
        let mut task_levels = Vec::new();
        let mut levels = Vec::new();
        for level in &stack.levels {
            let mut resolved = Vec::new();
            let mut terms = Vec::new();
            for weighted in &level.tasks {
                let entry = tasks::REGISTRY
                    .iter()
                    .find(|e| e.name == weighted.name)
                    .ok_or_else(|| unregistered("task", &weighted.name))?;
                let task = (entry.build)(&build)?;
                terms.push(task.allocate(nv));
                resolved.push(ResolvedTask {
                    task,
                    weight: weighted.weight,
                });
            }
            task_levels.push(resolved);
            levels.push(CascadeLevel::new(terms));
        }
        let mut resolved_constraints = Vec::new();
        let mut constraint_rows = Vec::new();
        for name in &stack.constraints {
            let entry = constraints::REGISTRY
                .iter()
                .find(|e| e.name == name)
                .ok_or_else(|| unregistered("constraint", name))?;
            let constraint = (entry.build)(&build)?;
            constraint_rows.push(constraint.allocate(nv));
            resolved_constraints.push(constraint);
        }
        let cfg = Configuration::new(model, qpos)?;
        Ok(Controller {
            a: DMatrix::zeros(6, nv),
            cmm: CentroidalMomentum::new(robot.base),
            solver: Ihqp {
                qp: settings.qp.clone(),
                ..Ihqp::new(settings.epsilon)
            },
            workspace: CascadeWorkspace::default(),
            command: Command {
                qdot: DVector::zeros(nv),
                levels: vec![None; stack.levels.len()],
                momentum: DVector::zeros(6),
                momentum_residual: 0.0,
                task_error: vec![f64::NAN; stack.levels.len()],
            },
            initial_momentum: settings.initial_momentum,
            dt: settings.dt,
            stack,
            cfg,
            robot,
            tasks: task_levels,
            levels,
            constraints: resolved_constraints,
            constraint_rows,
            supervisor: None,
            supervision: Supervision::default(),
        })
    }

    /// What the constraints made of their inputs at build time (see [`Constraint::notes`]).
    pub fn notes(&self) -> Vec<String> {
        self.constraints.iter().flat_map(|c| c.notes()).collect()
    }

    /// Puts `supervisor` in charge of switching the tasks and feeding them references.
    pub fn set_supervisor(&mut self, supervisor: Box<dyn Supervisor>) {
        self.supervisor = Some(supervisor);
    }

    /// The supervisor, if one is in charge.
    pub fn supervisor(&self) -> Option<&dyn Supervisor> {
        self.supervisor.as_deref()
    }

    /// Lets the supervisor, if any, set the switches and references of the tick at `t` [s],
    /// and re-anchor the model's base attitude on a measured one.
    pub fn supervise(&mut self, t: f64, obs: &Observation) -> Result<(), ControlError> {
        if let Some(s) = &mut self.supervisor {
            s.supervise(t, &self.cfg, obs, &mut self.supervision);
        }
        if let Some(attitude) = self.supervision.take_base_anchor() {
            let b = self.robot.base_qpos + 3;
            let mut q = self.cfg.qpos().to_vec();
            q[b..b + 4].copy_from_slice(&attitude);
            self.cfg.set_qpos(&q)?;
        }
        Ok(())
    }

    /// h₀, the momentum `CMC` keeps (linear, angular about the CoM).
    pub fn initial_momentum(&self) -> [f64; 6] {
        self.initial_momentum
    }

    /// The controller's own model.
    pub fn model(&self) -> &Arc<Model> {
        self.robot.model()
    }

    /// The stack, resolved.
    pub fn stack(&self) -> &Stack {
        &self.stack
    }

    /// The controller's own configuration (the commanded posture).
    pub fn configuration(&self) -> &Configuration {
        &self.cfg
    }

    /// The robot's parts.
    pub fn robot(&self) -> &Robot {
        &self.robot
    }

    /// The QPs the cascade solves at the current configuration, level by level (for benchmarks
    /// and inspection; `solve` does the same work, from the same warm start, without keeping them).
    pub fn level_problems(&mut self, obs: &Observation) -> Result<Vec<QpProblem>, ControlError> {
        self.assemble(obs)?;
        let mut problems = Vec::new();
        self.solver
            .solve_with(
                &mut self.workspace.clone(),
                self.cfg.model().nv(),
                &self.levels,
                &self.constraint_rows,
                Some(&mut problems),
            )
            .map_err(control_error)?;
        Ok(problems)
    }

    /// Fills every task's and constraint's buffer at the current configuration.
    fn assemble(&mut self, obs: &Observation) -> Result<(), ControlError> {
        self.cmm.compute_into(&self.cfg, &mut self.a);
        let mut ctx = TickContext {
            cfg: &mut self.cfg,
            centroidal_matrix: &self.a,
            observation: obs,
            supervision: &self.supervision,
            dt: self.dt,
        };
        for (c, rows) in self.constraints.iter_mut().zip(&mut self.constraint_rows) {
            c.compute(&mut ctx, rows)?;
        }
        for (tasks, level) in self.tasks.iter_mut().zip(&mut self.levels) {
            for (k, t) in tasks.iter_mut().enumerate() {
                let term = &mut level.terms[k];
                level.active[k] = t.task.compute(&mut ctx, term)?;
                if t.weight != 1.0 {
                    term.weight *= t.weight;
                }
            }
        }
        Ok(())
    }

    /// Solves the stack at the current configuration (does not move it); the command is
    /// [`Controller::command`] until the next solve.
    pub fn solve(&mut self, obs: &Observation) -> Result<&Command, ControlError> {
        self.assemble(obs)?;
        let c = &mut self.command;
        if self.levels.iter().all(|l| l.active.iter().all(|a| !a)) {
            // Nothing to do this tick (e.g. VS alone and the features lost): hold still.
            c.qdot.fill(0.0);
            c.levels.iter_mut().for_each(|l| *l = None);
            c.momentum.fill(0.0);
            c.momentum_residual = residual(&c.momentum, &self.initial_momentum);
            c.task_error.fill(f64::NAN);
            return Ok(&self.command);
        }
        self.solver
            .solve_with(
                &mut self.workspace,
                self.cfg.model().nv(),
                &self.levels,
                &self.constraint_rows,
                None,
            )
            .map_err(control_error)?;
        c.qdot.copy_from(self.workspace.qdot());
        c.levels.clone_from_slice(self.workspace.reports());
        self.a.mul_to(&c.qdot, &mut c.momentum);
        c.momentum_residual = residual(&c.momentum, &self.initial_momentum);
        for (error, level) in c.task_error.iter_mut().zip(&self.levels) {
            let mut terms = level.active_terms().peekable();
            *error = if terms.peek().is_none() {
                f64::NAN
            } else {
                terms.map(|t| t.cost(&c.qdot)).sum::<f64>().sqrt()
            };
        }
        Ok(&self.command)
    }

    /// Moves the commanded configuration to `qpos` (nq): a caller that alternates controllers
    /// (Python) hands the stack the posture the others left.
    pub fn set_configuration(&mut self, qpos: &[f64]) -> Result<(), crate::mujoco::MujocoError> {
        self.cfg.set_qpos(qpos)
    }

    /// The last command solved.
    pub fn command(&self) -> &Command {
        &self.command
    }

    /// One control tick: solve, then integrate `q̇*` over dt into the commanded configuration.
    /// On a QP failure the configuration does not move (hold) and the error is returned.
    pub fn step(&mut self, obs: &Observation) -> Result<&Command, ControlError> {
        self.solve(obs)?;
        self.cfg.integrate(self.command.qdot.as_slice(), self.dt)?;
        Ok(&self.command)
    }
}

/// A name the parser accepted but no registry holds (the vocabulary and the registries differ).
fn unregistered(kind: &str, name: &str) -> ControlError {
    ControlError::Invalid(format!(
        "{kind} '{name}' is not registered; {}",
        vocabulary()
    ))
}

/// The cascade's failure as the controller reports it: a level's QP failure keeps its level and
/// its cause; anything else is bad input.
fn control_error(e: IhqpError) -> ControlError {
    match e {
        IhqpError::Level { level, source } => ControlError::Qp { level, source },
        other => ControlError::Invalid(other.to_string()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::qp::QpError;

    #[test]
    fn bad_input_stops_and_a_failed_level_keeps_its_level_and_cause() {
        let invalid = control_error(IhqpError::InvalidTask {
            level: 0,
            task: 0,
            reason: "jacobian has a non-finite entry".into(),
        });
        assert!(matches!(invalid, ControlError::Invalid(_)), "{invalid:?}");
        assert_eq!(
            invalid.to_string(),
            "invalid QP input: level 0, task 0: jacobian has a non-finite entry"
        );
        let failed = control_error(IhqpError::Level {
            level: 1,
            source: QpError::Failed {
                status: "PrimalInfeasible".into(),
                iterations: 7,
            },
        });
        match failed {
            ControlError::Qp {
                level: 1,
                source: QpError::Failed { ref status, .. },
            } => assert_eq!(status, "PrimalInfeasible"),
            other => panic!("{other:?}"),
        }
    }
}
