//! Task: what a level of the stack minimises, `‖J q̇ − v_r‖²_W` (paper eq. 4), and the contract
//! every task implements.

use nalgebra::{DMatrix, DVector};

use crate::control::context::TickContext;
use crate::control::error::ControlError;

/// One task's linear model `J q̇ ≈ v_r` with diagonal weights: cost `‖J q̇ − v_r‖²_W` (paper eq. 4).
#[derive(Debug, Clone, PartialEq)]
pub struct TaskTerm {
    /// `J`, `m × nv` (e.g. `J_s`, paper eq. 5, or the identity for a posture task).
    pub jacobian: DMatrix<f64>,
    /// `v_r`, length `m`, in the task's units per second (e.g. `[rad/s]`, `[m/s]`).
    pub reference: DVector<f64>,
    /// Diagonal of `W`, length `m`, each ≥ 0; a 0 leaves that row out of the level.
    pub weight: DVector<f64>,
}

impl TaskTerm {
    /// An all-zero term of `rows × nv`, the buffer a task fills every tick.
    pub fn zeros(rows: usize, nv: usize) -> Self {
        TaskTerm {
            jacobian: DMatrix::zeros(rows, nv),
            reference: DVector::zeros(rows),
            weight: DVector::zeros(rows),
        }
    }

    /// Term with one weight `w ≥ 0` on every row: `W = w I`.
    pub fn uniform(jacobian: DMatrix<f64>, reference: DVector<f64>, weight: f64) -> Self {
        let rows = jacobian.nrows();
        TaskTerm {
            jacobian,
            reference,
            weight: DVector::from_element(rows, weight),
        }
    }

    /// `‖J q̇ − v_r‖²_W` at `qdot`.
    pub fn cost(&self, qdot: &DVector<f64>) -> f64 {
        let m = self.jacobian.nrows();
        let j = self.jacobian.as_slice();
        (0..m)
            .map(|i| {
                let jq: f64 = qdot.iter().enumerate().map(|(k, q)| j[i + k * m] * q).sum();
                let r = jq - self.reference[i];
                self.weight[i] * r * r
            })
            .sum()
    }
}

/// A task of the stack language: it fills `J`, `v_r` and `W` from the tick's context.
///
/// Implementations live one per file under `control/tasks/` and are registered by name in
/// [`crate::control::tasks::REGISTRY`]; the controller resolves the stack's names to them once.
pub trait Task: Send {
    /// Rows `m` of the task (fixed when the task is built).
    fn rows(&self) -> usize;

    /// The buffer [`Task::compute`] fills, made once; a task may write its constant parts here
    /// (the posture task's `J = I`) and leave them out of `compute`.
    fn allocate(&self, nv: usize) -> TaskTerm {
        TaskTerm::zeros(self.rows(), nv)
    }

    /// Writes this tick's `J` (m × nv), `v_r` and `W` into `term` (from [`Task::allocate`]). Returns
    /// `false` when the task has nothing to track this tick (VS with the features lost): it then
    /// sits out, and a level with no task left is skipped.
    fn compute(&mut self, ctx: &mut TickContext, term: &mut TaskTerm)
        -> Result<bool, ControlError>;
}
