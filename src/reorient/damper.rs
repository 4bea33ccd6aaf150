//! The `SCA` damper along a loop: whether a cycle, at its duration, ever closes a pair of links
//! faster than the self-collision constraint allows at that distance.
//!
//! `SCA` holds every pair nearer than its influence distance `d_i` to `ḋ ≥ −ξ (d − d_s)`. A loop
//! that asks for more is bent by the QP in a run (the pair is held, the joints follow another
//! path) and turns the base otherwise than predicted: the two-hinge pitch ellipse turns 2.9° a
//! cycle against 4.2° predicted, its thigh held at 20.4 mm from the waist. A loop that respects
//! the damper everywhere along its path (and stays beyond `d_s`) is never touched by `SCA`, so
//! its predicted rotation is the one the run gets.

use std::sync::Arc;

use crate::mujoco::{Model, MujocoError};
use crate::reorient::primitive::Primitive;
use crate::robot::collision_pairs::{CollisionPairs, PairDistance};
use crate::robot::parts::Robot;

/// The damper's distances and gain (the scenario's `sca_*`).
#[derive(Debug, Clone, Copy)]
pub struct Damper {
    /// `d_s` [m].
    pub safety_distance: f64,
    /// `d_i` [m].
    pub influence_distance: f64,
    /// `ξ` [1/s].
    pub gain: f64,
}

/// How a cycle meets the damper.
#[derive(Debug, Clone, PartialEq)]
pub struct Clearance {
    /// The nearest any pair comes along the cycle [m].
    pub nearest: f64,
    /// The most any pair closes faster than the damper allows at its distance [m/s] (0: never).
    pub excess_closing: f64,
    /// That pair (or the nearest, when none closes too fast).
    pub pair: Option<String>,
}

impl Clearance {
    /// Whether `SCA` leaves the cycle alone: never nearer than `d_s` plus `margin` [m], never
    /// closing faster than allowed (up to 1 mm/s, the finite differences' noise).
    pub fn respected(&self, damper: &Damper, margin: f64) -> bool {
        self.nearest >= damper.safety_distance + margin && self.excess_closing <= 1e-3
    }
}

/// Steps per cycle of the check.
pub const CHECK_STEPS: usize = 100;

/// How the cycle of `l` from the posture `q0` at amplitude `a`, direction `s`, lasting `period`
/// [s], meets `damper` on `model` (its base turned as the loop turns it, which moves no pair).
#[allow(clippy::too_many_arguments)]
pub fn clearance(
    l: &Primitive,
    model: &Arc<Model>,
    robot: &Robot,
    pairs: &CollisionPairs,
    q0: &[f64],
    a: f64,
    s: f64,
    period: f64,
    damper: &Damper,
) -> Result<Clearance, MujocoError> {
    let dt = period / CHECK_STEPS as f64;
    // Pairs a little beyond d_i are tracked too, so that one entering it has a last distance.
    let watch = damper.influence_distance + 0.02;
    let mut last: Vec<Option<f64>> = vec![None; pairs.len()];
    let mut now: Vec<Option<f64>> = vec![None; pairs.len()];
    let mut near: Vec<PairDistance> = Vec::new();
    let mut out = Clearance {
        nearest: f64::INFINITY,
        excess_closing: 0.0,
        pair: None,
    };
    let mut nearest_pair = None;
    l.predict_with(model, robot, q0, a, s, CHECK_STEPS, |cfg| {
        pairs.within(cfg.data(), watch, &mut near);
        now.iter_mut().for_each(|v| *v = None);
        for p in &near {
            let d = p.closest.distance;
            now[p.pair] = Some(d);
            if d < out.nearest {
                out.nearest = d;
                nearest_pair = Some(p.pair);
            }
            if let (Some(d0), true) = (last[p.pair], d < damper.influence_distance) {
                let excess = -damper.gain * (d - damper.safety_distance) - (d - d0) / dt;
                if excess > out.excess_closing {
                    out.excess_closing = excess;
                    out.pair = Some(pairs.name(p.pair).to_string());
                }
            }
        }
        std::mem::swap(&mut last, &mut now);
    })?;
    if out.pair.is_none() {
        out.pair = nearest_pair.map(|k| pairs.name(k).to_string());
    }
    Ok(out)
}
