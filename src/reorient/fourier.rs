//! Fourier loops optimised for rotation rate: the coefficients of a loop primitive over several
//! hinges and harmonics ([`HARMONICS`]), chosen on the controller's model to turn the base about
//! an axis as fast as the joint speed limit allows.
//!
//! The loop moves *channels*: a hinge and, on a humanoid, its mirror image (in the same or the
//! opposite sense, as the ellipses of [`crate::reorient::primitive::candidates`] pair them, so
//! that what one side turns off the axis the other cancels), each channel
//! `x_c(φ) = Σ_h [a_ch (1 − cos hφ) + b_ch sin hφ]`. The channels are the ones of the fastest
//! ellipses about the axis; the optimisation starts from the fastest ellipse (its first
//! harmonic on two channels).
//!
//! The cost, minimised, is `−(r_∥ − w_⊥ |r_⊥|) / T` [rad/s]: the rotation per cycle along the
//! axis less the weighted rotation off it, over the cycle's period `T`, which the peak joint
//! speed sets at the guide's allowed speed (so the rate is the loop's rotation per peak slope).
//! Penalties keep every joint [`RANGE_MARGIN`] inside its range and no more than twice the
//! largest amplitude from the posture, and every pair of the robot's collision geoms
//! [`SCA_MARGIN`] beyond the `SCA` safety distance at every step of the loop: closer, `SCA`'s
//! damper slows the joints and the run follows another loop than the one planned (the
//! ellipses are not held to it, and turn about a third less in a run than predicted). The
//! cycles are integrated in [`INNER_STEPS`] steps while searching; the loop found is then
//! scaled toward the posture until it fits with the full steps, and kept only if its predicted
//! rate beats that of the ellipse the guide chose before (the one that turns most per cycle).
//!
//! The optimiser is argmin's Nelder–Mead simplex: the cost is a numerical integration with
//! penalty kinks (no gradient, and finite differences of it are noisy at the inner step count),
//! the parameters are few (channels × 2 × harmonics), and a fixed simplex and iteration count
//! make the result the same bit for bit on every run.

use std::sync::Arc;

use argmin::core::{CostFunction, Executor, State};
use argmin::solver::neldermead::NelderMead;
use nalgebra::Vector3;

use crate::mujoco::{Model, MujocoError};
use crate::reorient::primitive::{Primitive, Scored, Term, STEPS};
use crate::robot::collision_pairs::CollisionPairs;
use crate::robot::parts::Robot;

/// Harmonics per channel.
pub const HARMONICS: usize = 2;
/// The most channels a loop moves.
pub const CHANNELS: usize = 4;
/// Steps per cycle while searching (the loop found is checked with the full steps).
pub const INNER_STEPS: usize = 100;
/// Nelder–Mead iterations per run (see [`optimise`]).
pub const ITERATIONS: u64 = 300;
/// Nelder–Mead runs, each from the last one's best.
pub const RESTARTS: usize = 3;
/// How far inside its range every joint stays [rad] (the ellipses' margin).
pub const RANGE_MARGIN: f64 = 0.05;
/// How far beyond the `SCA` safety distance every pair stays along the loop [m].
pub const SCA_MARGIN: f64 = 0.005;
/// The weight of the rotation off the axis against the rotation along it.
pub const OFF_AXIS_WEIGHT: f64 = 1.0;
/// Postures per cycle at which the ranges are checked.
const RANGE_SAMPLES: usize = 64;
/// Steps of the inner integration between two self-distance checks.
const DISTANCE_EVERY: usize = 4;
/// The penalty's weight per unit of violation squared (rad² or m² against rad/s).
const PENALTY: f64 = 1e3;
/// The initial simplex's step along each coefficient [rad].
const SIMPLEX_STEP: f64 = 0.08;

/// What bounds a loop.
#[derive(Debug, Clone, Copy)]
pub struct Limits {
    /// The joint speed a cycle peaks at [rad/s] (the guide's allowed fraction of the limit).
    pub speed: f64,
    /// The largest amplitude [rad]: no joint leaves the posture by more than twice it.
    pub max_amplitude: f64,
    /// The `SCA` safety distance [m].
    pub safety_distance: f64,
}

/// A hinge and its mirror moving together: (qpos index, sign) pairs.
#[derive(Debug, Clone, PartialEq)]
struct Channel(Vec<(usize, f64)>);

/// The channels of `loops` (ellipses, best first): each one's first and second direction, the
/// same joints in the same senses (up to one sign) counted once, at most [`CHANNELS`].
fn channels(loops: &[&Primitive]) -> Vec<Channel> {
    let mut out: Vec<Channel> = Vec::new();
    for l in loops {
        for along_cos in [true, false] {
            let mut c: Vec<(usize, f64)> = l
                .terms
                .iter()
                .filter_map(|t| {
                    let v = if along_cos { t.cos[0] } else { t.sin[0] };
                    (v != 0.0).then_some((t.qpos, v))
                })
                .collect();
            c.sort_by_key(|&(i, _)| i);
            let Some(&(_, first)) = c.first() else {
                continue;
            };
            for j in &mut c {
                j.1 *= first.signum();
            }
            let c = Channel(c);
            if out.len() < CHANNELS && !out.contains(&c) {
                out.push(c);
            }
        }
    }
    out
}

/// The loop of coefficients `x` (per channel: `a_c1..a_cH`, `b_c1..b_cH`) on `channels`.
fn loop_of(name: &str, channels: &[Channel], x: &[f64]) -> Primitive {
    let mut terms: Vec<Term> = Vec::new();
    for (c, ch) in channels.iter().enumerate() {
        let k = &x[2 * HARMONICS * c..2 * HARMONICS * (c + 1)];
        for &(qpos, sign) in &ch.0 {
            let i = match terms.iter().position(|t| t.qpos == qpos) {
                Some(i) => i,
                None => {
                    terms.push(Term {
                        qpos,
                        cos: vec![0.0; HARMONICS],
                        sin: vec![0.0; HARMONICS],
                    });
                    terms.len() - 1
                }
            };
            for h in 0..HARMONICS {
                terms[i].cos[h] += sign * k[h];
                terms[i].sin[h] += sign * k[HARMONICS + h];
            }
        }
    }
    Primitive {
        name: name.to_string(),
        terms,
    }
}

/// The largest offset of any joint from `q0` along `l` at amplitude 1, and how far the loop
/// goes past the ranges (less [`RANGE_MARGIN`]) and past twice the largest amplitude, summed
/// over the samples [rad].
fn excursion(l: &Primitive, robot: &Robot, q0: &[f64], max_amplitude: f64) -> (f64, f64) {
    let mut q = q0.to_vec();
    let (mut widest, mut excess) = (0.0f64, 0.0);
    for k in 0..=RANGE_SAMPLES {
        l.posture(q0, 1.0, 1.0, k as f64 / RANGE_SAMPLES as f64, &mut q);
        for h in &robot.hinges {
            let v = q[h.qpos];
            let off = (v - q0[h.qpos]).abs();
            widest = widest.max(off);
            excess += (v - (h.range.1 - RANGE_MARGIN)).max(0.0)
                + ((h.range.0 + RANGE_MARGIN) - v).max(0.0)
                + (off - 2.0 * max_amplitude).max(0.0);
        }
    }
    (widest, excess)
}

/// One loop's rotation per cycle (world, at amplitude 1) and the nearest self-distance along it.
fn rotation_and_distance(
    l: &Primitive,
    model: &Arc<Model>,
    robot: &Robot,
    pairs: &CollisionPairs,
    q0: &[f64],
    steps: usize,
) -> Result<(Vector3<f64>, f64), MujocoError> {
    let mut nearest = f64::INFINITY;
    let mut k = 0;
    let r = l.predict_with(model, robot, q0, 1.0, 1.0, steps, |cfg| {
        k += 1;
        if k % DISTANCE_EVERY == 0 {
            if let Some(d) = pairs.nearest_distance(cfg.data()) {
                nearest = nearest.min(d);
            }
        }
    })?;
    Ok((r, nearest))
}

/// The optimisation problem for argmin.
struct Problem<'a> {
    model: &'a Arc<Model>,
    robot: &'a Robot,
    pairs: &'a CollisionPairs,
    q0: &'a [f64],
    channels: &'a [Channel],
    axis: Vector3<f64>,
    limits: Limits,
    /// The self-distance no step of the loop may come below [m].
    floor: f64,
    /// The cost's evaluations so far.
    evaluations: std::cell::Cell<u64>,
}

impl Problem<'_> {
    /// The rate about the axis less the weighted rate off it [rad/s], less the penalties.
    fn value(&self, x: &[f64], steps: usize) -> Result<f64, MujocoError> {
        let l = loop_of("", self.channels, x);
        let (_, excess) = excursion(&l, self.robot, self.q0, self.limits.max_amplitude);
        let (r, nearest) =
            rotation_and_distance(&l, self.model, self.robot, self.pairs, self.q0, steps)?;
        let short = (self.floor - nearest).max(0.0);
        let along = r.dot(&self.axis);
        let off = (r - along * self.axis).norm();
        Ok(
            (along - OFF_AXIS_WEIGHT * off) / l.period(1.0, self.limits.speed)
                - PENALTY * (excess * excess + short * short),
        )
    }
}

impl CostFunction for Problem<'_> {
    type Param = Vec<f64>;
    type Output = f64;

    fn cost(&self, x: &Self::Param) -> Result<f64, argmin::core::Error> {
        self.evaluations.set(self.evaluations.get() + 1);
        Ok(-self.value(x, INNER_STEPS)?)
    }
}

/// A loop found by [`optimise`].
#[derive(Debug, Clone)]
pub struct Optimised {
    /// The loop, scored at its amplitude (the largest joint offset from the posture, halved).
    pub scored: Scored,
    /// Today's ellipse about the axis (the one that turns most per cycle), kept where the
    /// optimised loop is not faster.
    pub ellipse: Scored,
    /// Its cost's evaluations.
    pub evaluations: u64,
    /// The best cost's rate, with the inner steps and before the loop is fitted [rad/s].
    pub inner_rate: f64,
}

fn failed(e: impl std::fmt::Display) -> MujocoError {
    MujocoError::Value {
        what: "the loop optimisation".into(),
        value: e.to_string(),
        valid: "a Nelder–Mead run over finite loop coefficients",
    }
}

/// The loop that turns the base fastest about `axis` (unit, world frame, at the posture `q0`)
/// on `model`, started from the fastest of the ellipses `ranked` about it
/// ([`crate::reorient::primitive::ranked`]), on the channels of the fastest few, in
/// [`RESTARTS`] Nelder–Mead runs of `iterations`; the ellipse that turns most per cycle
/// (`ranked`'s first) where nothing faster fits.
pub fn optimise(
    model: &Arc<Model>,
    robot: &Robot,
    q0: &[f64],
    ranked: &[Scored],
    axis: &Vector3<f64>,
    limits: Limits,
    iterations: u64,
) -> Result<Optimised, MujocoError> {
    // Started from the ellipse of the highest rate (not rotation per cycle), on the channels
    // of the fastest few.
    let mut by_rate = ranked.to_vec();
    by_rate.sort_by(|x, y| rate(y, axis, limits.speed).total_cmp(&rate(x, axis, limits.speed)));
    let start = by_rate
        .first()
        .cloned()
        .ok_or_else(|| failed("no ellipse fits"))?;
    // Today's choice: the ellipse that turns most per cycle about the axis.
    let ellipse = ranked[0].clone();
    let pairs = CollisionPairs::new(model, robot.base)?;
    let loops: Vec<&Primitive> = by_rate
        .iter()
        .take(CHANNELS)
        .map(|s| &s.primitive)
        .collect();
    let chans = channels(&loops);
    // The ellipse, first harmonic: its first direction on channel 0's cosine, its second on
    // channel 1's sine (the channels keep its joints' senses up to one sign each).
    let mut x0 = vec![0.0; 2 * HARMONICS * chans.len()];
    for (c, along_cos) in [(0, true), (1, false)] {
        let t = start.primitive.terms.iter().find(|t| {
            (if along_cos { t.cos[0] } else { t.sin[0] }) != 0.0
                && chans[c].0.iter().any(|&(i, _)| i == t.qpos)
        });
        let (Some(t), Some(&(_, sign))) = (
            t,
            t.and_then(|t| chans[c].0.iter().find(|&&(i, _)| i == t.qpos)),
        ) else {
            return Err(failed(
                "the best ellipse's joints are not on the first channels",
            ));
        };
        let v = if along_cos { t.cos[0] } else { t.sin[0] };
        let slot = 2 * HARMONICS * c + if along_cos { 0 } else { HARMONICS };
        x0[slot] = start.amplitude * v * sign;
    }
    // Turned to rotate along the axis: the sines' sign is the loop's direction.
    if start.rotation.dot(axis) < 0.0 {
        for c in 0..chans.len() {
            for h in 0..HARMONICS {
                x0[2 * HARMONICS * c + HARMONICS + h] *= -1.0;
            }
        }
    }
    // Never closer than the SCA safety distance and its margin (the ellipses are not held to
    // it: in a run, SCA's damper bends them off their path and they turn less than predicted).
    let floor = limits.safety_distance + SCA_MARGIN;
    let problem = || Problem {
        model,
        robot,
        pairs: &pairs,
        q0,
        channels: &chans,
        axis: *axis,
        limits,
        floor,
        evaluations: std::cell::Cell::new(0),
    };
    // Restarted from the best vertex with a fresh simplex: a simplex that has shrunk onto a
    // ridge of the cost stops improving long before its iterations are spent.
    let (mut x, mut inner_rate, mut evaluations) = (x0, f64::NEG_INFINITY, 0);
    for _ in 0..RESTARTS {
        let mut simplex = vec![x.clone()];
        for i in 0..x.len() {
            let mut v = x.clone();
            v[i] += SIMPLEX_STEP;
            simplex.push(v);
        }
        let solver = NelderMead::new(simplex)
            .with_sd_tolerance(1e-12)
            .map_err(failed)?;
        let result = Executor::new(problem(), solver)
            .configure(|s| s.max_iters(iterations))
            .run()
            .map_err(failed)?;
        evaluations += result
            .problem
            .problem
            .as_ref()
            .map_or(0, |p| p.evaluations.get());
        inner_rate = -result.state().get_best_cost();
        if let Some(best) = result.state().get_best_param() {
            x = best.clone();
        }
    }
    let found = fitted(&problem(), &x)?;
    let scored = match found {
        Some(s) if rate(&s, axis, limits.speed) > rate(&ellipse, axis, limits.speed) => s,
        _ => ellipse.clone(),
    };
    Ok(Optimised {
        scored,
        ellipse,
        evaluations,
        inner_rate,
    })
}

/// A loop's rate about `axis` less its weighted rate off it, its cycle peaking at `speed`
/// [rad/s].
pub fn rate(s: &Scored, axis: &Vector3<f64>, speed: f64) -> f64 {
    let along = s.rotation.dot(axis);
    let period = s.primitive.period(s.amplitude, speed);
    (along.abs() - OFF_AXIS_WEIGHT * (s.rotation - along * axis).norm()) / period
}

/// `l` at amplitude `a` as a loop of amplitude 1.
fn normalised(l: &Primitive, a: f64) -> Primitive {
    let mut l = l.clone();
    for t in &mut l.terms {
        t.cos.iter_mut().chain(&mut t.sin).for_each(|v| *v *= a);
    }
    l
}

/// The loop of `x` scaled toward the posture until it fits the ranges and the self-distance
/// with the full steps (in steps of 5 %), its direction turned to rotate along the axis, as a
/// scored loop of amplitude half its largest joint offset; None if no scale fits.
fn fitted(p: &Problem, x: &[f64]) -> Result<Option<Scored>, MujocoError> {
    for k in 0..20 {
        let f = 1.0 - 0.05 * k as f64;
        let xs: Vec<f64> = x.iter().map(|v| v * f).collect();
        let l = loop_of("", p.channels, &xs);
        let (widest, excess) = excursion(&l, p.robot, p.q0, p.limits.max_amplitude);
        if excess > 0.0 || widest < 1e-3 {
            continue;
        }
        let (r, nearest) = rotation_and_distance(&l, p.model, p.robot, p.pairs, p.q0, STEPS)?;
        if nearest < p.floor {
            continue;
        }
        let amplitude = 0.5 * widest;
        let mut l = normalised(&l, 1.0 / amplitude);
        l.name = name_of(p.robot, &l);
        return Ok(Some(Scored {
            primitive: l,
            amplitude,
            rotation: r,
        }));
    }
    Ok(None)
}

/// A name from the joints a loop moves, e.g. `Fourier H2: RHipSag, LHipSag, RKneeSag`.
fn name_of(robot: &Robot, l: &Primitive) -> String {
    let joints: Vec<&str> = l
        .terms
        .iter()
        .filter(|t| t.cos.iter().chain(&t.sin).any(|v| *v != 0.0))
        .filter_map(|t| robot.hinge_at(t.qpos))
        .map(|h| h.name.as_str())
        .collect();
    format!("Fourier H{HARMONICS}: {}", joints.join(", "))
}

/// [`optimise`] for each of `axes` (unit, world frame) with [`ITERATIONS`], on two threads (the
/// axes are independent; each thread has its own configurations and distance pairs).
pub fn optimise_axes(
    model: &Arc<Model>,
    robot: &Robot,
    q0: &[f64],
    searched: &[Scored],
    axes: &[Vector3<f64>],
    limits: Limits,
) -> Result<Vec<Optimised>, MujocoError> {
    let one = |axis: &Vector3<f64>| {
        let ranked = crate::reorient::primitive::ranked(searched, axis);
        optimise(model, robot, q0, &ranked, axis, limits, ITERATIONS)
    };
    let half = axes.len().div_ceil(2);
    let (first, second) = axes.split_at(half);
    let (a, b) = std::thread::scope(|scope| {
        let other = scope.spawn(|| second.iter().map(one).collect::<Vec<_>>());
        let mine: Vec<_> = first.iter().map(one).collect();
        (mine, other.join())
    });
    let b = b.map_err(|_| failed("a thread of the optimisation panicked"))?;
    a.into_iter().chain(b).collect()
}
