//! DistanceMemory: each pair's last exact distance and the relative pose of its two geoms then,
//! so that a pair that cannot have come closer than a given distance since is ruled out without
//! GJK.
//!
//! The distance of two rigid shapes depends only on the pose of the second in the first's frame.
//! With `c` the second's bounding-sphere centre and `R` its rotation, both in the first geom's
//! frame, every point of the second shape lies within `reach` of `c`, so it has moved by at most
//! `‖c − c₀‖ + ‖R − R₀‖₂ · reach` since the pose `(c₀, R₀)`, and
//! `d ≥ d₀ − ‖c − c₀‖ − ‖R − R₀‖₂ · reach`. For two rotations `‖R − R₀‖₂ = 2 sin(θ/2)`
//! `= ‖R − R₀‖_F / √2` (θ the angle of `R₀ᵀR`), computed without cancellation. A motion of the
//! whole robot (its base turning) moves neither.

use crate::mujoco::{Data, GeomId, ObjectId};
use crate::robot::hull::Trail;

/// Added to every bound [m]: far above GJK's tolerance on a distance (parry stops at a relative
/// progress of ~1.5e-7, ~1e-8 m on a link) and the rounding of the poses, far below any distance
/// that matters.
pub const MARGIN: f64 = 1e-6;

/// The second geom's pose in the first geom's frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RelativePose {
    /// The second geom's bounding-sphere centre [m].
    centre: [f64; 3],
    /// The second geom's rotation, row-major.
    rotation: [f64; 9],
}

impl RelativePose {
    /// The pose at `data` (kinematics current) of geom `second`, whose bounding-sphere centre is
    /// `second_centre` in the world, in the frame of geom `first`.
    pub fn between(data: &Data, first: GeomId, second: GeomId, second_centre: [f64; 3]) -> Self {
        let (a, b) = (first.index(), second.index());
        let xa = &data.geom_xpos()[3 * a..3 * a + 3];
        // geom_xmat is row-major, its columns the geom's axes in the world: local = Rᵀ world.
        let ra = &data.geom_xmat()[9 * a..9 * a + 9];
        let rb = &data.geom_xmat()[9 * b..9 * b + 9];
        let gap = [
            second_centre[0] - xa[0],
            second_centre[1] - xa[1],
            second_centre[2] - xa[2],
        ];
        let mut centre = [0.0; 3];
        let mut rotation = [0.0; 9];
        for i in 0..3 {
            centre[i] = (0..3).map(|k| ra[3 * k + i] * gap[k]).sum();
            for j in 0..3 {
                rotation[3 * i + j] = (0..3).map(|k| ra[3 * k + i] * rb[3 * k + j]).sum();
            }
        }
        RelativePose { centre, rotation }
    }

    /// The most any point within `reach` of the second geom's centre has moved from `earlier`
    /// to `self`, relative to the first geom [m].
    pub fn motion_since(&self, earlier: &RelativePose, reach: f64) -> f64 {
        let translation = (0..3)
            .map(|i| (self.centre[i] - earlier.centre[i]).powi(2))
            .sum::<f64>()
            .sqrt();
        let frobenius = (0..9)
            .map(|i| (self.rotation[i] - earlier.rotation[i]).powi(2))
            .sum::<f64>()
            .sqrt();
        translation + frobenius * std::f64::consts::FRAC_1_SQRT_2 * reach
    }
}

/// One pair's last exact distance [m] and the pose it was measured at.
#[derive(Debug, Clone, Copy)]
struct Measured {
    distance: f64,
    pose: RelativePose,
}

/// Each pair's last exact distance, kept by the caller that measures the pairs tick after tick,
/// and the trails of its hulls' support calls (where the next query's climbs start).
#[derive(Debug, Clone, Default)]
pub struct DistanceMemory {
    measured: Vec<Option<Measured>>,
    trails: Vec<[Trail; 2]>,
    /// Room for the geoms' bounding-sphere centres of one call [m].
    centres: Vec<[f64; 3]>,
}

impl DistanceMemory {
    /// A lower bound on pair `k`'s distance at `now` [m] (`−∞` if it was never measured), from
    /// its last exact distance: see the module's docs.
    pub fn lower_bound(&self, k: usize, now: &RelativePose, reach: f64) -> f64 {
        match self.measured.get(k).copied().flatten() {
            Some(m) => m.distance - now.motion_since(&m.pose, reach) - MARGIN,
            None => f64::NEG_INFINITY,
        }
    }

    /// The trails of pair `k`'s last query, to start the next from.
    pub fn trails(&mut self, k: usize) -> &mut [Trail; 2] {
        if self.trails.len() <= k {
            self.trails.resize(k + 1, Default::default());
        }
        &mut self.trails[k]
    }

    /// The room for one call's bounding-sphere centres (handed back by
    /// [`DistanceMemory::keep_centres`], so that no tick allocates).
    pub fn take_centres(&mut self) -> Vec<[f64; 3]> {
        std::mem::take(&mut self.centres)
    }

    /// Hands back the room [`DistanceMemory::take_centres`] gave.
    pub fn keep_centres(&mut self, centres: Vec<[f64; 3]>) {
        self.centres = centres;
    }

    /// Keeps pair `k`'s exact `distance` at `pose`.
    pub fn remember(&mut self, k: usize, distance: f64, pose: RelativePose) {
        if self.measured.len() <= k {
            self.measured.resize(k + 1, None);
        }
        self.measured[k] = Some(Measured { distance, pose });
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn turned(angle: f64, centre: [f64; 3]) -> RelativePose {
        let (s, c) = angle.sin_cos();
        RelativePose {
            centre,
            rotation: [c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0],
        }
    }

    #[test]
    fn a_turn_moves_the_reach_by_its_chord() {
        // A point at reach 0.2 m turned by 0.3 rad moves by the chord 2 · 0.2 · sin(0.15).
        let chord = 2.0 * 0.2 * 0.15f64.sin();
        let m = turned(0.3, [0.0; 3]).motion_since(&turned(0.0, [0.0; 3]), 0.2);
        assert!((m - chord).abs() < 1e-15, "{m} against {chord}");
        // A shift adds its length.
        let m = turned(0.3, [0.03, 0.04, 0.0]).motion_since(&turned(0.0, [0.0; 3]), 0.2);
        assert!((m - chord - 0.05).abs() < 1e-15, "{m}");
    }

    #[test]
    fn an_unmeasured_pair_is_not_bounded() {
        let mut memory = DistanceMemory::default();
        let at = turned(0.0, [0.0; 3]);
        assert_eq!(memory.lower_bound(3, &at, 0.1), f64::NEG_INFINITY);
        memory.remember(3, 0.5, at);
        assert_eq!(memory.lower_bound(3, &at, 0.1), 0.5 - MARGIN);
        assert_eq!(memory.lower_bound(2, &at, 0.1), f64::NEG_INFINITY);
    }
}
