//! SelfCollisionAvoidance `SCA`: the velocity damper of Faverjon & Tournassoud on every pair of
//! the robot's collision geoms closer than the influence distance `d_i`:
//! `−nᵀ (J_p₂ − J_p₁) q̇ ≤ ξ (d − d_s)`, i.e. `ḋ ≥ −ξ (d − d_s)`.
//!
//! `d` is the signed distance, `p₁`, `p₂` the closest points and `n = (p₂ − p₁)/d`, all from the
//! controller's own model at its own configuration (the controller never reads the physics).
//! With the gain `ξ` in 1/s the bound is a velocity [m/s]: `d − d_s` decays at most as
//! `exp(−ξ t)`, so a pair that starts beyond the safety distance `d_s` never crosses it (to the
//! first order of a control period). It is OpenSoT's and tvm's damper
//! `ξ' (d − d_s) / (d_i − d_s)` with `ξ' = ξ (d_i − d_s)` in m/s; taking the gain per second
//! keeps its unit independent of the distances, and nothing is divided by the control period.
//! Pairs beyond `d_i` leave their rows free.

use crate::control::constraint::{Constraint, LinearConstraint};
use crate::control::context::{BuildContext, TickContext};
use crate::control::error::ControlError;
use crate::control::parameter::ParameterError;
use crate::robot::collision_pairs::{CollisionPairs, PairDistance};
use crate::robot::distance_bound::DistanceMemory;

/// The distances and gain of the damper.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SelfCollisionSettings {
    /// `d_s` [m] ≥ 0: the distance no pair may come closer than.
    pub safety_distance: f64,
    /// `d_i` [m] > `d_s`: pairs closer than this are constrained.
    pub influence_distance: f64,
    /// `ξ` [1/s] > 0: how fast a pair may close in on `d_s`.
    pub gain: f64,
}

impl Default for SelfCollisionSettings {
    /// COMAN's: 2 cm, 6 cm, 2/s (see the README for how they were chosen).
    fn default() -> Self {
        SelfCollisionSettings {
            safety_distance: 0.02,
            influence_distance: 0.06,
            gain: 2.0,
        }
    }
}

impl SelfCollisionSettings {
    /// Checks `0 ≤ d_s ≤ 0.5 m`, `d_s < d_i ≤ 1 m` and `ξ > 0`.
    pub fn validate(&self) -> Result<(), ParameterError> {
        match self.first_invalid() {
            None => Ok(()),
            Some((_, message)) => Err(ParameterError::Invalid {
                task: "SCA",
                message,
            }),
        }
    }

    /// The first invalid field (`safety_distance`, `influence_distance` or `gain`) and why.
    pub fn first_invalid(&self) -> Option<(&'static str, String)> {
        let (ds, di, xi) = (self.safety_distance, self.influence_distance, self.gain);
        if !(0.0..=MAX_SAFETY_DISTANCE_M).contains(&ds) {
            return Some((
                "safety_distance",
                format!("safety distance d_s = {ds} m must be ≥ 0 and ≤ {MAX_SAFETY_DISTANCE_M} m"),
            ));
        }
        if !(di > ds && di <= MAX_INFLUENCE_DISTANCE_M) {
            return Some((
                "influence_distance",
                format!(
                    "influence distance d_i = {di} m must be larger than the safety distance d_s = {ds} m and ≤ {MAX_INFLUENCE_DISTANCE_M} m"
                ),
            ));
        }
        if !(xi.is_finite() && xi > 0.0) {
            return Some(("gain", format!("gain ξ = {xi} 1/s must be > 0")));
        }
        None
    }
}

/// The largest safety distance d_s [m]: beyond it no posture keeps every pair of links apart.
pub const MAX_SAFETY_DISTANCE_M: f64 = 0.5;
/// The largest influence distance d_i [m].
pub const MAX_INFLUENCE_DISTANCE_M: f64 = 1.0;

/// The self-collision avoidance constraint.
#[derive(Debug, Clone)]
pub struct SelfCollisionAvoidance {
    pairs: CollisionPairs,
    settings: SelfCollisionSettings,
    near: Vec<PairDistance>,
    /// The pairs' last exact distances: pairs that provably stayed beyond `d_i` skip GJK.
    memory: DistanceMemory,
    jac1: Vec<f64>,
    jac2: Vec<f64>,
    /// Rows written at the last tick (the ones to free if fewer pairs are near now).
    used: usize,
    /// Each pair's floor in the damper: `d_s`, or, for a pair that starts closer than `d_s`, the
    /// farthest it has been since, up to `d_s` (a damper toward `d_s` would demand that it move
    /// apart, which links such as the two ends of a wrist cannot: the QP would fail every tick).
    floors: Vec<f64>,
    /// The pairs that start inside `d_s`, said in the run's summary.
    started_inside: Vec<String>,
}

/// `SCA` as the stack language builds it: the robot's pairs and the settings' distances and gain.
pub fn build(ctx: &BuildContext) -> Result<Box<dyn Constraint>, ControlError> {
    let mut sca = SelfCollisionAvoidance::new(
        CollisionPairs::new(ctx.model, ctx.robot.base)?,
        ctx.settings.tasks.parameters()?,
        ctx.model.nv(),
    )?;
    let start = crate::robot::configuration::Configuration::new(
        ctx.model.clone(),
        &ctx.settings.scene.initial_posture,
    )?;
    sca.floor_at_start(start.data());
    Ok(Box::new(sca))
}

impl SelfCollisionAvoidance {
    /// The damper on `pairs` with `settings`, for a model of `nv` dofs.
    pub fn new(
        pairs: CollisionPairs,
        settings: SelfCollisionSettings,
        nv: usize,
    ) -> Result<Self, ParameterError> {
        settings.validate()?;
        Ok(SelfCollisionAvoidance {
            near: Vec::with_capacity(pairs.len()),
            memory: DistanceMemory::default(),
            jac1: vec![0.0; 3 * nv],
            jac2: vec![0.0; 3 * nv],
            used: 0,
            floors: vec![settings.safety_distance; pairs.len()],
            started_inside: Vec::new(),
            pairs,
            settings,
        })
    }

    /// Lowers the floor of each pair closer than `d_s` at `start` to its distance there.
    pub fn floor_at_start(&mut self, start: &crate::mujoco::Data) {
        let d_s = self.settings.safety_distance;
        let mut inside = Vec::new();
        self.pairs.within(start, d_s, &mut inside);
        for near in inside {
            let (k, d) = (near.pair, near.closest.distance);
            self.floors[k] = d;
            self.started_inside.push(format!(
                "SCA: {} start {:.1} mm apart, inside the safety distance d_s = {:.1} mm: they are kept from coming closer, and their floor follows them out to d_s",
                self.pairs.name(k),
                d * 1e3,
                d_s * 1e3
            ));
        }
    }
}

impl Constraint for SelfCollisionAvoidance {
    /// One row per candidate pair: the most that can be near at once.
    fn rows(&self) -> usize {
        self.pairs.len()
    }

    fn compute(
        &mut self,
        ctx: &mut TickContext,
        out: &mut LinearConstraint,
    ) -> Result<(), ControlError> {
        let s = self.settings;
        self.pairs.within_remembering(
            ctx.cfg.data(),
            s.influence_distance,
            &mut self.memory,
            &mut self.near,
        );
        let nv = out.matrix.ncols();
        for (row, near) in self.near.iter().enumerate() {
            let c = &near.closest;
            let (b1, b2) = self.pairs.bodies(near.pair);
            ctx.cfg
                .point_jacobian(b1, [c.p1.x, c.p1.y, c.p1.z], &mut self.jac1)?;
            ctx.cfg
                .point_jacobian(b2, [c.p2.x, c.p2.y, c.p2.z], &mut self.jac2)?;
            // −nᵀ (J_p₂ − J_p₁), column by column (the Jacobians are 3 × nv row-major).
            for k in 0..nv {
                let mut v = 0.0;
                for a in 0..3 {
                    v -= c.normal[a] * (self.jac2[a * nv + k] - self.jac1[a * nv + k]);
                }
                out.matrix[(row, k)] = v;
            }
            out.lower[row] = f64::NEG_INFINITY;
            // A pair that started inside d_s: its floor follows it out to d_s, never back.
            let floor = &mut self.floors[near.pair];
            *floor = floor.max(c.distance.min(s.safety_distance));
            out.upper[row] = s.gain * (c.distance - *floor);
        }
        for row in self.near.len()..self.used {
            out.lower[row] = f64::NEG_INFINITY;
            out.upper[row] = f64::INFINITY;
        }
        self.used = self.near.len();
        Ok(())
    }

    fn notes(&self) -> Vec<String> {
        self.started_inside.clone()
    }
}

impl crate::control::settings::TaskParameters for SelfCollisionSettings {
    const NAME: &'static str = "SCA";
    fn validate(&self) -> Result<(), ParameterError> {
        SelfCollisionSettings::validate(self)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::context::Observation;
    use crate::robot::configuration::Configuration;
    use crate::robot::finite_difference::directional_derivative;
    use nalgebra::DMatrix;
    use rand::{Rng, SeedableRng};

    #[test]
    fn each_row_is_the_rate_of_its_distance_to_one_part_in_a_million() {
        let model = crate::scene::SceneSource::Cabin.load().unwrap();
        let robot = crate::robot::parts::Robot::coman(model.clone()).unwrap();
        let pairs = CollisionPairs::new(&model, robot.base).unwrap();
        let mut sca = SelfCollisionAvoidance::new(
            pairs.clone(),
            SelfCollisionSettings {
                influence_distance: 0.1,
                ..Default::default()
            },
            model.nv(),
        )
        .unwrap();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let mut checked = 0;
        for _ in 0..5 {
            // The initial posture, moved a little and turned, so no pair sits on a symmetry.
            let mut q = robot.initial_qpos();
            for h in &robot.hinges {
                q[h.qpos] += rng.gen_range(-0.1..0.1);
            }
            q[3..7].copy_from_slice(&[0.9, 0.1, -0.2, 0.3]);
            let n = q[3..7].iter().map(|v| v * v).sum::<f64>().sqrt();
            q[3..7].iter_mut().for_each(|v| *v /= n);
            let mut cfg = Configuration::new(model.clone(), &q).unwrap();
            let a = DMatrix::zeros(6, model.nv());
            let mut out = sca.allocate(model.nv());
            sca.compute(
                &mut TickContext {
                    cfg: &mut cfg,
                    centroidal_matrix: &a,
                    observation: &Observation::default(),
                    supervision: &Default::default(),
                    dt: 1e-3,
                },
                &mut out,
            )
            .unwrap();
            let near = sca.near.clone();
            assert!(!near.is_empty());
            let qdot: Vec<f64> = (0..model.nv()).map(|_| rng.gen_range(-1.0..1.0)).collect();
            for (row, d) in near.iter().enumerate() {
                let rate = directional_derivative(&model, &q, &qdot, 1e-6, |qq| {
                    let c = Configuration::new(model.clone(), qq).unwrap();
                    nalgebra::DVector::from_element(
                        1,
                        pairs.distance(c.data(), d.pair).closest.distance,
                    )
                })
                .unwrap()[0];
                let predicted: f64 = -(0..model.nv())
                    .map(|k| out.matrix[(row, k)] * qdot[k])
                    .sum::<f64>();
                assert!(
                    (predicted - rate).abs() <= 1e-6 * rate.abs().max(1e-3),
                    "{}: ḋ = {predicted} from the row, {rate} by finite differences",
                    pairs.name(d.pair)
                );
                checked += 1;
            }
        }
        assert!(checked > 20, "{checked} rows checked");
    }
}
