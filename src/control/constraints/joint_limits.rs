//! JointLimits `JOINTS`: position limits turned into velocity bounds over one control period, and velocity limits.

use crate::control::constraint::{Constraint, LinearConstraint};
use crate::control::context::{BuildContext, TickContext};
use crate::control::error::ControlError;
use crate::control::parameter::ParameterError;
use crate::robot::parts::Hinge;

/// `max(−q̇_max, (q_lo + m − q)/dt) ≤ q̇ ≤ min(q̇_max, (q_hi − m − q)/dt)` on every hinge.
#[derive(Debug, Clone)]
pub struct JointLimits {
    /// (qpos index, dof, lower, upper) per hinge.
    rows: Vec<(usize, usize, f64, f64)>,
    dt: f64,
    max_velocity: f64,
}

/// `JOINTS` as the stack language builds it: every hinge of the robot, the settings' margin and
/// velocity limit, over the control period.
pub fn build(ctx: &BuildContext) -> Result<Box<dyn Constraint>, ControlError> {
    let p: JointLimitParameters = ctx.settings.tasks.parameters()?;
    Ok(Box::new(JointLimits::new(
        &ctx.robot.hinges,
        ctx.settings.dt,
        p.margin,
        p.max_velocity,
    )?))
}

/// `JOINTS`' parameters: `[task.JOINTS]`, or the run config's `max_joint_velocity` and
/// `joint_limit_margin`.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct JointLimitParameters {
    /// The joint velocity limit [rad/s].
    pub max_velocity: f64,
    /// The margin inside the position limits [rad].
    pub margin: f64,
}

impl Default for JointLimitParameters {
    fn default() -> Self {
        JointLimitParameters {
            max_velocity: 1.0,
            margin: 0.0,
        }
    }
}

impl crate::control::settings::TaskParameters for JointLimitParameters {
    const NAME: &'static str = "JOINTS";
}

impl JointLimits {
    /// `hinges` with their ranges, the control period `dt` [s] > 0, a position `margin` [rad] ≥ 0
    /// and the velocity limit `max_velocity` [rad/s] > 0.
    pub fn new(
        hinges: &[Hinge],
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
        let mut rows = Vec::new();
        for h in hinges {
            let (lo, hi) = (h.range.0 + margin, h.range.1 - margin);
            if lo > hi {
                return Err(ParameterError::Invalid {
                    task: "JOINTS",
                    message: format!("margin {margin} rad is wider than the range of {}", h.name),
                });
            }
            rows.push((h.qpos, h.dof, lo, hi));
        }
        Ok(JointLimits {
            rows,
            dt,
            max_velocity,
        })
    }
}

impl Constraint for JointLimits {
    fn rows(&self) -> usize {
        self.rows.len()
    }

    /// One row per hinge, selecting its dof: constant, so written once.
    fn allocate(&self, nv: usize) -> LinearConstraint {
        let mut c = LinearConstraint::free(self.rows.len(), nv);
        for (r, &(_, dof, _, _)) in self.rows.iter().enumerate() {
            c.matrix[(r, dof)] = 1.0;
        }
        c
    }

    /// The bounds at the configuration.
    fn compute(
        &mut self,
        ctx: &mut TickContext,
        out: &mut LinearConstraint,
    ) -> Result<(), ControlError> {
        let q = ctx.cfg.qpos();
        for (r, &(qi, _, lo, hi)) in self.rows.iter().enumerate() {
            let l = ((lo - q[qi]) / self.dt).max(-self.max_velocity);
            let u = ((hi - q[qi]) / self.dt).min(self.max_velocity);
            // Outside the range (e.g. a start beyond the margin) only motion back inside is allowed.
            out.lower[r] = l.min(u.max(0.0));
            out.upper[r] = u.max(l.min(0.0));
        }
        Ok(())
    }
}
