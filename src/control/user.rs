//! UserController: a user's controller in the loop — its joint commands checked, completed with
//! the base twist the centroidal momentum allows, and integrated into the commanded posture.

use nalgebra::{DMatrix, DVector};

use crate::control::command_source::{CommandSource, TickInput, TickRecord};
use crate::control::error::ControlError;
use crate::robot::centroidal::CentroidalMomentum;
use crate::robot::configuration::Configuration;
use crate::robot::parts::Robot;

/// A command of a user's controller for one control tick.
#[derive(Debug, Clone, PartialEq)]
pub enum JointCommand {
    /// Velocities [rad/s]: n entries (the hinges, in hinge order), or nv (`q̇` of MuJoCo's
    /// convention: the base twist first, as floatsim's own stack commands it).
    Velocity(Vec<f64>),
    /// Joint positions [rad] (n): the servos' references for this tick.
    Position(Vec<f64>),
}

impl JointCommand {
    /// Checks the command for a robot of `n` hinges and `nv` dofs: finite entries, and n of
    /// them (or nv velocities with the base twist first). Every caller (a lockstep client,
    /// Python) gets these words.
    pub fn check(&self, n: usize, nv: usize) -> Result<(), ControlError> {
        let (values, what) = match self {
            JointCommand::Velocity(v) => (v, "velocity"),
            JointCommand::Position(q) => (q, "position"),
        };
        if let Some(k) = values.iter().position(|v| !v.is_finite()) {
            return Err(ControlError::External(format!(
                "the {what} command's entry {k} is {} (every entry must be a finite number)",
                values[k]
            )));
        }
        let expected = match self {
            JointCommand::Velocity(_) => {
                format!("{n} joint velocities or {nv} (with the base twist first)")
            }
            JointCommand::Position(_) => format!("{n} joint positions"),
        };
        let full = matches!(self, JointCommand::Velocity(_)) && values.len() == nv;
        if !full && values.len() != n {
            return Err(ControlError::External(format!(
                "the {what} command has {} entries; it takes {expected}",
                values.len()
            )));
        }
        Ok(())
    }
}

/// Where a user's commands come from: a process over the lockstep protocol, or Python.
pub trait CommandClient {
    /// What the summary calls the controller.
    fn name(&self) -> String;
    /// The command for this tick. `record` comes filled for a controller that reports nothing
    /// (status `external`, task error NaN, momentum NaN: computed by floatsim); a client may
    /// report its own.
    fn command(
        &mut self,
        input: &TickInput<'_>,
        record: &mut TickRecord,
    ) -> Result<JointCommand, ControlError>;
    /// The run is over (a process is told so and waited for).
    fn finish(&mut self) {}
    /// Wall times of the round trips [µs], if it measures them.
    fn round_trips(&self) -> Option<crate::timing::TickStats> {
        None
    }
    /// Whether it reads the camera's frames ([`TickInput::frame`]).
    fn reads_frames(&self) -> bool {
        false
    }
}

/// A user's controller driving the commanded configuration `q` on the controller's model.
///
/// A command of n joint velocities `q̇_j` is completed with the base twist that keeps the
/// momentum the robot started with on that model, `v_b = A_b⁻¹ (h₀ − A_j q̇_j)` (paper eq. 8
/// solved for the base); a position command `q_j` is the velocity `(q_j − q_j,commanded) / dt`.
/// `q ← q ⊕ q̇·dt` then, exactly as floatsim's own stack integrates its `q̇*`.
pub struct UserController<C: CommandClient> {
    client: C,
    cfg: Configuration,
    robot: Robot,
    dt: f64,
    initial_momentum: DVector<f64>,
    cmm: CentroidalMomentum,
    a: DMatrix<f64>,
    qdot: DVector<f64>,
    momentum: DVector<f64>,
}

impl<C: CommandClient> UserController<C> {
    /// `client` commanding `cfg` (the controller's model at the initial posture) of `robot`
    /// every `dt` [s]; `initial_momentum` is h₀ (6: linear, angular about the CoM).
    pub fn new(
        client: C,
        cfg: Configuration,
        robot: Robot,
        dt: f64,
        initial_momentum: [f64; 6],
    ) -> Self {
        let nv = cfg.model().nv();
        UserController {
            client,
            cmm: CentroidalMomentum::new(robot.base),
            cfg,
            robot,
            dt,
            initial_momentum: DVector::from_column_slice(&initial_momentum),
            a: DMatrix::zeros(6, nv),
            qdot: DVector::zeros(nv),
            momentum: DVector::zeros(6),
        }
    }

    /// The client.
    pub fn client(&self) -> &C {
        &self.client
    }

    /// The client, to hand it this tick's command.
    pub fn client_mut(&mut self) -> &mut C {
        &mut self.client
    }

    /// Checks `command` and turns it into `q̇` (nv) at the current configuration.
    fn velocity(&mut self, command: &JointCommand) -> Result<(), ControlError> {
        let (n, nv) = (self.robot.hinges.len(), self.cfg.model().nv());
        command.check(n, nv)?;
        let values = match command {
            JointCommand::Velocity(v) | JointCommand::Position(v) => v,
        };
        let full = matches!(command, JointCommand::Velocity(_)) && values.len() == nv;
        self.cmm.compute_into(&self.cfg, &mut self.a);
        if full {
            self.qdot.as_mut_slice().copy_from_slice(values);
            return Ok(());
        }
        let q = self.cfg.qpos();
        for (h, &v) in self.robot.hinges.iter().zip(values) {
            self.qdot[h.dof] = match command {
                JointCommand::Velocity(_) => v,
                JointCommand::Position(_) => (v - q[h.qpos]) / self.dt,
            };
        }
        let b = self.robot.base_dof;
        for k in b..b + 6 {
            self.qdot[k] = 0.0;
        }
        let joints = &self.a * &self.qdot;
        let a_base = self.a.columns(b, 6).into_owned();
        let twist = a_base
            .lu()
            .solve(&(&self.initial_momentum - joints))
            .ok_or_else(|| {
                ControlError::External(
                    "the base's centroidal inertia is singular: no base twist keeps the momentum"
                        .into(),
                )
            })?;
        self.qdot.rows_mut(b, 6).copy_from(&twist);
        Ok(())
    }
}

impl<C: CommandClient> CommandSource for UserController<C> {
    fn name(&self) -> String {
        self.client.name()
    }

    fn levels(&self) -> usize {
        1
    }

    fn configuration(&self) -> &Configuration {
        &self.cfg
    }

    fn robot(&self) -> &Robot {
        &self.robot
    }

    fn initial_momentum(&self) -> [f64; 6] {
        std::array::from_fn(|i| self.initial_momentum[i])
    }

    fn tick(&mut self, input: &TickInput<'_>, record: &mut TickRecord) -> Result<(), ControlError> {
        record.status.fill("external");
        record.task_error.fill(f64::NAN);
        record.commanded_momentum = f64::NAN;
        let command = self.client.command(input, record)?;
        self.velocity(&command)
            .map_err(|e| ControlError::External(format!("{}: {e}", self.client.name())))?;
        self.a.mul_to(&self.qdot, &mut self.momentum);
        if record.commanded_momentum.is_nan() {
            record.commanded_momentum = self.momentum.norm();
        }
        record.momentum_residual =
            crate::control::controller::residual(&self.momentum, &self.initial_momentum());
        self.cfg.integrate(self.qdot.as_slice(), self.dt)?;
        Ok(())
    }

    fn finish(&mut self) {
        self.client.finish();
    }

    fn round_trips(&self) -> Option<crate::timing::TickStats> {
        self.client.round_trips()
    }

    fn reads_frames(&self) -> bool {
        self.client.reads_frames()
    }
}
