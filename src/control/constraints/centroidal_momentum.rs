//! CentroidalMomentumConstraint `CMC`: `A(q) q̇ = h₀`, with `h₀ = 0` from rest (paper eq. 8).

use nalgebra::{DMatrix, DVector};

use crate::control::constraint::LinearConstraint;
use crate::mujoco::BodyId;
use crate::robot::centroidal::CentroidalMomentum;
use crate::robot::configuration::Configuration;

/// Keeps the robot's centroidal momentum at `h₀` (6: linear [kg·m/s], angular [kg·m²/s]).
#[derive(Debug, Clone)]
pub struct CentroidalMomentumConstraint {
    cmm: CentroidalMomentum,
    momentum: DVector<f64>,
    matrix: DMatrix<f64>,
}

impl CentroidalMomentumConstraint {
    /// For the robot rooted at `root`, keeping `h = h₀`.
    pub fn new(root: BodyId, h0: [f64; 6]) -> Self {
        CentroidalMomentumConstraint {
            cmm: CentroidalMomentum::new(root),
            momentum: DVector::from_row_slice(&h0),
            matrix: DMatrix::zeros(0, 0),
        }
    }

    /// `A q̇ = h₀` at the configuration.
    pub fn constraint(&mut self, cfg: &Configuration) -> LinearConstraint {
        self.cmm.compute_into(cfg, &mut self.matrix);
        LinearConstraint {
            matrix: self.matrix.clone(),
            lower: self.momentum.clone(),
            upper: self.momentum.clone(),
        }
    }
}
