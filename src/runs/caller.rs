//! CallerSource: a user's controller whose commands are handed in, tick by tick, by the caller
//! that steps the loop (Python's `Simulation.step`), rather than read from a process.

use std::cell::RefCell;
use std::rc::Rc;

use crate::control::command_source::{CommandSource, TickInput, TickRecord};
use crate::control::error::ControlError;
use crate::control::user::{CommandClient, JointCommand, UserController};
use crate::robot::configuration::Configuration;
use crate::robot::parts::Robot;

/// What the caller hands in for the next control tick.
#[derive(Debug)]
pub enum Handed {
    /// A command, and what the controller reports about it (floatsim's own stack reports its
    /// levels' status and task errors; a user's numpy controller reports nothing).
    Command(JointCommand, Option<TickRecord>),
    /// The controller failed this tick (a stack's QP failure: the run holds, as `floatsim run`).
    Failed(ControlError),
}

/// The slot a caller fills before each control tick.
pub type Slot = Rc<RefCell<Option<Handed>>>;

/// The client side of a [`Slot`].
struct SlotClient {
    name: String,
    slot: Slot,
}

impl CommandClient for SlotClient {
    fn name(&self) -> String {
        self.name.clone()
    }

    fn command(
        &mut self,
        _input: &TickInput<'_>,
        record: &mut TickRecord,
    ) -> Result<JointCommand, ControlError> {
        match self.slot.borrow_mut().take() {
            Some(Handed::Command(command, report)) => {
                if let Some(r) = report {
                    // A report of another stack's levels fills what it shares with this one.
                    for (w, v) in record.status.iter_mut().zip(&r.status) {
                        *w = v;
                    }
                    for (e, v) in record.task_error.iter_mut().zip(&r.task_error) {
                        *e = *v;
                    }
                    record.commanded_momentum = r.commanded_momentum;
                }
                Ok(command)
            }
            Some(Handed::Failed(e)) => Err(e),
            None => Err(ControlError::External(
                "no command was given for this control tick".into(),
            )),
        }
    }
}

/// A user's controller driven through a [`Slot`]: its commands integrated on the controller's
/// model exactly as [`UserController`] integrates a lockstep client's, reported under `name`
/// with `levels` status columns (those of the stack that commands it, when one does).
pub struct CallerSource {
    inner: UserController<SlotClient>,
    levels: usize,
}

impl CallerSource {
    /// The source of `setup`'s run, named `name` with `levels` levels; the caller fills the
    /// returned slot before each control tick.
    pub fn new(
        setup: &crate::config::setup::Setup,
        name: String,
        levels: usize,
    ) -> Result<(Self, Slot), crate::config::setup::SetupError> {
        let slot: Slot = Rc::new(RefCell::new(None));
        let inner = setup.user_controller(SlotClient {
            name,
            slot: slot.clone(),
        })?;
        Ok((
            CallerSource {
                inner,
                levels: levels.max(1),
            },
            slot,
        ))
    }
}

impl CommandSource for CallerSource {
    fn name(&self) -> String {
        self.inner.name()
    }

    fn levels(&self) -> usize {
        self.levels
    }

    fn configuration(&self) -> &Configuration {
        self.inner.configuration()
    }

    fn robot(&self) -> &Robot {
        self.inner.robot()
    }

    fn initial_momentum(&self) -> [f64; 6] {
        self.inner.initial_momentum()
    }

    fn tick(&mut self, input: &TickInput<'_>, record: &mut TickRecord) -> Result<(), ControlError> {
        self.inner.tick(input, record)
    }

    // The caller's observation holds the frame (Python's `obs.image`).
    fn reads_frames(&self) -> bool {
        true
    }
}
