//! JointLimits `JOINTS`: position limits turned into velocity bounds over one control period, and velocity limits.

use nalgebra::{DMatrix, DVector};

use crate::control::constraint::LinearConstraint;
use crate::control::task::ParameterError;
use crate::robot::coman::Hinge;
use crate::robot::configuration::Configuration;

/// `max(−q̇_max, (q_lo + m − q)/dt) ≤ q̇ ≤ min(q̇_max, (q_hi − m − q)/dt)` on every hinge.
#[derive(Debug, Clone)]
pub struct JointLimits {
    rows: Vec<(usize, usize, f64, f64)>,
    matrix: DMatrix<f64>,
    dt: f64,
    max_velocity: f64,
}

impl JointLimits {
    /// `hinges` with their ranges, the control period `dt` [s] > 0, a position `margin` [rad] ≥ 0
    /// and the velocity limit `max_velocity` [rad/s] > 0.
    pub fn new(
        hinges: &[Hinge],
        nv: usize,
        dt: f64,
        margin: f64,
        max_velocity: f64,
    ) -> Result<Self, ParameterError> {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(ParameterError::Invalid {
                task: "JOINTS",
                message: format!("control period {dt} s must be > 0"),
            });
        }
        if !(max_velocity.is_finite() && max_velocity > 0.0) {
            return Err(ParameterError::Invalid {
                task: "JOINTS",
                message: format!("velocity limit {max_velocity} rad/s must be > 0"),
            });
        }
        if !(margin.is_finite() && margin >= 0.0) {
            return Err(ParameterError::Invalid {
                task: "JOINTS",
                message: format!("margin {margin} rad must be ≥ 0"),
            });
        }
        let mut matrix = DMatrix::zeros(hinges.len(), nv);
        let mut rows = Vec::new();
        for (r, h) in hinges.iter().enumerate() {
            let (lo, hi) = (h.range.0 + margin, h.range.1 - margin);
            if lo > hi {
                return Err(ParameterError::Invalid {
                    task: "JOINTS",
                    message: format!("margin {margin} rad is wider than the range of {}", h.name),
                });
            }
            matrix[(r, h.dof)] = 1.0;
            rows.push((h.qpos, h.dof, lo, hi));
        }
        Ok(JointLimits {
            rows,
            matrix,
            dt,
            max_velocity,
        })
    }

    /// The bounds at the configuration (rows: one per hinge, selecting its dof).
    pub fn constraint(&self, cfg: &Configuration) -> LinearConstraint {
        let q = cfg.qpos();
        let n = self.rows.len();
        let mut lower = DVector::zeros(n);
        let mut upper = DVector::zeros(n);
        for (r, &(qi, _, lo, hi)) in self.rows.iter().enumerate() {
            let l = ((lo - q[qi]) / self.dt).max(-self.max_velocity);
            let u = ((hi - q[qi]) / self.dt).min(self.max_velocity);
            // Outside the range (e.g. a start beyond the margin) only motion back inside is allowed.
            lower[r] = l.min(u.max(0.0));
            upper[r] = u.max(l.min(0.0));
        }
        LinearConstraint {
            matrix: self.matrix.clone(),
            lower,
            upper,
        }
    }
}
