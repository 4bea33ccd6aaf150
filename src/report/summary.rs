//! Summary: the figures of one run (`summary.json`), accumulated tick by tick.

use std::collections::BTreeSet;

use serde::{Deserialize, Serialize};

/// Threshold under which the visual error counts as zeroed [px per point].
pub const CONVERGED_PX: f64 = 2.0;

/// Self-collisions seen during a run.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct SelfCollisions {
    /// How the links collided: `physical` (they push each other) or `detect` (reported only).
    pub mode: String,
    /// Control ticks with at least one robot self-contact.
    pub ticks: u64,
    /// The body pairs that touched.
    pub pairs: Vec<String>,
    /// The deepest interpenetration of two links [mm] (MuJoCo's contact distance).
    pub max_penetration_mm: f64,
    /// Pairs left out of `SCA` and of the self-distances because they overlap in every posture
    /// (`A|B`; absent when none): MuJoCo's contacts between them count all the same.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub left_out: Vec<String>,
    /// How the distances were computed, when a mesh is among the links' shapes (absent for
    /// primitives only, which are closed forms).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub distances: Option<String>,
}

/// The smallest distances between the robot's links during a run [mm].
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct SelfDistances {
    /// In the physics (ground truth), over the control ticks.
    pub measured: Option<f64>,
    /// In the controller's own model, over the logged rows.
    pub commanded: Option<f64>,
    /// In the physics, per body pair `A|B`, over the logged rows, for the pairs that came within
    /// 10 cm.
    pub pairs: std::collections::BTreeMap<String, f64>,
}

/// How far the camera ended from the goal pose the task asked for (ground truth).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct CameraGoalError {
    /// Distance of the camera's position from the goal's [mm].
    pub position_mm: f64,
    /// Angle of the rotation between the camera's orientation and the goal's [deg].
    pub orientation_deg: f64,
}

impl Default for CameraGoalError {
    fn default() -> Self {
        CameraGoalError {
            position_mm: f64::NAN,
            orientation_deg: f64::NAN,
        }
    }
}

/// The attitude figures of a run with an attitude target.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct AttitudeFigures {
    /// The target (w x y z).
    pub target: [f64; 4],
    /// The base's attitude error at the start, ground truth [deg].
    pub initial_error_deg: f64,
    /// At the end, ground truth [deg].
    pub final_error_deg: f64,
    /// At the end, the controller's model [deg].
    pub final_error_commanded_deg: f64,
    /// First time after which the ground-truth error stays below 2° [s] (null if never).
    pub reached_at_s: Option<f64>,
}

fn is_zero(n: &u64) -> bool {
    *n == 0
}

/// A QP failure or lost-features event, with its time.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Event {
    /// Simulated time [s].
    pub time_s: f64,
    /// What happened.
    pub what: String,
}

/// The figures of one run; repeatable bit for bit (wall-clock figures go to `timing.json`).
/// Maxima and counts are taken at every control tick and at the last tick.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    /// The stack expression as solved.
    pub stack: String,
    /// Simulated time [s].
    pub sim_time_s: f64,
    /// Mean distance per point between s and s_d at the first frame [px].
    pub initial_visual_error_px: f64,
    /// Same at the last frame that saw the features [px].
    pub final_visual_error_px: f64,
    /// First time after which the error stays below 2 px [s] (null if never).
    pub converged_at_s: Option<f64>,
    /// Largest |commanded − measured| base yaw [deg].
    pub max_base_yaw_error_deg: f64,
    /// Largest angle between commanded and measured base orientation [deg].
    pub max_base_orientation_error_deg: f64,
    /// Final commanded base yaw, unwrapped [deg].
    pub final_base_yaw_commanded_deg: f64,
    /// Final measured base yaw, unwrapped [deg].
    pub final_base_yaw_measured_deg: f64,
    /// Final measured yaw of the camera relative to its initial heading [deg].
    pub final_camera_yaw_measured_deg: f64,
    /// The camera's distance and angle from the goal pose at the end (ground truth): the image
    /// error is what VS zeroes; a sideways shift and a yaw look alike in it, so these stay small
    /// but not zero.
    pub final_camera_goal_error: CameraGoalError,
    /// Largest distance of the measured CoM from its initial position [mm].
    pub com_drift_mm: f64,
    /// Largest distance of the controller's own CoM from its initial position [mm].
    pub commanded_com_drift_mm: f64,
    /// Largest measured ‖linear momentum‖ [kg·m/s].
    pub max_linear_momentum: f64,
    /// Largest measured ‖angular momentum about the CoM‖ [kg·m²/s].
    pub max_angular_momentum: f64,
    /// Largest ‖A q̇*‖ of the commands on the controller's model (≈ ‖h₀‖ with an initial twist:
    /// see `max_commanded_momentum_residual` for how well `CMC` held).
    pub max_commanded_momentum: f64,
    /// The momentum at t = 0, h₀ (linear [kg·m/s], angular about the CoM [kg·m²/s], world axes).
    pub initial_momentum: InitialMomentum,
    /// Largest measured ‖h_lin − h₀_lin‖ [kg·m/s]: how far MuJoCo's linear momentum drifted
    /// from its value at t = 0 (conservation holds when this is small).
    pub max_linear_momentum_drift: f64,
    /// Largest measured ‖h_ang − h₀_ang‖ about the CoM [kg·m²/s].
    pub max_angular_momentum_drift: f64,
    /// Largest ‖A q̇* − h₀‖ of the commands on the controller's model: `CMC`'s residual when it
    /// is in the stack.
    pub max_commanded_momentum_residual: f64,
    /// max |WaistYaw| / its limit (measured).
    pub max_torso_yaw_ratio: f64,
    /// max |WaistYaw| [rad] (measured).
    pub max_torso_yaw_rad: f64,
    /// How far a measured joint went beyond its range at most [rad] (0: every joint stayed in).
    pub max_joint_limit_excess_rad: f64,
    /// Robot self-collisions.
    pub self_collisions: SelfCollisions,
    /// The smallest distances between links (null for a robot whose collision shapes the
    /// distances do not cover).
    pub min_self_distance_mm: SelfDistances,
    /// Control ticks run.
    pub control_ticks: u64,
    /// Control ticks at which a QP level failed (the controller held still).
    pub qp_failures: u64,
    /// Control ticks without the four features (VS dropped).
    pub features_lost_ticks: u64,
    /// Camera frames lost to `camera_drop_probability` (left out of summary.json when none).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub camera_frames_dropped: u64,
    /// With an attitude target: how far the base's attitude is from it (left out without one).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub attitude: Option<AttitudeFigures>,
    /// Largest drift of a held foot [mm] (null without foot restraint).
    pub feet_drift_mm: Option<f64>,
    /// True if the run was interrupted (Ctrl-C) before its duration.
    pub interrupted: bool,
    /// Why the run stopped early, if it did (physics trouble).
    pub stopped_early: Option<String>,
    /// The first QP failures and feature losses, with their times.
    pub events: Vec<Event>,
    /// How the controller's constraints read their inputs where that differs from their
    /// parameters alone, e.g. `SCA` pairs that start inside the safety distance (absent: none).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub controller_notes: Vec<String>,
}

/// h₀ as the physics and as the controller know it.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct InitialMomentum {
    /// MuJoCo's, from the bodies at t = 0 (`subtree_linvel`·m, `subtree_angmom`).
    pub measured: [f64; 6],
    /// The controller's, `A(q₀) q̇₀` on its own model from the measured state: what `CMC`
    /// keeps. It differs from the measured one when the controller's model is wrong (a mass
    /// scale): then the measured initial velocity satisfies the controller's `CMC` from the
    /// first tick, instead of `CMC` commanding a jump in velocity that no motor can make.
    pub controller: [f64; 6],
}

impl Summary {
    /// Why this run is not a result, if it is not: the physics stopped it, or the QP failed at
    /// every control tick (the robot was never controlled, whatever the figures say).
    pub fn failure(&self) -> Option<String> {
        if let Some(why) = &self.stopped_early {
            return Some(format!("the run stopped early: {why}"));
        }
        if self.control_ticks > 0 && self.qp_failures == self.control_ticks {
            let first = self
                .events
                .iter()
                .find(|e| e.what.starts_with("QP failed"))
                .map_or(String::new(), |e| {
                    let what = e.what.trim_end_matches("; holding");
                    format!("; the first, at t = {} s: {what}", e.time_s)
                });
            return Some(format!(
                "the QP failed at every one of the {} control ticks, so the robot was never controlled{first}",
                self.control_ticks
            ));
        }
        None
    }
}

/// Accumulates the summary while the run goes.
#[derive(Debug, Clone)]
pub struct SummaryBuilder {
    /// The summary so far.
    pub summary: Summary,
    pairs: BTreeSet<String>,
    seen: BTreeSet<(usize, usize)>,
    below_since: Option<f64>,
    seen_error: bool,
}

/// At most this many events are listed (they are all counted).
const MAX_EVENTS: usize = 50;

impl SummaryBuilder {
    /// For a run of `stack`.
    pub fn new(stack: String) -> Self {
        SummaryBuilder {
            summary: Summary {
                stack,
                sim_time_s: 0.0,
                initial_visual_error_px: f64::NAN,
                final_visual_error_px: f64::NAN,
                converged_at_s: None,
                max_base_yaw_error_deg: 0.0,
                max_base_orientation_error_deg: 0.0,
                final_base_yaw_commanded_deg: 0.0,
                final_base_yaw_measured_deg: 0.0,
                final_camera_yaw_measured_deg: 0.0,
                final_camera_goal_error: CameraGoalError::default(),
                com_drift_mm: 0.0,
                commanded_com_drift_mm: 0.0,
                max_linear_momentum: 0.0,
                max_angular_momentum: 0.0,
                max_commanded_momentum: 0.0,
                initial_momentum: InitialMomentum::default(),
                max_linear_momentum_drift: 0.0,
                max_angular_momentum_drift: 0.0,
                max_commanded_momentum_residual: 0.0,
                max_torso_yaw_ratio: 0.0,
                max_torso_yaw_rad: 0.0,
                max_joint_limit_excess_rad: 0.0,
                self_collisions: SelfCollisions::default(),
                min_self_distance_mm: SelfDistances::default(),
                control_ticks: 0,
                qp_failures: 0,
                features_lost_ticks: 0,
                camera_frames_dropped: 0,
                attitude: None,
                feet_drift_mm: None,
                interrupted: false,
                stopped_early: None,
                controller_notes: Vec::new(),
                events: Vec::new(),
            },
            pairs: BTreeSet::new(),
            seen: BTreeSet::new(),
            below_since: None,
            seen_error: false,
        }
    }

    /// A camera frame's visual error at time t [s].
    pub fn visual_error(&mut self, t: f64, error_px: f64) {
        let s = &mut self.summary;
        if !self.seen_error {
            s.initial_visual_error_px = error_px;
            self.seen_error = true;
        }
        s.final_visual_error_px = error_px;
        if error_px < CONVERGED_PX {
            self.below_since.get_or_insert(t);
        } else {
            self.below_since = None;
        }
        s.converged_at_s = self.below_since;
    }

    /// Records an event (counted by the caller).
    pub fn event(&mut self, t: f64, what: String) {
        if self.summary.events.len() < MAX_EVENTS {
            self.summary.events.push(Event { time_s: t, what });
        }
    }

    /// Self-contacts at a tick (body pairs by index, `name` gives `A|B`), and the deepest
    /// penetration among them [m]. Names are made only for pairs not seen before.
    pub fn contacts(
        &mut self,
        pairs: &[(usize, usize)],
        depth: f64,
        name: impl Fn((usize, usize)) -> String,
    ) {
        let c = &mut self.summary.self_collisions;
        Self::max(&mut c.max_penetration_mm, depth * 1000.0);
        if pairs.is_empty() {
            return;
        }
        c.ticks += 1;
        for &p in pairs {
            if self.seen.insert(p) && self.pairs.insert(name(p)) {
                c.pairs = self.pairs.iter().cloned().collect();
            }
        }
    }

    /// Keeps the minimum of `field` (None: nothing yet); a NaN is kept as [`max`](Self::max) keeps it.
    pub fn min(field: &mut Option<f64>, value: f64) {
        match field {
            Some(f) if f.is_nan() => {}
            Some(f) if !(value.is_nan() || value < *f) => {}
            _ => *field = Some(value),
        }
    }

    /// Keeps the maximum of `field`. A NaN is a value the run could not measure, so the maximum
    /// of a series that holds one is NaN from then on (IEEE 754's `maximum`): the summary shows
    /// `null` rather than a maximum over part of the run.
    pub fn max(field: &mut f64, value: f64) {
        if field.is_nan() {
            return;
        }
        if value.is_nan() || value > *field {
            *field = value;
        }
    }

    /// The finished summary.
    pub fn finish(self) -> Summary {
        self.summary
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_nan_makes_the_maximum_nan_for_the_rest_of_the_run() {
        let mut m = 0.0;
        for v in [1.0, 3.0, 2.0] {
            SummaryBuilder::max(&mut m, v);
        }
        assert_eq!(m, 3.0);
        SummaryBuilder::max(&mut m, f64::NAN);
        assert!(m.is_nan());
        SummaryBuilder::max(&mut m, 10.0);
        assert!(m.is_nan(), "a later number does not hide the NaN");
    }
}
