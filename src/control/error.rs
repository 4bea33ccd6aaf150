//! ControlError: why the controller could not be built or could not command a tick.

use crate::control::parameter::ParameterError;
use crate::control::qp::QpError;
use crate::control::stack::StackError;
use crate::mujoco::MujocoError;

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
    /// A task or constraint produced numbers the QP cannot take (a NaN Jacobian, bounds that
    /// cross): a defect in the inputs, not a hard tick, so a run stops on it.
    #[error("invalid QP input: {0}")]
    Invalid(String),
    /// The QP of one level found no solution (infeasible, or the solver gave up): a run holds
    /// still for that tick and goes on.
    #[error("QP failed at level {level} of the stack: {source}")]
    Qp {
        /// 0-based level index, as the stack numbers its levels.
        level: usize,
        /// What the QP reported.
        #[source]
        source: QpError,
    },
    /// A user's controller failed or sent a command floatsim cannot take (the message says
    /// which and why); a run stops on it.
    #[error("{0}")]
    External(String),
}
