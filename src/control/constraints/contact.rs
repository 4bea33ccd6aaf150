//! ContactConstraint `CONT`: `J_c q̇ = 0` for the held frames (paper eq. 10).

use nalgebra::{DMatrix, DVector};

use crate::control::constraint::LinearConstraint;
use crate::mujoco::MujocoError;
use crate::robot::configuration::{Axes, Configuration, FrameRef};

/// Keeps named frames (e.g. the feet in a foot restraint) still: 6 rows per frame.
#[derive(Debug, Clone)]
pub struct ContactConstraint {
    frames: Vec<FrameRef>,
}

impl ContactConstraint {
    /// The frames held in contact.
    pub fn new(frames: Vec<FrameRef>) -> Self {
        ContactConstraint { frames }
    }

    /// `J_c q̇ = 0`, `J_c` the stacked world Jacobians (6·k × nv).
    pub fn constraint(&self, cfg: &mut Configuration) -> Result<LinearConstraint, MujocoError> {
        let nv = cfg.model().nv();
        let mut matrix = DMatrix::zeros(6 * self.frames.len(), nv);
        for (i, f) in self.frames.iter().enumerate() {
            matrix
                .rows_mut(6 * i, 6)
                .copy_from(&cfg.jacobian(*f, Axes::World)?);
        }
        let zeros = DVector::zeros(matrix.nrows());
        Ok(LinearConstraint {
            matrix,
            lower: zeros.clone(),
            upper: zeros,
        })
    }
}
