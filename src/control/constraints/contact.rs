//! ContactConstraint `CONT`: `J_c q̇ = 0` for the held frames (paper eq. 10).

use nalgebra::DMatrix;

use crate::control::constraint::{Constraint, LinearConstraint};
use crate::control::context::{BuildContext, TickContext};
use crate::control::error::ControlError;
use crate::control::parameter::ParameterError;
use crate::robot::configuration::{Axes, FrameRef};

/// Keeps named frames (e.g. the feet in a foot restraint) still: 6 rows per frame.
#[derive(Debug, Clone)]
pub struct ContactConstraint {
    frames: Vec<FrameRef>,
    /// One frame's Jacobian (6 × nv), the buffer of every tick.
    jacobian: DMatrix<f64>,
}

/// `CONT` has no parameters of its own: it holds the robot's feet.
#[derive(Debug, Clone, Copy, Default, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ContactParameters {}

impl crate::control::settings::TaskParameters for ContactParameters {
    const NAME: &'static str = "CONT";
}

/// `CONT` as the stack language builds it: the robot's feet, which its scene holds.
pub fn build(ctx: &BuildContext) -> Result<Box<dyn Constraint>, ControlError> {
    let feet = &ctx.settings.robot.feet;
    if feet.is_empty() {
        return Err(ParameterError::Invalid {
            task: "CONT",
            message: "CONT holds the feet, and the robot names none (feet = [...] in its profile)"
                .into(),
        }
        .into());
    }
    let frames = feet
        .iter()
        .map(|f| ctx.model.body(f).map(FrameRef::Body))
        .collect::<Result<Vec<_>, _>>()?;
    Ok(Box::new(ContactConstraint::new(frames)))
}

impl ContactConstraint {
    /// The frames held in contact.
    pub fn new(frames: Vec<FrameRef>) -> Self {
        ContactConstraint {
            frames,
            jacobian: DMatrix::zeros(6, 0),
        }
    }
}

impl Constraint for ContactConstraint {
    fn rows(&self) -> usize {
        6 * self.frames.len()
    }

    fn allocate(&self, nv: usize) -> LinearConstraint {
        let mut c = LinearConstraint::free(self.rows(), nv);
        c.lower.fill(0.0);
        c.upper.fill(0.0);
        c
    }

    /// `J_c q̇ = 0`, `J_c` the stacked world Jacobians (6·k × nv).
    fn compute(
        &mut self,
        ctx: &mut TickContext,
        out: &mut LinearConstraint,
    ) -> Result<(), ControlError> {
        let nv = out.matrix.ncols();
        if self.jacobian.ncols() != nv {
            self.jacobian = DMatrix::zeros(6, nv);
        }
        for (i, f) in self.frames.iter().enumerate() {
            ctx.cfg.jacobian_into(*f, Axes::World, &mut self.jacobian)?;
            out.matrix.rows_mut(6 * i, 6).copy_from(&self.jacobian);
        }
        Ok(())
    }
}
