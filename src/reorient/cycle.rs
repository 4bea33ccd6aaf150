//! A cycle's choice: the loop, amplitude and direction that leave the least of an attitude
//! error, each loop turning about `a²` times its full-amplitude rotation (a loop's rotation
//! grows with the area it encloses), as predicted or as its last cycle measured.

use nalgebra::Vector3;

use crate::reorient::primitive::Scored;

/// A loop's first cycle turns at most this share of its predicted full-amplitude rotation (half
/// its amplitude): a probe, whose measured rotation then plans the next (a loop the SCA bends
/// can turn about another axis altogether).
pub const PROBE_SHARE: f64 = 0.25;

/// A cycle of `l` that turns along its axis by the error's component at most: (amplitude,
/// direction, the error left after it).
pub fn cycle_for(l: &Scored, e: &Vector3<f64>) -> (f64, f64, Vector3<f64>) {
    let r_max = l.rotation.norm();
    let u = l.rotation / r_max;
    let needed = e.dot(&u);
    // The rotation of a loop grows with the area it encloses, about a².
    let f = (needed.abs() / r_max).min(1.0);
    (
        l.amplitude * f.sqrt(),
        needed.signum(),
        e - needed.signum() * f * r_max * u,
    )
}

/// The loop and cycle that leave the smallest error: (loop, amplitude, direction, error left).
pub fn best_cycle(
    loops: &[Scored],
    allowed: &[bool],
    e: &Vector3<f64>,
) -> (usize, f64, f64, Vector3<f64>) {
    loops
        .iter()
        .enumerate()
        .filter(|(i, _)| allowed[*i])
        .map(|(i, l)| {
            let (a, d, left) = cycle_for(l, e);
            (i, a, d, left)
        })
        .min_by(|x, y| x.3.norm().total_cmp(&y.3.norm()))
        .expect("at least one loop")
}

/// The loop and cycle that leave the smallest error `e` (base frame), each loop's rotation each
/// way as `measured` (full amplitude, direction +1 then −1; a loop measured the other way only:
/// the opposite of that; neither way: as predicted, in a probe cycle of at most
/// [`PROBE_SHARE`] of it, since the prediction can be far off): (loop, amplitude, direction,
/// error left).
pub fn measured_cycle(
    loops: &[Scored],
    measured: &[[Option<Vector3<f64>>; 2]],
    e: &Vector3<f64>,
) -> (usize, f64, f64, Vector3<f64>) {
    let mut best = (0, 0.0, 1.0, *e);
    for (i, (l, &[plus, minus])) in loops.iter().zip(measured).enumerate() {
        for (d, this, other) in [(1.0, plus, minus), (-1.0, minus, plus)] {
            let (r, cap) = match (this, other) {
                (Some(r), _) => (r, 1.0),
                (None, Some(r)) => (-r, 1.0),
                (None, None) => (d * l.rotation, PROBE_SHARE),
            };
            let r_max = r.norm();
            let needed = e.dot(&r) / r_max;
            if !(needed > 0.0 && r_max > 0.0) {
                continue;
            }
            // The rotation of a loop grows with the area it encloses, about a².
            let f = (needed / r_max).min(cap);
            let left = e - f * r;
            if left.norm() < best.3.norm() {
                best = (i, l.amplitude * f.sqrt(), d, left);
            }
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::reorient::primitive::Primitive;

    fn about(name: &str, rotation: Vector3<f64>) -> Scored {
        Scored {
            primitive: Primitive::ellipse(name.into(), &[(7, 1.0)], &[(8, 1.0)]),
            amplitude: 0.5,
            rotation,
        }
    }

    #[test]
    fn an_unmeasured_loop_is_probed_at_half_its_amplitude() {
        let loops = [about("z", Vector3::new(0.0, 0.0, 0.2))];
        let (i, a, d, left) = measured_cycle(&loops, &[[None, None]], &Vector3::new(0.0, 0.0, 0.3));
        assert_eq!((i, d), (0, 1.0));
        assert!((a - 0.25).abs() < 1e-12, "{a}");
        assert!((left.z - 0.25).abs() < 1e-12, "{left:?}");
    }

    #[test]
    fn a_loop_is_planned_with_what_it_was_measured_to_turn() {
        // Predicted about x, measured about −z: the error about z is taken off the other way.
        let loops = [about("bent", Vector3::new(0.1, 0.0, 0.0))];
        let measured = [[Some(Vector3::new(0.0, 0.0, -0.2)), None]];
        let (_, a, d, left) = measured_cycle(&loops, &measured, &Vector3::new(0.0, 0.0, 0.05));
        // Measured one way only: the other way turns the opposite, a full cycle allowed.
        assert_eq!(d, -1.0);
        assert!((a - 0.25).abs() < 1e-12, "{a}");
        assert!(left.norm() < 1e-12, "{left:?}");
        // Nothing to take off about x with it: it is left alone.
        let (_, a, _, left) = measured_cycle(&loops, &measured, &Vector3::new(0.05, 0.0, 0.0));
        assert_eq!(a, 0.0);
        assert!((left.x - 0.05).abs() < 1e-12);
    }
}
