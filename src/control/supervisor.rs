//! Supervisor: what switches a stack's tasks on and off and feeds them references between ticks
//! (a reorientation's cycles), through one channel every task reads by its own name.

use crate::control::observation::Observation;
use crate::robot::configuration::Configuration;

/// This tick's switches and references, by task name (as the stack language names them).
/// Kept across ticks and changed in place, so that a tick allocates nothing.
#[derive(Debug, Clone, Default)]
pub struct Supervision {
    inactive: Vec<&'static str>,
    references: Vec<(&'static str, Vec<f64>)>,
    base_anchor: Option<[f64; 4]>,
}

impl Supervision {
    /// Whether the task `name` acts this tick (every task does until told otherwise).
    pub fn is_active(&self, name: &str) -> bool {
        !self.inactive.contains(&name)
    }

    /// Switches `name` on or off from this tick on.
    pub fn set_active(&mut self, name: &'static str, active: bool) {
        let at = self.inactive.iter().position(|n| *n == name);
        match (active, at) {
            (true, Some(i)) => {
                self.inactive.swap_remove(i);
            }
            (false, None) => self.inactive.push(name),
            _ => {}
        }
    }

    /// The reference `name` tracks this tick instead of its own target, if one is fed.
    pub fn reference(&self, name: &str) -> Option<&[f64]> {
        self.references
            .iter()
            .find(|(n, r)| *n == name && !r.is_empty())
            .map(|(_, r)| r.as_slice())
    }

    /// Feeds `name` the reference `value` (copied into the buffer kept for it).
    pub fn set_reference(&mut self, name: &'static str, value: &[f64]) {
        match self.references.iter_mut().find(|(n, _)| *n == name) {
            Some((_, r)) => {
                r.clear();
                r.extend_from_slice(value);
            }
            None => self.references.push((name, value.to_vec())),
        }
    }

    /// Re-anchors the controller's model on a measured base attitude (w x y z, world frame)
    /// before this tick's step: its base, integrated open loop from the commanded velocities,
    /// drifts from the physics' as the servos lag.
    pub fn anchor_base(&mut self, attitude: [f64; 4]) {
        self.base_anchor = Some(attitude);
    }

    /// The attitude to re-anchor the base on, once (see [`Supervision::anchor_base`]).
    pub fn take_base_anchor(&mut self) -> Option<[f64; 4]> {
        self.base_anchor.take()
    }

    /// `name` goes back to its own target.
    pub fn clear_reference(&mut self, name: &str) {
        if let Some((_, r)) = self.references.iter_mut().find(|(n, _)| *n == name) {
            r.clear();
        }
    }
}

/// Decides, before each control tick of floatsim's stack, which tasks act and what they track.
pub trait Supervisor: Send {
    /// Sets `supervision` for the tick at `t` [s] from the commanded configuration `cfg` and
    /// what the camera gave.
    fn supervise(
        &mut self,
        t: f64,
        cfg: &Configuration,
        observation: &Observation,
        supervision: &mut Supervision,
    );

    /// Files it leaves in the run directory when the run ends: (name, contents).
    fn files(&self) -> Vec<(&'static str, String)> {
        Vec::new()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn switches_and_references_are_by_name_and_reversible() {
        let mut s = Supervision::default();
        assert!(s.is_active("VS"));
        s.set_active("VS", false);
        s.set_active("VS", false);
        assert!(!s.is_active("VS") && s.is_active("P"));
        s.set_active("VS", true);
        assert!(s.is_active("VS"));
        assert_eq!(s.reference("P"), None);
        s.set_reference("P", &[1.0, 2.0]);
        s.set_reference("P", &[3.0]);
        assert_eq!(s.reference("P"), Some(&[3.0][..]));
        s.clear_reference("P");
        assert_eq!(s.reference("P"), None);
        // A re-anchoring is taken once.
        assert_eq!(s.take_base_anchor(), None);
        s.anchor_base([0.0, 0.0, 0.0, 1.0]);
        assert_eq!(s.take_base_anchor(), Some([0.0, 0.0, 0.0, 1.0]));
        assert_eq!(s.take_base_anchor(), None);
    }
}
