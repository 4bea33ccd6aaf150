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
        // Rows a block at a time, the Jacobian read down its columns (its storage order): each
        // row's products are still added in column order, so the numbers are a row-by-row
        // dot product's.
        const BLOCK: usize = 8;
        let m = self.jacobian.nrows();
        let j = self.jacobian.as_slice();
        let mut total = -0.0;
        for start in (0..m).step_by(BLOCK) {
            let rows = BLOCK.min(m - start);
            let mut jq = [-0.0f64; BLOCK];
            for (k, q) in qdot.iter().enumerate() {
                let column = &j[start + k * m..start + k * m + rows];
                for (a, v) in jq.iter_mut().zip(column) {
                    *a += v * q;
                }
            }
            for (b, jq) in jq[..rows].iter().enumerate() {
                let r = jq - self.reference[start + b];
                total += self.weight[start + b] * r * r;
            }
        }
        total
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

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// `‖J q̇ − v_r‖²_W` written row by row, each row a dot product in column order.
    fn row_by_row(t: &TaskTerm, qdot: &DVector<f64>) -> f64 {
        let m = t.jacobian.nrows();
        let j = t.jacobian.as_slice();
        (0..m)
            .map(|i| {
                let jq: f64 = qdot.iter().enumerate().map(|(k, q)| j[i + k * m] * q).sum();
                let r = jq - t.reference[i];
                t.weight[i] * r * r
            })
            .sum()
    }

    #[test]
    fn the_cost_is_the_row_by_row_sum_bit_for_bit() {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        for rows in [1, 3, 6, 8, 9, 17, 36] {
            let nv = 36;
            let mut t = TaskTerm::zeros(rows, nv);
            // Entries over many magnitudes, some zeros, so that rounding shows any reordering.
            for v in t.jacobian.iter_mut() {
                *v = if rng.gen_bool(0.2) {
                    0.0
                } else {
                    rng.gen_range(-1.0..1.0) * 10f64.powi(rng.gen_range(-8..8))
                };
            }
            t.reference = DVector::from_fn(rows, |_, _| rng.gen_range(-5.0..5.0));
            t.weight = DVector::from_fn(rows, |_, _| rng.gen_range(0.0..3.0));
            let qdot = DVector::from_fn(nv, |_, _| rng.gen_range(-2.0..2.0) * 1e3);
            assert_eq!(
                t.cost(&qdot).to_bits(),
                row_by_row(&t, &qdot).to_bits(),
                "{rows} rows"
            );
        }
    }
}
