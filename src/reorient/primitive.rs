//! Loop primitives: closed paths in joint space whose net base rotation (the geometric phase of
//! `A(q) q̇ = 0`) turns a floating robot with zero angular momentum throughout.
//!
//! A primitive is a truncated Fourier series per joint,
//! `q_j(τ) = q₀_j + a Σ_{h=1..H} [c_jh (1 − cos hφ) + s d_jh sin hφ]`, that starts and ends at
//! the posture `q₀`; over a cycle `τ ∈ [0, 1]` the phase `φ(τ)` starts and stops at rest and
//! runs at a constant rate in between (smooth ramps over the first and last fifth), so that the
//! joints spend the cycle near their speed limit, not only its middle. The two-hinge ellipse
//! `q = q₀ + a (1 − cos φ) e₁ + s a sin φ e₂` (and its mirror joints on a humanoid) is the
//! first harmonic on two joints ([`candidates`]); [`crate::reorient::fourier`] optimises the
//! coefficients over several hinges and harmonics. The net rotation per cycle depends only on
//! the path (not on the timing) and changes sign with its direction `s` (the loop run
//! backwards). It is predicted by integrating the base twist `v_b = −A_b⁻¹ A_j q̇_j` along the
//! path on the controller's model, and measured by driving the path into the physics' servos.

use std::sync::Arc;

use nalgebra::{DVector, UnitQuaternion, Vector3};

use crate::mujoco::{Data, Model, MujocoError};
use crate::robot::centroidal::CentroidalMomentum;
use crate::robot::configuration::{Configuration, FrameRef};
use crate::robot::parts::Robot;

/// Steps per cycle of the prediction.
pub const STEPS: usize = 400;

/// One joint's part of a loop: its Fourier coefficients per unit amplitude.
#[derive(Debug, Clone, PartialEq)]
pub struct Term {
    /// The joint's qpos index.
    pub qpos: usize,
    /// `c_jh`, h = 1..H: the coefficients of `1 − cos hφ` (zero at the start and end).
    pub cos: Vec<f64>,
    /// `d_jh`, h = 1..H: the coefficients of `sin hφ` (their sign is the loop's direction).
    pub sin: Vec<f64>,
}

impl Term {
    /// `Σ_h [c_h (1 − cos hφ) + s d_h sin hφ]` and its derivative in φ.
    fn at(&self, phi: f64, s: f64) -> (f64, f64) {
        let (mut v, mut dv) = (0.0, 0.0);
        for (k, (c, d)) in self.cos.iter().zip(&self.sin).enumerate() {
            let h = (k + 1) as f64;
            let (sn, cs) = ((h * phi).sin(), (h * phi).cos());
            v += c * (1.0 - cs) + s * d * sn;
            dv += h * (c * sn + s * d * cs);
        }
        (v, dv)
    }

    /// `max_φ |dq/dφ|` per unit amplitude: exact for one harmonic, sampled finely (and so
    /// within 0.01 % of it) for more.
    fn peak_slope(&self) -> f64 {
        match (self.cos.as_slice(), self.sin.as_slice()) {
            ([c], [d]) => c.hypot(*d),
            _ => (0..PEAK_SAMPLES)
                .map(|k| {
                    let phi = std::f64::consts::TAU * k as f64 / PEAK_SAMPLES as f64;
                    self.at(phi, 1.0).1.abs()
                })
                .fold(0.0, f64::max),
        }
    }
}

/// Phases sampled for the peak slope of a loop of several harmonics.
const PEAK_SAMPLES: usize = 2048;

/// A loop in joint space.
#[derive(Debug, Clone, PartialEq)]
pub struct Primitive {
    /// A name from its joints, e.g. `RShSag+RShLat (mirrored)`.
    pub name: String,
    /// The joints that move, each with its coefficients (all of one number of harmonics).
    pub terms: Vec<Term>,
}

/// The fraction of a cycle over which the phase speeds up from rest (and, at its end, slows
/// down to rest).
const RAMP: f64 = 0.2;

/// The phase rate's peak, max dφ/dτ = 2π / (1 − RAMP).
pub const PEAK_PHASE_RATE: f64 = std::f64::consts::TAU / (1.0 - RAMP);

/// The phase of the loop at `tau ∈ [0, 1]`, and its rate dφ/dτ: a raised-cosine ramp from rest,
/// the rate [`PEAK_PHASE_RATE`] in between, the mirror ramp to rest.
pub fn phase(tau: f64) -> (f64, f64) {
    use std::f64::consts::{PI, TAU};
    // s(τ) with s(0) = 0, s(1) = 1 and s' = v g(τ), g the ramps' shape (∫ g = 1 − RAMP).
    let v = 1.0 / (1.0 - RAMP);
    let rising = |x: f64| {
        (
            v * (0.5 * x - RAMP / TAU * (PI * x / RAMP).sin()),
            v * 0.5 * (1.0 - (PI * x / RAMP).cos()),
        )
    };
    let (s, ds) = if tau < RAMP {
        rising(tau)
    } else if tau > 1.0 - RAMP {
        let (s, ds) = rising(1.0 - tau);
        (1.0 - s, ds)
    } else {
        (v * (0.5 * RAMP + tau - RAMP), v)
    };
    (TAU * s, TAU * ds)
}

impl Primitive {
    /// The two-hinge ellipse `a (1 − cos φ) e₁ + s a sin φ e₂`, each direction given as (qpos
    /// index, coefficient) pairs.
    pub fn ellipse(name: String, first: &[(usize, f64)], second: &[(usize, f64)]) -> Self {
        let term = |&(qpos, c): &(usize, f64), along_first: bool| Term {
            qpos,
            cos: vec![if along_first { c } else { 0.0 }],
            sin: vec![if along_first { 0.0 } else { c }],
        };
        let terms = first
            .iter()
            .map(|t| term(t, true))
            .chain(second.iter().map(|t| term(t, false)))
            .collect();
        Primitive { name, terms }
    }

    /// The joint positions at `tau` of a cycle of amplitude `a` [rad] and direction `s` (±1),
    /// written over `q0` into `q`.
    pub fn posture(&self, q0: &[f64], a: f64, s: f64, tau: f64, q: &mut [f64]) {
        q.copy_from_slice(q0);
        let (phi, _) = phase(tau.clamp(0.0, 1.0));
        for t in &self.terms {
            q[t.qpos] += a * t.at(phi, s).0;
        }
    }

    /// The largest joint speed of a cycle of amplitude `a` lasting `period` [s] [rad/s]:
    /// |dq/dt| ≤ a · max_φ |dq/dφ| · dφ/dτ / T, and dφ/dτ peaks at [`PEAK_PHASE_RATE`].
    pub fn peak_speed(&self, a: f64, period: f64) -> f64 {
        let c = self.terms.iter().map(Term::peak_slope).fold(0.0, f64::max);
        a * c * PEAK_PHASE_RATE / period
    }

    /// The guide's cycle of amplitude `a` [rad]: its peak joint speed at `speed` [rad/s], and
    /// at least a second [s].
    pub fn period(&self, a: f64, speed: f64) -> f64 {
        (self.peak_speed(a, 1.0) / speed).max(1.0)
    }

    /// Whether the loop of amplitude `a` stays `margin` inside every joint's range.
    pub fn fits(&self, robot: &Robot, q0: &[f64], a: f64, margin: f64) -> bool {
        let mut q = q0.to_vec();
        (0..=64).all(|k| {
            self.posture(q0, a, 1.0, k as f64 / 64.0, &mut q);
            robot.hinges.iter().all(|h| {
                let v = q[h.qpos];
                v >= h.range.0 + margin && v <= h.range.1 - margin
            })
        })
    }

    /// The base's net rotation over one cycle (world frame, axis × angle [rad]) predicted on
    /// `model` from the posture `q0` at rest, with `A(q) q̇ = 0`.
    pub fn predict(
        &self,
        model: &Arc<Model>,
        robot: &Robot,
        q0: &[f64],
        a: f64,
        s: f64,
    ) -> Result<Vector3<f64>, MujocoError> {
        self.predict_with(model, robot, q0, a, s, STEPS, |_| {})
    }

    /// [`Primitive::predict`] in `steps` steps, `visit` called on the configuration after each
    /// (the base where the loop has turned it so far, the joints on the path).
    #[allow(clippy::too_many_arguments)]
    pub fn predict_with(
        &self,
        model: &Arc<Model>,
        robot: &Robot,
        q0: &[f64],
        a: f64,
        s: f64,
        steps: usize,
        mut visit: impl FnMut(&Configuration),
    ) -> Result<Vector3<f64>, MujocoError> {
        let mut cfg = Configuration::new(model.clone(), q0)?;
        let mut cmm = CentroidalMomentum::new(robot.base);
        let r0 = cfg.pose(FrameRef::Body(robot.base)).rotation;
        let nv = model.nv();
        let (mut qa, mut qb) = (q0.to_vec(), q0.to_vec());
        let mut qdot = DVector::zeros(nv);
        let dt = 1.0 / steps as f64;
        let b = robot.base_dof;
        for k in 0..steps {
            // Joint velocities by central differences of the path (its own joints, the base
            // coordinates of q0 unchanged), the base twist from CMC.
            let tau = (k as f64 + 0.5) * dt;
            self.posture(q0, a, s, tau - 0.5 * dt, &mut qa);
            self.posture(q0, a, s, tau + 0.5 * dt, &mut qb);
            qdot.fill(0.0);
            for h in &robot.hinges {
                qdot[h.dof] = (qb[h.qpos] - qa[h.qpos]) / dt;
            }
            let map = cmm.compute(&cfg);
            let a_mat = &map.matrix;
            let a_b = a_mat.columns(b, 6).into_owned();
            let h_j = a_mat * &qdot;
            let v_b = a_b.lu().solve(&(-h_j)).ok_or(MujocoError::Value {
                what: "the base block of A(q)".into(),
                value: "singular".into(),
                valid: "an invertible 6 × 6 block (a floating base)",
            })?;
            qdot.rows_mut(b, 6).copy_from(&v_b);
            cfg.integrate(qdot.as_slice(), dt)?;
            // Keep the joints exactly on the path (the integration only moves the base).
            let mut q = cfg.qpos().to_vec();
            self.posture(q0, a, s, tau + 0.5 * dt, &mut qb);
            for h in &robot.hinges {
                q[h.qpos] = qb[h.qpos];
            }
            cfg.set_qpos(&q)?;
            visit(&cfg);
        }
        let r1 = cfg.pose(FrameRef::Body(robot.base)).rotation;
        Ok((r1 * r0.inverse()).scaled_axis())
    }

    /// The base's net rotation over one cycle of `period` [s] in the physics: the path driven
    /// into the servos from the state `start` (at rest in the posture `q0`).
    pub fn measure(
        &self,
        start: &Data,
        robot: &Robot,
        q0: &[f64],
        a: f64,
        s: f64,
        period: f64,
    ) -> Vector3<f64> {
        let mut data = start.clone();
        let r0 = base_rotation(&data, robot);
        let dt = data.model().timestep();
        let steps = (period / dt).round() as usize;
        let mut q = q0.to_vec();
        for k in 0..steps {
            self.posture(q0, a, s, (k + 1) as f64 / steps as f64, &mut q);
            for h in &robot.hinges {
                data.ctrl_mut()[h.actuator] = q[h.qpos];
            }
            data.step();
        }
        // The servos lag: let them settle on q0 for a tenth of a cycle.
        for _ in 0..steps / 10 {
            data.step();
        }
        (base_rotation(&data, robot) * r0.inverse()).scaled_axis()
    }
}

fn base_rotation(data: &Data, robot: &Robot) -> UnitQuaternion<f64> {
    crate::robot::frames::quat_wxyz(&data.qpos()[robot.base_qpos + 3..robot.base_qpos + 7])
}

/// The hinge named like `name` on the other side (`R…`/`L…`, `…_r`/`…_l`, `right`/`left`).
fn mirror(name: &str) -> Option<String> {
    let swaps = [("R", "L"), ("L", "R")];
    for (a, b) in swaps {
        if let Some(rest) = name.strip_prefix(a) {
            if rest.chars().next().is_some_and(|c| c.is_uppercase()) {
                return Some(format!("{b}{rest}"));
            }
        }
    }
    for (a, b) in [
        ("_r", "_l"),
        ("_l", "_r"),
        ("right", "left"),
        ("left", "right"),
    ] {
        if let Some(rest) = name.strip_suffix(a) {
            return Some(format!("{rest}{b}"));
        }
    }
    None
}

/// Whether the hinge `name` turns about an axis that the sagittal plane's mirror reverses (a
/// lateral or yaw joint): its mirror image moves it the other way.
fn lateral(name: &str) -> bool {
    let l = name.to_lowercase();
    l.contains("lat")
        || l.contains("roll")
        || l.contains("yaw")
        || l.contains("plate")
        || l.contains("wrj1")
}

impl Primitive {
    /// Its mirror image in the sagittal plane: each joint's part moved to its mirror joint (a
    /// joint without one, on the midline, keeps it), reversed on the lateral and yaw joints. It
    /// turns the base by the mirror image of the rotation, `(−x, y, −z)` for `(x, y, z)` in the
    /// base's frame (rotations are axial vectors), so run backwards `(x, −y, z)`: a loop and its
    /// mirror run backwards cancel each other's rotation about z and add about x. None when a
    /// mirror joint is missing.
    pub fn mirrored(&self, robot: &Robot) -> Option<Primitive> {
        let mut terms = Vec::new();
        for t in &self.terms {
            let h = robot.hinge_at(t.qpos)?;
            let other = match mirror(&h.name) {
                Some(m) => robot.hinges.iter().find(|k| k.name == m)?,
                None => h,
            };
            let sign = if lateral(&h.name) { -1.0 } else { 1.0 };
            terms.push(Term {
                qpos: other.qpos,
                cos: t.cos.iter().map(|v| sign * v).collect(),
                sin: t.sin.iter().map(|v| sign * v).collect(),
            });
        }
        Some(Primitive {
            name: format!("{} (mirror image)", self.name),
            terms,
        })
    }
}

/// The candidate primitives of `robot`: every pair of hinges, mirrored onto the other side where
/// the names have a mirror (the mirror's lateral and yaw joints in opposite sense, for a motion
/// symmetric about the sagittal plane, with `antisymmetric` the other way).
pub fn candidates(model: &Model, robot: &Robot) -> Vec<Primitive> {
    let names: Vec<&str> = robot.hinges.iter().map(|h| h.name.as_str()).collect();
    let qpos = |n: &str| robot.hinges.iter().find(|h| h.name == n).map(|h| h.qpos);
    let _ = model;
    let mut out = Vec::new();
    for (i, a) in names.iter().enumerate() {
        for b in names.iter().skip(i + 1) {
            let (Some(ia), Some(ib)) = (qpos(a), qpos(b)) else {
                continue;
            };
            out.push(Primitive::ellipse(
                format!("{a}+{b}"),
                &[(ia, 1.0)],
                &[(ib, 1.0)],
            ));
            let (Some(ma), Some(mb)) = (mirror(a), mirror(b)) else {
                continue;
            };
            if a.starts_with('L') || a.ends_with("_l") || ma == *b || mb == *a {
                continue;
            }
            let (Some(ja), Some(jb)) = (qpos(&ma), qpos(&mb)) else {
                continue;
            };
            for (suffix, flip) in [("mirrored", 1.0), ("antisymmetric", -1.0)] {
                let sa = if lateral(a) { -flip } else { flip };
                let sb = if lateral(b) { -flip } else { flip };
                out.push(Primitive::ellipse(
                    format!("{a}+{b} ({suffix})"),
                    &[(ia, 1.0), (ja, sa)],
                    &[(ib, 1.0), (jb, sb)],
                ));
            }
        }
    }
    out
}

/// A primitive scored for turning about `axis`.
#[derive(Debug, Clone)]
pub struct Scored {
    /// The loop.
    pub primitive: Primitive,
    /// Its amplitude [rad] (the largest that fits, capped).
    pub amplitude: f64,
    /// Predicted rotation per cycle at that amplitude (world, axis × angle [rad]).
    pub rotation: Vector3<f64>,
}

impl Scored {
    /// The rotation about `axis` per cycle, less half the rotation off it [rad].
    pub fn score(&self, axis: &Vector3<f64>) -> f64 {
        let along = self.rotation.dot(axis);
        along.abs() - 0.5 * (self.rotation - along * axis).norm()
    }
}

/// Every candidate that fits, at its largest amplitude, with its rotation per cycle predicted
/// on `model`: the search, whatever the turn's axis (see [`ranked`]).
pub fn search(
    model: &Arc<Model>,
    robot: &Robot,
    q0: &[f64],
    max_amplitude: f64,
) -> Result<Vec<Scored>, MujocoError> {
    let mut scored = Vec::new();
    for p in candidates(model, robot) {
        // The largest amplitude in steps of 0.05 rad that stays 0.05 rad inside the ranges.
        let mut a = max_amplitude;
        while a > 0.05 && !p.fits(robot, q0, a, 0.05) {
            a -= 0.05;
        }
        if a <= 0.05 {
            continue;
        }
        let rotation = p.predict(model, robot, q0, a, 1.0)?;
        scored.push(Scored {
            primitive: p,
            amplitude: a,
            rotation,
        });
    }
    Ok(scored)
}

/// The highest rotation rate about `axis` (unit, world frame) [rad/s] that the loops `searched`
/// (the ellipses and the optimised Fourier loops) reach with joints no faster than `max_speed`
/// [rad/s]: a loop's rotation grows with the area it encloses (about `a²`), its shortest cycle
/// with its length at the speed limit throughout (`2π a max_φ|dq/dφ| / max_speed`, no ramps from
/// rest), so the rate grows with `a` and peaks at the largest amplitude that fits; the best of
/// the loops there. No cycle the guide runs (ramped, at a fraction of the limit) is faster.
pub fn bound_rate(searched: &[Scored], axis: &Vector3<f64>, max_speed: f64) -> f64 {
    searched
        .iter()
        .map(|l| {
            let shortest = l.primitive.peak_speed(l.amplitude, 1.0) / PEAK_PHASE_RATE
                * std::f64::consts::TAU
                / max_speed;
            l.rotation.dot(axis).abs() / shortest
        })
        .fold(0.0, f64::max)
}

/// The searched candidates scored for `axis` (unit, world frame), best first.
pub fn ranked(searched: &[Scored], axis: &Vector3<f64>) -> Vec<Scored> {
    let mut scored = searched.to_vec();
    scored.sort_by(|x, y| y.score(axis).total_cmp(&x.score(axis)));
    scored
}

/// The candidates that fit, scored for `axis` (unit, world frame), best first.
pub fn rank(
    model: &Arc<Model>,
    robot: &Robot,
    q0: &[f64],
    axis: &Vector3<f64>,
    max_amplitude: f64,
) -> Result<Vec<Scored>, MujocoError> {
    Ok(ranked(&search(model, robot, q0, max_amplitude)?, axis))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_phase_runs_from_rest_to_rest_once_round_within_its_peak_rate() {
        let (p0, r0) = phase(0.0);
        let (p1, r1) = phase(1.0);
        assert!(p0.abs() < 1e-12 && r0.abs() < 1e-12 && r1.abs() < 1e-12);
        assert!((p1 - std::f64::consts::TAU).abs() < 1e-12);
        let n = 10_000;
        let mut last = 0.0;
        for k in 1..=n {
            let tau = k as f64 / n as f64;
            let (p, r) = phase(tau);
            // Continuous, rising, its rate the derivative, never above the peak.
            assert!(p >= last && p - last < 1e-3, "{tau}");
            let (pm, _) = phase(tau - 1e-7);
            assert!(((p - pm) / 1e-7 - r).abs() < 1e-4, "{tau}: {r}");
            assert!(r <= PEAK_PHASE_RATE + 1e-12);
            last = p;
        }
    }
}
