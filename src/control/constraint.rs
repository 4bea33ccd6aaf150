//! Constraint: `lower ≤ C q̇ ≤ upper` (OpenSoT's bilateral form; equal bounds are equalities), and
//! the contract every constraint implements.

use nalgebra::{DMatrix, DVector};

use crate::control::context::TickContext;
use crate::control::error::ControlError;

/// Bilateral linear constraint `lower ≤ C q̇ ≤ upper` (OpenSoT's form); `lower == upper` rows are
/// equalities, and rows with `lower = −∞`, `upper = +∞` are free (they constrain nothing, so the
/// cascade leaves them out).
#[derive(Debug, Clone, PartialEq)]
pub struct LinearConstraint {
    /// `C`, `c × nv`.
    pub matrix: DMatrix<f64>,
    /// Length `c`; `−∞` for none.
    pub lower: DVector<f64>,
    /// Length `c`; `+∞` for none.
    pub upper: DVector<f64>,
}

impl LinearConstraint {
    /// `c` free rows over `nv` variables, the buffer a constraint fills every tick.
    pub fn free(rows: usize, nv: usize) -> Self {
        LinearConstraint {
            matrix: DMatrix::zeros(rows, nv),
            lower: DVector::from_element(rows, f64::NEG_INFINITY),
            upper: DVector::from_element(rows, f64::INFINITY),
        }
    }

    /// `C q̇ = b`, e.g. the centroidal momentum constraint `A q̇ = 0` (paper eq. 8, `A` is `6 × nv`).
    pub fn equality(matrix: DMatrix<f64>, rhs: DVector<f64>) -> Self {
        LinearConstraint {
            matrix,
            lower: rhs.clone(),
            upper: rhs,
        }
    }

    /// Whether row `i` constrains nothing (both bounds infinite).
    pub fn is_free(&self, i: usize) -> bool {
        self.lower[i] == f64::NEG_INFINITY && self.upper[i] == f64::INFINITY
    }
}

/// A constraint of the stack language: it fills `C`, `lower` and `upper` from the tick's context.
///
/// Implementations live one per file under `control/constraints/` and are registered by name in
/// [`crate::control::constraints::REGISTRY`]; every level of the stack is subject to all of them.
pub trait Constraint: Send {
    /// Rows of the constraint (fixed when it is built; unused rows are left free).
    fn rows(&self) -> usize;

    /// The buffer [`Constraint::compute`] fills, made once; a constraint may write its constant
    /// parts here (the selection matrix of `JOINTS`) and leave them out of `compute`.
    fn allocate(&self, nv: usize) -> LinearConstraint {
        LinearConstraint::free(self.rows(), nv)
    }

    /// Writes this tick's `C` (rows × nv) and bounds into `out` (from [`Constraint::allocate`]).
    fn compute(
        &mut self,
        ctx: &mut TickContext,
        out: &mut LinearConstraint,
    ) -> Result<(), ControlError>;

    /// What the constraint made of its inputs when it was built, where that differs from what its
    /// parameters say on their own (the run's summary lists it under `controller_notes`).
    fn notes(&self) -> Vec<String> {
        Vec::new()
    }
}
