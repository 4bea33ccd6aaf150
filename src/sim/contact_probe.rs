//! ContactProbe: which robot links touch, at a given configuration, on a model of its own.
//!
//! When self-contacts only get reported (the built-in setting), the physics model runs with
//! collision detection off — RK4 would otherwise detect collisions four times a step for
//! contacts that cannot push — and the probe detects them once per control tick instead.

use std::sync::Arc;

use crate::mujoco::{Data, Model, ObjectId, ObjectKind};

/// Detects self-contacts of a configuration; body names cached per geom.
pub struct ContactProbe {
    data: Option<Data>,
    geom_body: Vec<String>,
}

impl ContactProbe {
    /// Detects with `model` (collision detection on): the probe has its own Data.
    pub fn separate(model: Arc<Model>) -> Self {
        let geom_body = Self::names(&model);
        ContactProbe {
            data: Some(Data::new(model)),
            geom_body,
        }
    }

    /// Reads the contacts MuJoCo found in the physics state itself (they can push).
    pub fn in_physics(model: &Model) -> Self {
        ContactProbe {
            data: None,
            geom_body: Self::names(model),
        }
    }

    fn names(model: &Model) -> Vec<String> {
        (0..model.ngeom())
            .map(|g| {
                model.name_of(
                    ObjectKind::Body,
                    model
                        .geom_body(model.checked(g).expect("index below ngeom"))
                        .index(),
                )
            })
            .collect()
    }

    /// The sorted, distinct body pairs `A|B` in contact in `physics`'s configuration, and the
    /// deepest penetration among them [m] (0 without contact).
    pub fn probe(&mut self, physics: &Data) -> (Vec<String>, f64) {
        let contacts = match &mut self.data {
            Some(probe) => {
                probe.qpos_mut().copy_from_slice(physics.qpos());
                probe.kinematics();
                probe.collision();
                probe.contacts()
            }
            None => physics.contacts(),
        };
        let depth = contacts.iter().map(|c| -c.dist).fold(0.0, f64::max);
        let mut pairs: Vec<String> = contacts
            .iter()
            .map(|c| {
                let (a, b) = (&self.geom_body[c.geom1], &self.geom_body[c.geom2]);
                if a <= b {
                    format!("{a}|{b}")
                } else {
                    format!("{b}|{a}")
                }
            })
            .collect();
        pairs.sort();
        pairs.dedup();
        (pairs, depth)
    }
}
