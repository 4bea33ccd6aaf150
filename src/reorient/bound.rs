//! The curvature bound: how fast any loop over a set of hinges can turn the base, from the joint
//! speed limit and the area a loop can enclose.
//!
//! To first order in its size, a closed loop γ in joint space turns the base about a unit axis
//! `u` (base frame) by `∬_S Ω_u`, S any surface that γ bounds (Stokes) and `Ω_u(q)` the
//! curvature of `A(q) q̇ = 0` projected on u: the rotation per unit area of a vanishing loop in
//! each plane of two hinges, found here by integrating such loops (their holonomy includes the
//! non-commuting part of the connection). Take S the cone from the centre c of a box B that
//! holds the loops: its area is at most ½ ∮ |γ − c| |dγ| ≤ ½ R L, R the box's half-diagonal
//! and L the loop's length, and `|∬_S Ω_u| ≤ κ · area(S)` with κ the largest comass of `Ω_u`
//! (the top singular value of the k × k antisymmetric matrix) over B. A loop of period T with
//! every joint at most `v` fast has `L ≤ √k v T`, so every loop turns at most
//!
//! `ω_max = ½ κ R √k v`
//!
//! whatever its shape, harmonics or timing. Only a circle of radius R run at √k v in the plane of
//! largest curvature would reach it, which neither the box nor the per-joint limit allows: it is a
//! ceiling, not a rate to aim for. κ is the largest over [`SAMPLES`] postures drawn in B (and B's
//! centre), not a maximum proven over the continuum.

use std::sync::Arc;

use nalgebra::{DMatrix, Vector3};
use rand::{Rng, SeedableRng};

use crate::mujoco::{Model, MujocoError};
use crate::reorient::primitive::Primitive;
use crate::robot::configuration::{Configuration, FrameRef};
use crate::robot::parts::{Hinge, Robot};

/// Postures at which the curvature is sampled (besides the box's centre).
pub const SAMPLES: usize = 16;

/// Radius of the vanishing loops that measure the curvature [rad].
const PROBE_RADIUS: f64 = 0.01;

/// Steps of each of them (their rotation is within 1 % of the limit's).
const PROBE_STEPS: usize = 48;

/// The bound on the loops over a set of hinges within a box.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct CurvatureBound {
    /// κ: the largest curvature about the axis found [rad of base rotation per rad² of loop].
    pub curvature: f64,
    /// The pair of hinges whose plane has it (at the posture that has it), by name.
    pub plane: (String, String),
    /// R: the box's half-diagonal [rad].
    pub radius: f64,
    /// √k v: the fastest a loop moves through joint space [rad/s].
    pub speed: f64,
    /// ω_max = ½ κ R √k v [rad/s].
    pub rate: f64,
    /// Postures the curvature was sampled at.
    pub postures: usize,
}

/// The curvature about `axis` (unit, base frame) in every plane of two of `hinges` at the
/// posture `q`, as the k × k antisymmetric matrix `Ω_u(q)`.
pub fn curvature(
    model: &Arc<Model>,
    robot: &Robot,
    q: &[f64],
    hinges: &[&Hinge],
    axis: &Vector3<f64>,
) -> Result<DMatrix<f64>, MujocoError> {
    let k = hinges.len();
    let base = Configuration::new(model.clone(), q)?
        .pose(FrameRef::Body(robot.base))
        .rotation;
    let area = std::f64::consts::PI * PROBE_RADIUS * PROBE_RADIUS;
    let mut omega = DMatrix::zeros(k, k);
    for a in 0..k {
        for b in a + 1..k {
            let (ha, hb) = (hinges[a], hinges[b]);
            // A circle through q centred PROBE_RADIUS along the first hinge: move its centre
            // to q, so that the curvature is q's.
            let mut centre = q.to_vec();
            centre[ha.qpos] -= PROBE_RADIUS;
            let probe = Primitive::ellipse(String::new(), &[(ha.qpos, 1.0)], &[(hb.qpos, 1.0)]);
            let world = probe.predict_with(
                model,
                robot,
                &centre,
                PROBE_RADIUS,
                1.0,
                PROBE_STEPS,
                |_| {},
            )?;
            let f = (base.inverse() * world).dot(axis) / area;
            omega[(a, b)] = f;
            omega[(b, a)] = -f;
        }
    }
    Ok(omega)
}

/// The bound for loops over `hinges` (at least two) within the box
/// `lo ≤ q ≤ hi` of their positions, about `axis` (unit, base frame), every joint at most
/// `max_speed` [rad/s]; the other coordinates as in `q0`.
#[allow(clippy::too_many_arguments)]
pub fn curvature_bound(
    model: &Arc<Model>,
    robot: &Robot,
    q0: &[f64],
    hinges: &[&Hinge],
    lo: &[f64],
    hi: &[f64],
    axis: &Vector3<f64>,
    max_speed: f64,
) -> Result<CurvatureBound, MujocoError> {
    let k = hinges.len();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(0x6b61707061);
    let mut q = q0.to_vec();
    let (mut kappa, mut plane) = (0.0, (String::new(), String::new()));
    for sample in 0..=SAMPLES {
        for (i, &h) in hinges.iter().enumerate() {
            // The centre first, then uniform draws.
            let t = if sample == 0 { 0.5 } else { rng.gen::<f64>() };
            q[h.qpos] = lo[i] + t * (hi[i] - lo[i]);
        }
        let omega = curvature(model, robot, &q, hinges, axis)?;
        let top = omega.singular_values().iter().copied().fold(0.0, f64::max);
        if top > kappa {
            kappa = top;
            // The plane named is the entry of largest magnitude (the comass may mix planes).
            let (a, b) = largest_entry(&omega);
            plane = (hinges[a].name.clone(), hinges[b].name.clone());
        }
    }
    let radius = 0.5
        * lo.iter()
            .zip(hi)
            .map(|(l, h)| (h - l) * (h - l))
            .sum::<f64>()
            .sqrt();
    let speed = (k as f64).sqrt() * max_speed;
    Ok(CurvatureBound {
        curvature: kappa,
        plane,
        radius,
        speed,
        rate: 0.5 * kappa * radius * speed,
        postures: SAMPLES + 1,
    })
}

/// The (row, column) of the largest entry above the diagonal.
fn largest_entry(m: &DMatrix<f64>) -> (usize, usize) {
    let mut best = (0, 1, 0.0);
    for a in 0..m.nrows() {
        for b in a + 1..m.ncols() {
            if m[(a, b)].abs() > best.2 {
                best = (a, b, m[(a, b)].abs());
            }
        }
    }
    (best.0, best.1)
}
