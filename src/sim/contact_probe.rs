//! ContactProbe: which robot links touch, at a given configuration, on a model of its own.
//!
//! When self-contacts only get reported (`detect`), the physics model runs with collision
//! detection off — RK4 would otherwise detect collisions four times a step for contacts that
//! cannot push — and the probe detects them once per control tick instead, on its own model.
//! It skips MuJoCo's collision pass on ticks where no pair can touch: when the nearest pair of
//! links (exact distances, from the ground truth) is more than [`SKIP_DISTANCE`] apart. MuJoCo's
//! contact distance is never smaller than the exact one, so no contact is missed.

use std::sync::Arc;

use crate::mujoco::{Data, GeomId, Model, ObjectId, ObjectKind};

/// Nearest links farther apart than this [m] cannot be in contact.
pub const SKIP_DISTANCE: f64 = 1e-3;

/// Detects self-contacts of a configuration.
pub struct ContactProbe {
    data: Option<Data>,
    /// The body of each geom.
    geom_body: Vec<usize>,
    body_names: Vec<String>,
    /// This tick's distinct body pairs in contact, sorted by name.
    pairs: Vec<(usize, usize)>,
    every_tick: bool,
}

impl ContactProbe {
    /// Detects with `model` (collision detection on): the probe has its own Data.
    pub fn separate(model: Arc<Model>) -> Self {
        let mut probe = Self::new(&model);
        probe.data = Some(Data::new(model));
        probe
    }

    /// Reads the contacts MuJoCo found in the physics state itself (they can push).
    pub fn in_physics(model: &Model) -> Self {
        Self::new(model)
    }

    fn new(model: &Model) -> Self {
        ContactProbe {
            data: None,
            geom_body: (0..model.ngeom())
                .map(|g| {
                    let geom: GeomId = model.checked(g).expect("index below ngeom");
                    model.geom_body(geom).index()
                })
                .collect(),
            body_names: model.names(ObjectKind::Body),
            pairs: Vec::with_capacity(64),
            every_tick: false,
        }
    }

    /// The same probe, running MuJoCo's collision pass at every tick (the reference the skip
    /// is tested against).
    pub fn every_tick(mut self) -> Self {
        self.every_tick = true;
        self
    }

    /// The body pairs in contact at the last probe, sorted by name.
    pub fn pairs(&self) -> &[(usize, usize)] {
        &self.pairs
    }

    /// The body pair `A|B` (sorted names).
    pub fn pair_name(&self, (a, b): (usize, usize)) -> String {
        format!("{}|{}", self.body_names[a], self.body_names[b])
    }

    /// Finds the distinct body pairs in contact in `physics`'s configuration ([`pairs`](Self::pairs))
    /// and returns the deepest penetration among them [m] (0 without contact). `nearest` [m]
    /// bounds every pair's distance from below (None if unknown): far enough, the collision
    /// pass is skipped.
    pub fn probe(&mut self, physics: &Data, nearest: Option<f64>) -> f64 {
        self.pairs.clear();
        let contacts = match &mut self.data {
            Some(probe) => {
                if !self.every_tick && nearest.is_some_and(|d| d > SKIP_DISTANCE) {
                    return 0.0;
                }
                probe.qpos_mut().copy_from_slice(physics.qpos());
                probe.kinematics();
                probe.collision();
                probe.contacts()
            }
            None => physics.contacts(),
        };
        let mut depth: f64 = 0.0;
        for c in &contacts {
            depth = depth.max(-c.dist);
            let (a, b) = (self.geom_body[c.geom1], self.geom_body[c.geom2]);
            let pair = if self.body_names[a] <= self.body_names[b] {
                (a, b)
            } else {
                (b, a)
            };
            if !self.pairs.contains(&pair) {
                self.pairs.push(pair);
            }
        }
        let names = &self.body_names;
        self.pairs
            .sort_by(|x, y| (&names[x.0], &names[x.1]).cmp(&(&names[y.0], &names[y.1])));
        depth
    }
}
