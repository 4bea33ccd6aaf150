//! CentroidalMomentumConstraint `CMC`: `A(q) q̇ = h₀`, with `h₀ = 0` from rest (paper eq. 8).

use nalgebra::DVector;

use crate::control::constraint::{Constraint, LinearConstraint};
use crate::control::context::{BuildContext, TickContext};
use crate::control::error::ControlError;

/// Keeps the robot's centroidal momentum at `h₀` (6: linear [kg·m/s], angular [kg·m²/s]).
#[derive(Debug, Clone)]
pub struct CentroidalMomentumConstraint {
    momentum: DVector<f64>,
}

/// `CMC` has no parameters of its own: h₀ is measured at t = 0.
#[derive(Debug, Clone, Copy, Default, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CentroidalMomentumParameters {}

impl crate::control::settings::TaskParameters for CentroidalMomentumParameters {
    const NAME: &'static str = "CMC";
}

/// `CMC` as the stack language builds it: h₀ is the momentum measured at t = 0 (zero from rest,
/// as in the paper).
pub fn build(ctx: &BuildContext) -> Result<Box<dyn Constraint>, ControlError> {
    Ok(Box::new(CentroidalMomentumConstraint::new(
        ctx.settings.initial_momentum,
    )))
}

impl CentroidalMomentumConstraint {
    /// Keeping `h = h₀`.
    pub fn new(h0: [f64; 6]) -> Self {
        CentroidalMomentumConstraint {
            momentum: DVector::from_row_slice(&h0),
        }
    }
}

impl Constraint for CentroidalMomentumConstraint {
    fn rows(&self) -> usize {
        6
    }

    /// `A q̇ = h₀` for the tick's centroidal momentum matrix `A` (6 × nv), which the controller
    /// computes once per tick and also uses for the momentum it reports.
    fn compute(
        &mut self,
        ctx: &mut TickContext,
        out: &mut LinearConstraint,
    ) -> Result<(), ControlError> {
        out.matrix.copy_from(ctx.centroidal_matrix);
        out.lower.copy_from(&self.momentum);
        out.upper.copy_from(&self.momentum);
        Ok(())
    }
}
