//! Sequences of three loop turns: loop `a`, loop `b`, then `a` again, by Davenport's angles
//! about their axes ([`davenport`]), which compose any rotation from two loops whose axes are
//! not square. What one loop turns off the turn's axis, the other's turn between two of its own
//! takes off: loops do not commute, and the order is part of the plan.

use nalgebra::{Unit, UnitQuaternion, Vector3};

use crate::reorient::stages::davenport;

/// A turn counts as done within this [deg] (the next is planned from the measured attitude,
/// so what is left is taken on the way).
pub const WAYPOINT_DEG: f64 = 2.0;

/// A [`Sequence`] whose turns add up to more than the error, twice its middle turn and this
/// [rad] is a detour, not planned.
const DETOUR_RAD: f64 = 0.02;

/// A loop a sequence may play.
#[derive(Debug, Clone, Copy)]
pub struct LoopTurn {
    /// Its index (the guide's).
    pub index: usize,
    /// Its rotation at full amplitude, direction +1 (base frame, axis × angle [rad]).
    pub rotation: Vector3<f64>,
    /// Its rate at full amplitude [rad/s].
    pub rate: f64,
}

/// Three turns from the measured attitude: loop `a`, loop `b`, then `a` again, by `angles`
/// [rad] about their axes (for COMAN's roll at the loop posture: a pitch of 37°, the torso
/// loop's 90°, the pitch back by 39°).
#[derive(Debug, Clone, Copy)]
pub struct Sequence {
    /// The first and last turns' loop (an index of [`LoopTurn`]).
    pub a: usize,
    /// The middle turn's loop.
    pub b: usize,
    /// The turns [rad].
    pub angles: [f64; 3],
    /// The turn under way: 0 the first, 1 the middle.
    pub stage: usize,
}

/// Both solutions of [`davenport`] for `e` (base frame) about `a`'s and `b`'s axes.
fn angles(e: &UnitQuaternion<f64>, a: &LoopTurn, b: &LoopTurn) -> Vec<[f64; 3]> {
    let axis = |l: &LoopTurn| Unit::try_new(l.rotation, 1e-9);
    match (axis(a), axis(b)) {
        (Some(ua), Some(ub)) => davenport(e, &ua, &ub).map_or(Vec::new(), Vec::from),
        _ => Vec::new(),
    }
}

/// The quickest sequence for the rotation `e` (base frame) over `loops` at their rates; None
/// when its middle turn is below [`WAYPOINT_DEG`] (one loop's turn, and what the others take
/// off on the way, finish it), or its turns about `a` make a detour (near a middle turn of 0
/// the angles are singular: a small error square to both axes takes two opposite quarter
/// turns).
pub fn best(e: &UnitQuaternion<f64>, loops: &[LoopTurn]) -> Option<Sequence> {
    let mut best: Option<(f64, Sequence)> = None;
    for a in loops {
        for b in loops.iter().filter(|b| b.index != a.index) {
            for angles in angles(e, a, b) {
                let turned: f64 = angles.iter().map(|t| t.abs()).sum();
                if turned > e.angle() + 2.0 * angles[1].abs() + DETOUR_RAD {
                    continue;
                }
                let cost = (angles[0].abs() + angles[2].abs()) / a.rate + angles[1].abs() / b.rate;
                if best.is_none_or(|(c, _)| cost < c) {
                    let stage = usize::from(done(angles[0]));
                    let (a, b) = (a.index, b.index);
                    best = Some((
                        cost,
                        Sequence {
                            a,
                            b,
                            angles,
                            stage,
                        },
                    ));
                }
            }
        }
    }
    best.map(|(_, s)| s).filter(|s| !done(s.angles[1]))
}

/// The sequence `p` re-planned for the rotation `e` (base frame) now left: the same loops, the
/// solution nearest its angles; its first turn done (within [`WAYPOINT_DEG`]), on to its
/// middle one; that one done, None (the last turn is one loop's). None too when `p`'s loops
/// are not among `loops`.
pub fn followed(p: &Sequence, e: &UnitQuaternion<f64>, loops: &[LoopTurn]) -> Option<Sequence> {
    let find = |i: usize| loops.iter().find(|l| l.index == i);
    let (a, b) = (find(p.a)?, find(p.b)?);
    let gap = |x: &[f64; 3]| -> f64 { x.iter().zip(&p.angles).map(|(u, v)| (u - v).abs()).sum() };
    let angles = angles(e, a, b)
        .into_iter()
        .min_by(|x, y| gap(x).total_cmp(&gap(y)))?;
    let stage = if p.stage == 0 && done(angles[0]) {
        1
    } else {
        p.stage
    };
    (!(stage == 1 && done(angles[1]))).then_some(Sequence {
        angles,
        stage,
        ..*p
    })
}

/// Whether a turn of `t` [rad] is done.
fn done(t: f64) -> bool {
    t.abs().to_degrees() < WAYPOINT_DEG
}

#[cfg(test)]
mod tests {
    use super::*;

    fn about(index: usize, axis: Vector3<f64>, deg: f64, rate: f64) -> LoopTurn {
        LoopTurn {
            index,
            rotation: axis.normalize() * deg.to_radians(),
            rate,
        }
    }

    #[test]
    fn a_half_turn_about_a_leaning_loops_axis_is_planned_with_a_pitch_between_and_followed_to_its_end(
    ) {
        // A yaw loop leaning 10.6° toward x, a pitch loop: the half turn about z.
        let lean = 10.6f64.to_radians();
        let loops = [
            about(0, Vector3::new(lean.sin(), 0.0, lean.cos()), 18.0, 0.06),
            about(1, Vector3::y(), 7.0, 0.025),
        ];
        let e = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), std::f64::consts::PI);
        let p = best(&e, &loops).expect("a sequence");
        assert_eq!((p.a, p.b), (0, 1));
        let rot = |l: &LoopTurn, t: f64| {
            UnitQuaternion::from_axis_angle(&Unit::new_normalize(l.rotation), t)
        };
        let back =
            rot(&loops[0], p.angles[0]) * rot(&loops[1], p.angles[1]) * rot(&loops[0], p.angles[2]);
        assert!(back.angle_to(&e) < 1e-9);
        assert!(
            (p.angles[1].abs() - 2.0 * lean).abs() < 1e-6,
            "{:?}",
            p.angles
        );
        // Its first turn played: on to the middle one, the same solution.
        let left = rot(&loops[0], p.angles[0]).inverse() * e;
        let q = followed(&p, &left, &loops).expect("under way");
        assert_eq!(q.stage, 1);
        assert!((q.angles[1] - p.angles[1]).abs() < 1e-9 && q.angles[0].abs() < 1e-9);
        // The middle one played too: the last is one loop's, no sequence.
        let left = rot(&loops[1], q.angles[1]).inverse() * left;
        assert!(followed(&q, &left, &loops).is_none());
        assert!(best(&left, &loops).is_none());
        // A small error square to both axes is no sequence (the angles' singularity).
        let small = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), 0.05);
        assert!(best(&small, &loops).is_none());
    }
}
