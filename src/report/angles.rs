//! Angles as plotted against time: continuous (unwrapped) roll, pitch and yaw, and the rotation
//! from the start as a continuous axis–angle (rotation vector), so that a turn through ±180°
//! reads as one curve, not as jumps between +180 and −180.

use nalgebra::{UnitQuaternion, Vector3};
use std::f64::consts::{PI, TAU};

/// `a` moved by whole turns (2π) to the nearest value to `reference` [rad].
fn nearest_turn(a: f64, reference: f64) -> f64 {
    a - TAU * ((a - reference) / TAU).round()
}

/// The series `a` [rad] without its 2π jumps: each value moved by whole turns to the nearest
/// value to the one before. Non-finite values stay as they are and do not break the chain.
pub fn unwrap(a: &[f64]) -> Vec<f64> {
    let mut previous: Option<f64> = None;
    a.iter()
        .map(|&v| {
            if !v.is_finite() {
                return v;
            }
            let u = previous.map_or(v, |p| nearest_turn(v, p));
            previous = Some(u);
            u
        })
        .collect()
}

/// Roll, pitch, yaw (fixed axes x, y, z: `R = R_z(yaw) R_y(pitch) R_x(roll)`) of each attitude,
/// continuous in time [rad].
///
/// Each attitude has two such triples, `(r, p, y)` and `(r + π, π − p, y + π)`; of the two (each
/// moved by whole turns) the one nearer the previous sample is kept, so the angles stay
/// continuous through ±180° in roll or yaw and through ±90° in pitch.
pub fn continuous_euler(attitudes: &[UnitQuaternion<f64>]) -> [Vec<f64>; 3] {
    let mut out: [Vec<f64>; 3] = Default::default();
    let mut previous: Option<[f64; 3]> = None;
    for q in attitudes {
        let (r, p, y) = q.euler_angles();
        let chosen = match previous {
            None => [r, p, y],
            Some(prev) => {
                let candidates = [[r, p, y], [r + PI, PI - p, y + PI]];
                let moved = candidates.map(|c| {
                    [
                        nearest_turn(c[0], prev[0]),
                        nearest_turn(c[1], prev[1]),
                        nearest_turn(c[2], prev[2]),
                    ]
                });
                let distance = |c: &[f64; 3]| (0..3).map(|k| (c[k] - prev[k]).powi(2)).sum::<f64>();
                if distance(&moved[1]) < distance(&moved[0]) {
                    moved[1]
                } else {
                    moved[0]
                }
            }
        };
        for k in 0..3 {
            out[k].push(chosen[k]);
        }
        previous = Some(chosen);
    }
    out
}

/// The rotation from the first attitude to each, `R_i R_0ᵀ` (world axes), as a rotation vector
/// `θ n` [rad], continuous in time: near θ = π the axis would flip, so the vector is continued
/// as `(θ − 2π) n` when that is nearer the previous one (|θ| may then exceed π).
pub fn rotation_from_start(attitudes: &[UnitQuaternion<f64>]) -> Vec<Vector3<f64>> {
    let Some(start) = attitudes.first() else {
        return Vec::new();
    };
    let mut previous: Option<Vector3<f64>> = None;
    attitudes
        .iter()
        .map(|q| {
            let v = (q * start.inverse()).scaled_axis();
            let chosen = match previous {
                None => v,
                Some(prev) => {
                    let angle = v.norm();
                    // The same rotation, about the same axis, by θ − 2πk, for the nearest k.
                    let best = if angle > 0.0 {
                        let axis = v / angle;
                        let along = prev.dot(&axis);
                        let k = ((angle - along) / TAU).round();
                        axis * (angle - TAU * k)
                    } else {
                        v
                    };
                    if (best - prev).norm() < (v - prev).norm() {
                        best
                    } else {
                        v
                    }
                }
            };
            previous = Some(chosen);
            chosen
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn yaw_turn(deg: &[f64]) -> Vec<UnitQuaternion<f64>> {
        deg.iter()
            .map(|d| UnitQuaternion::from_euler_angles(0.01, -0.02, d.to_radians()))
            .collect()
    }

    #[test]
    fn a_yaw_through_180_degrees_stays_continuous() {
        let deg: Vec<f64> = (0..=40).map(|i| f64::from(i) * 5.0).collect();
        let [roll, pitch, yaw] = continuous_euler(&yaw_turn(&deg));
        for (y, d) in yaw.iter().zip(&deg) {
            assert!(
                (y.to_degrees() - d).abs() < 1e-9,
                "{} vs {d}",
                y.to_degrees()
            );
        }
        assert!(roll.iter().all(|r| (r - 0.01).abs() < 1e-9));
        assert!(pitch.iter().all(|p| (p + 0.02).abs() < 1e-9));
    }

    #[test]
    fn a_pitch_over_90_degrees_keeps_roll_and_yaw_still() {
        let q: Vec<_> = (0..=30)
            .map(|i| UnitQuaternion::from_euler_angles(0.0, f64::from(i) * 0.1, 0.3))
            .collect();
        let [roll, pitch, yaw] = continuous_euler(&q);
        for (i, p) in pitch.iter().enumerate() {
            assert!((p - f64::from(i as u32) * 0.1).abs() < 1e-9, "pitch {p}");
        }
        assert!(roll.iter().all(|r| r.abs() < 1e-9), "{roll:?}");
        assert!(yaw.iter().all(|y| (y - 0.3).abs() < 1e-9), "{yaw:?}");
    }

    #[test]
    fn unwrap_removes_whole_turns_and_keeps_gaps() {
        let a = [3.0, -3.0, f64::NAN, 3.1, -3.1];
        let u = unwrap(&a);
        assert!((u[1] - (TAU - 3.0)).abs() < 1e-12);
        assert!(u[2].is_nan());
        assert!((u[3] - 3.1).abs() < 1e-12);
        assert!((u[4] - (TAU - 3.1)).abs() < 1e-12);
    }

    #[test]
    fn the_rotation_from_the_start_grows_through_180_degrees() {
        let deg: Vec<f64> = (0..=40).map(|i| 30.0 + f64::from(i) * 5.0).collect();
        let v = rotation_from_start(&yaw_turn(&deg));
        for (r, d) in v.iter().zip(&deg) {
            assert!(
                (r.z.to_degrees() - (d - 30.0)).abs() < 1e-6,
                "{} vs {}",
                r.z.to_degrees(),
                d - 30.0
            );
            assert!(r.x.abs() < 1e-6 && r.y.abs() < 1e-6);
        }
    }
}
