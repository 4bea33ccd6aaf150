//! Loop postures: where the loops about the horizontal axes are played, away from the nominal.
//!
//! At COMAN's nominal posture every loop about the base's x or y that turns fast either brings
//! the thighs within `SCA`'s reach of the waist (and `SCA` bends it) or moves only the light
//! arms. With the arms reaching forward and the legs straight, the torso's circling (the waist
//! joints) turns the base about its x axis and the arms' circling about its y, both with every
//! pair of links beyond the safety distance. The guide moves there first and back at the end;
//! the move's own net rotation is measured and aimed for (the way back undoes it).

use crate::robot::parts::Robot;

/// A posture by joint names: (hinge, position [rad]).
#[derive(Debug, Clone, Copy)]
pub struct LoopPosture {
    /// What it is, for the reports.
    pub name: &'static str,
    /// The joints it sets (the others keep the nominal).
    pub joints: &'static [(&'static str, f64)],
}

/// COMAN's: the arms forward and a little spread, elbows nearly straight, the legs straight
/// and a little forward (the thighs 25.8 mm from the waist, 27.1 mm at the nominal).
pub const ARMS_FORWARD: LoopPosture = LoopPosture {
    name: "arms forward, legs straight",
    joints: &[
        ("RShSag", -1.5),
        ("LShSag", -1.5),
        ("RShLat", -0.8),
        ("LShLat", 0.8),
        ("RElbj", -0.2),
        ("LElbj", -0.2),
        ("RHipSag", -0.95),
        ("LHipSag", -0.95),
        ("RHipLat", 0.0),
        ("LHipLat", 0.0),
        ("RKneeSag", 0.1),
        ("LKneeSag", 0.1),
    ],
};

impl LoopPosture {
    /// `q0` with this posture's joints set, if `robot` has every one of them within its range.
    pub fn apply(&self, robot: &Robot, q0: &[f64]) -> Option<Vec<f64>> {
        let mut q = q0.to_vec();
        for (name, v) in self.joints {
            let h = robot.hinges.iter().find(|h| h.name == *name)?;
            if !(h.range.0..=h.range.1).contains(v) {
                return None;
            }
            q[h.qpos] = *v;
        }
        Some(q)
    }
}
