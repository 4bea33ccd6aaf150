//! ContactProbe: which robot links touch, at a given configuration, on a model of its own.
//!
//! When self-contacts only get reported (`detect`), the physics model runs with collision
//! detection off — RK4 would otherwise detect collisions four times a step for contacts that
//! cannot push — and the probe detects them once per control tick instead, on its own model.
//! It skips MuJoCo's collision pass on ticks where no pair can touch: when the nearest pair of
//! links (exact distances, from the ground truth) is more than [`SKIP_DISTANCE`] plus twice the
//! largest geom `margin` apart (MuJoCo generates contacts up to the pair's margin, at most the
//! sum of the two). MuJoCo's contact distance is never smaller than the exact one, so no contact
//! is missed.

use std::sync::Arc;

use crate::mujoco::{Contact, Data, GeomId, Model, ObjectId, ObjectKind};

/// Nearest links farther apart than this [m] plus their margins cannot be in contact.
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
    /// Links nearer than this [m] may be in contact: [`SKIP_DISTANCE`] + 2 · the largest margin.
    skip_beyond: f64,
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
            skip_beyond: SKIP_DISTANCE
                + 2.0
                    * (0..model.ngeom())
                        .filter_map(|g| model.checked::<GeomId>(g).ok())
                        .filter(|&g| model.geom_collides(g))
                        .map(|g| model.geom_margin(g))
                        .fold(0.0, f64::max),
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
    /// and returns the deepest penetration among them [m] (0 without contact). A probe
    /// [`in_physics`](Self::in_physics) reads `stepped`, the contacts of the physics' last
    /// collision pass (the step into this state). `nearest` [m] bounds every pair's distance
    /// from below (None if unknown): far enough, the collision pass is skipped.
    pub fn probe(&mut self, physics: &Data, stepped: &[Contact], nearest: Option<f64>) -> f64 {
        self.pairs.clear();
        let found;
        let contacts = match &mut self.data {
            Some(probe) => {
                if !self.every_tick && nearest.is_some_and(|d| d > self.skip_beyond) {
                    return 0.0;
                }
                probe.qpos_mut().copy_from_slice(physics.qpos());
                probe.kinematics();
                probe.collision();
                found = probe.contacts();
                &found
            }
            None => stepped,
        };
        let mut depth: f64 = 0.0;
        for c in contacts {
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

#[cfg(test)]
mod tests {
    use super::*;

    /// Two capsules 3 mm apart, each with a 4 mm margin: MuJoCo reports their contact.
    const MARGINS: &str = r#"<mujoco>
      <option gravity="0 0 0"/>
      <worldbody>
        <body name="a" pos="0 0 0"><freejoint/>
          <geom type="capsule" size="0.02 0.1" margin="0.004"/></body>
        <body name="b" pos="0.043 0 0"><freejoint/>
          <geom type="capsule" size="0.02 0.1" margin="0.004"/></body>
      </worldbody>
    </mujoco>"#;

    #[test]
    fn links_within_their_margins_are_probed_although_farther_than_the_skip_distance() {
        let model = Arc::new(Model::from_xml_string(MARGINS).expect("valid MJCF"));
        let mut physics = Data::new(model.clone());
        physics.kinematics();
        let mut probe = ContactProbe::separate(model.clone());
        // The exact distance of the two capsules, beyond SKIP_DISTANCE but within the margins.
        let nearest = 0.043 - 0.04;
        assert!(nearest > SKIP_DISTANCE);
        probe.probe(&physics, &[], Some(nearest));
        let mut every = ContactProbe::separate(model).every_tick();
        every.probe(&physics, &[], Some(nearest));
        assert_eq!(
            every.pairs().len(),
            1,
            "MuJoCo reports the pair within its margins"
        );
        assert_eq!(
            probe
                .pairs()
                .iter()
                .map(|&p| probe.pair_name(p))
                .collect::<Vec<_>>(),
            ["a|b"]
        );
    }
}
