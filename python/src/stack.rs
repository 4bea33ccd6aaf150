//! `floatsim.Stack`: floatsim's own whole-body QP as one controller among others — it commands
//! from an observation, on its own copy of the controller's model, as in `floatsim run`.

use std::sync::Mutex;

use pyo3::prelude::*;
use send_wrapper::SendWrapper;

use floatsim::config::setup::Setup;
use floatsim::control::command_source::{CommandSource, TickInput, TickRecord};
use floatsim::control::controller::Controller;
use floatsim::control::error::ControlError;
use floatsim::vision::pixel::PixelPoint;

use crate::simulation::{Command, Observation};
use crate::{config_error, guard, ConfigError, ThreadError};

/// The stack bound to one episode of a Simulation.
struct Bound_ {
    episode: u64,
    controller: Controller,
    record: TickRecord,
}

/// A stack in the Math-of-Tasks notation, e.g. "(VS / P) << (CMC + JOINTS)".
#[pyclass(module = "floatsim", name = "Stack")]
pub struct Stack {
    expression: String,
    bound: Option<SendWrapper<Bound_>>,
}

fn pixels(p: &[f64; 8]) -> [PixelPoint; 4] {
    std::array::from_fn(|k| PixelPoint {
        u: p[2 * k],
        v: p[2 * k + 1],
    })
}

#[pymethods]
impl Stack {
    /// Parses `expression` (a bad one raises ConfigError with a caret at the position).
    #[new]
    fn new(expression: &str) -> PyResult<Self> {
        guard(|| {
            let stack = floatsim::control::stack::Stack::parse(
                expression,
                &floatsim::control::controller::vocabulary(),
            )
            .map_err(|e| config_error(&e))?;
            Ok(Stack {
                expression: stack.to_string(),
                bound: None,
            })
        })
    }

    /// The expression, as floatsim prints it back.
    #[getter]
    fn expression(&self) -> String {
        self.expression.clone()
    }

    fn __repr__(&self) -> String {
        format!("Stack({:?})", self.expression)
    }

    /// The stack's command at `obs` (a `Simulation`'s observation): hand it to `sim.step`.
    /// The stack integrates its command on its own configuration, which starts from the
    /// Simulation's commanded one.
    fn command(&mut self, obs: &Bound<'_, Observation>) -> PyResult<Command> {
        guard(|| {
            let obs = obs.get();
            if let Some(b) = &self.bound {
                if !b.valid() {
                    return Err(ThreadError::new_err(
                        "this Stack belongs to another thread (its MuJoCo data is bound to the thread that used it first)",
                    ));
                }
            }
            if self.bound.as_ref().is_none_or(|b| b.episode != obs.episode) {
                let mut scenario = (*obs.scenario).clone();
                scenario.stack = self.expression.clone();
                let setup = Setup::new(scenario).map_err(|e| config_error(&e))?;
                let levels = setup.stack.levels.len();
                self.bound = Some(SendWrapper::new(Bound_ {
                    episode: obs.episode,
                    controller: setup.controller,
                    record: TickRecord {
                        status: vec!["-"; levels],
                        task_error: vec![f64::NAN; levels],
                        commanded_momentum: 0.0,
                        momentum_residual: 0.0,
                    },
                }));
            }
            let b = self.bound.as_mut().expect("bound above");
            if b.controller.configuration().qpos() != obs.commanded_qpos.as_slice() {
                b.controller
                    .set_configuration(&obs.commanded_qpos)
                    .map_err(|e| config_error(&e))?;
            }
            let desired = pixels(&obs.desired());
            let input = TickInput {
                t: obs.t,
                q: obs.joint_positions(),
                qdot: obs.joint_velocities(),
                features_px: obs.features_px().as_ref().map(pixels),
                desired_px: &desired,
                frame: None,
                observation: &obs.stack_observation,
            };
            let b: &mut Bound_ = b;
            let ticked = {
                let Bound_ {
                    controller, record, ..
                } = b;
                CommandSource::tick(controller, &input, record)
            };
            match ticked {
                Ok(()) => Ok(Command {
                    qdot: b.controller.command().qdot.as_slice().to_vec(),
                    record: Some(b.record.clone()),
                    failed: Mutex::new(None),
                    stack: self.expression.clone(),
                    episode: obs.episode,
                }),
                Err(e @ ControlError::Qp { .. }) => Ok(Command {
                    qdot: vec![0.0; b.controller.command().qdot.len()],
                    record: None,
                    failed: Mutex::new(Some(e)),
                    stack: self.expression.clone(),
                    episode: obs.episode,
                }),
                Err(e) => Err(ConfigError::new_err(crate::words(&e))),
            }
        })
    }
}
