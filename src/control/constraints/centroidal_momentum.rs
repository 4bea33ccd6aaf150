//! CentroidalMomentumConstraint `CMC`: `A(q) q̇ = h₀`, with `h₀ = 0` from rest (paper eq. 8).

use nalgebra::{DMatrix, DVector};

use crate::control::constraint::LinearConstraint;

/// Keeps the robot's centroidal momentum at `h₀` (6: linear [kg·m/s], angular [kg·m²/s]).
#[derive(Debug, Clone)]
pub struct CentroidalMomentumConstraint {
    momentum: DVector<f64>,
}

impl CentroidalMomentumConstraint {
    /// Keeping `h = h₀`.
    pub fn new(h0: [f64; 6]) -> Self {
        CentroidalMomentumConstraint {
            momentum: DVector::from_row_slice(&h0),
        }
    }

    /// `A q̇ = h₀` for the tick's centroidal momentum matrix `A` (6 × nv), which the
    /// controller computes once per tick and also uses for the momentum it reports.
    pub fn constraint(&self, a: &DMatrix<f64>) -> LinearConstraint {
        LinearConstraint {
            matrix: a.clone(),
            lower: self.momentum.clone(),
            upper: self.momentum.clone(),
        }
    }
}
