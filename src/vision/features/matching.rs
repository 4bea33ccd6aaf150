//! Matching: the order of four points by angle, and their assignment to reference points.

use crate::vision::pixel::PixelPoint;

/// Indices of `points` sorted by their angle around their mean, clockwise on screen (v down),
/// starting from the left (−u): the key is `(atan2(v − v̄, u − ū) − π) mod 2π` in `[0, 2π)`, so a
/// point exactly on the −u ray comes first whatever the sign of its zero. Ties keep input order.
pub fn angle_order(points: &[PixelPoint; 4]) -> [usize; 4] {
    let (su, sv) = points
        .iter()
        .fold((0.0, 0.0), |(su, sv), p| (su + p.u, sv + p.v));
    let (mu, mv) = (su / 4.0, sv / 4.0);
    let key = points.map(|p| {
        ((p.v - mv).atan2(p.u - mu) - std::f64::consts::PI).rem_euclid(2.0 * std::f64::consts::PI)
    });
    let mut order = [0, 1, 2, 3];
    order.sort_by(|&a, &b| key[a].total_cmp(&key[b]));
    order
}

/// `order[i]` = index of the point assigned to `reference[i]`, minimising `Σ |points[order[i]] − reference[i]|²`.
pub(super) fn best_assignment(points: &[PixelPoint; 4], reference: &[PixelPoint; 4]) -> [usize; 4] {
    let mut best = ([0, 1, 2, 3], f64::INFINITY);
    for a in 0..4 {
        for b in (0..4).filter(|&b| b != a) {
            for c in (0..4).filter(|&c| c != a && c != b) {
                let d = 6 - a - b - c;
                let order = [a, b, c, d];
                let cost: f64 = (0..4)
                    .map(|i| points[order[i]].distance_squared(reference[i]))
                    .sum();
                // Strict `<` keeps the first minimum, so ties resolve the same way every time.
                if cost < best.1 {
                    best = (order, cost);
                }
            }
        }
    }
    best.0
}
