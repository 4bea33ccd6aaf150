//! Metrics: the one table of a run's summary figures — key, label, unit, how it is written and
//! where it is in the [`Summary`]. The report, the README's results table, the CLI's result
//! lines and the sweep's columns and plots all read their numbers through it.

use crate::report::summary::Summary;

/// A figure as read from a summary.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Reading {
    /// A measured quantity (NaN when it was not measured).
    Real(f64),
    /// A count.
    Count(u64),
    /// Not measured in this run (no pattern converged, no feet held, …).
    Missing,
}

impl Reading {
    /// The value as a number, if there is one.
    pub fn as_f64(self) -> Option<f64> {
        match self {
            Reading::Real(v) if v.is_finite() => Some(v),
            Reading::Count(n) => Some(n as f64),
            _ => None,
        }
    }

    /// The value in JSON (`null` when missing or not finite), counts as integers.
    pub fn json(self) -> serde_json::Value {
        match self {
            Reading::Real(v) => serde_json::Value::from(v),
            Reading::Count(n) => serde_json::Value::from(n),
            Reading::Missing => serde_json::Value::Null,
        }
    }
}

/// How a metric's number is written.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Notation {
    /// Fixed point with this many decimals.
    Fixed(usize),
    /// Scientific with this many decimals (momenta near zero).
    Scientific(usize),
    /// A whole number.
    Count,
}

/// One summary figure.
#[derive(Debug, Clone, Copy)]
pub struct Metric {
    /// The column name in `sweep.csv` and `sweep.json`.
    pub key: &'static str,
    /// What it measures, in words: which model (ground truth or the controller's) and when.
    pub label: &'static str,
    /// Its unit, as the report writes it ("" for a ratio or a count).
    pub unit: &'static str,
    /// How its number is written.
    pub notation: Notation,
    /// What is written when the run did not measure it.
    pub missing: &'static str,
    /// Where it is in a summary.
    pub read: fn(&Summary) -> Reading,
}

impl Metric {
    /// The figure of `s`.
    pub fn of(&self, s: &Summary) -> Reading {
        (self.read)(s)
    }

    /// The label with its unit, e.g. `final visual error [px]`.
    pub fn heading(&self) -> String {
        if self.unit.is_empty() {
            self.label.to_string()
        } else {
            format!("{} [{}]", self.label, self.unit)
        }
    }

    /// The number of `s` as the table writes it (ASCII), or what stands for a missing one.
    pub fn text(&self, s: &Summary) -> String {
        match (self.of(s), self.notation) {
            (Reading::Real(v), Notation::Fixed(d)) if v.is_finite() => format!("{v:.d$}"),
            (Reading::Real(v), Notation::Scientific(d)) if v.is_finite() => format!("{v:.d$e}"),
            (Reading::Real(v), Notation::Count) if v.is_finite() => format!("{v:.0}"),
            (Reading::Count(n), _) => n.to_string(),
            (Reading::Real(_), _) => "–".into(),
            (Reading::Missing, _) => self.missing.into(),
        }
    }

    /// [`Metric::text`] followed by its unit.
    pub fn with_unit(&self, s: &Summary) -> String {
        let t = self.text(s);
        if self.unit.is_empty() || self.of(s).as_f64().is_none() {
            t
        } else if self.unit == "deg" {
            format!("{t}°")
        } else {
            format!("{t} {}", self.unit)
        }
    }
}

macro_rules! metric {
    ($name:ident, $key:literal, $label:literal, $unit:literal, $notation:expr, $missing:literal, $read:expr) => {
        #[doc = concat!("`", $key, "`: ", $label, ".")]
        pub const $name: Metric = Metric {
            key: $key,
            label: $label,
            unit: $unit,
            notation: $notation,
            missing: $missing,
            read: $read,
        };
    };
}

use Notation::{Count, Fixed, Scientific};

fn real(v: f64) -> Reading {
    Reading::Real(v)
}

fn maybe(v: Option<f64>) -> Reading {
    v.map_or(Reading::Missing, Reading::Real)
}

metric!(
    INITIAL_VISUAL_ERROR,
    "initial_visual_error_px",
    "visual error at the first frame",
    "px",
    Fixed(1),
    "–",
    |s| real(s.initial_visual_error_px)
);
metric!(
    FINAL_VISUAL_ERROR,
    "final_visual_error_px",
    "final visual error",
    "px",
    Fixed(2),
    "–",
    |s| real(s.final_visual_error_px)
);
metric!(
    CONVERGED_AT,
    "converged_at_s",
    "converged (< 2 px) at",
    "s",
    Fixed(1),
    "never",
    |s| maybe(s.converged_at_s)
);
metric!(
    FINAL_BASE_YAW_COMMANDED,
    "final_base_yaw_commanded_deg",
    "final base yaw, commanded (controller model)",
    "deg",
    Fixed(2),
    "–",
    |s| real(s.final_base_yaw_commanded_deg)
);
metric!(
    FINAL_BASE_YAW_MEASURED,
    "final_base_yaw_measured_deg",
    "final base yaw, ground truth",
    "deg",
    Fixed(2),
    "–",
    |s| real(s.final_base_yaw_measured_deg)
);
metric!(
    MAX_BASE_YAW_ERROR,
    "max_base_yaw_error_deg",
    "max |commanded − ground truth| base yaw",
    "deg",
    Fixed(3),
    "–",
    |s| real(s.max_base_yaw_error_deg)
);
metric!(
    MAX_BASE_ORIENTATION_ERROR,
    "max_base_orientation_error_deg",
    "max angle between commanded and ground-truth base orientation",
    "deg",
    Fixed(3),
    "–",
    |s| real(s.max_base_orientation_error_deg)
);
metric!(
    FINAL_CAMERA_YAW,
    "final_camera_yaw_measured_deg",
    "final camera yaw, ground truth",
    "deg",
    Fixed(2),
    "–",
    |s| real(s.final_camera_yaw_measured_deg)
);
metric!(
    CAMERA_GOAL_POSITION,
    "camera_goal_position_mm",
    "camera from its goal position at the end, ground truth",
    "mm",
    Fixed(1),
    "–",
    |s| real(s.final_camera_goal_error.position_mm)
);
metric!(
    CAMERA_GOAL_ORIENTATION,
    "camera_goal_orientation_deg",
    "camera from its goal orientation at the end, ground truth",
    "deg",
    Fixed(2),
    "–",
    |s| real(s.final_camera_goal_error.orientation_deg)
);
metric!(
    COM_DRIFT,
    "com_drift_mm",
    "CoM drift, ground truth",
    "mm",
    Fixed(4),
    "–",
    |s| real(s.com_drift_mm)
);
metric!(
    COMMANDED_COM_DRIFT,
    "commanded_com_drift_mm",
    "CoM drift, controller model",
    "mm",
    Fixed(1),
    "–",
    |s| real(s.commanded_com_drift_mm)
);
metric!(
    MAX_LINEAR_MOMENTUM,
    "max_linear_momentum",
    "max ‖p‖, ground truth",
    "kg·m/s",
    Scientific(1),
    "–",
    |s| real(s.max_linear_momentum)
);
metric!(
    MAX_ANGULAR_MOMENTUM,
    "max_angular_momentum",
    "max ‖L‖ about the CoM, ground truth",
    "kg·m²/s",
    Scientific(1),
    "–",
    |s| real(s.max_angular_momentum)
);
metric!(
    MAX_COMMANDED_MOMENTUM,
    "max_commanded_momentum",
    "max ‖A q̇*‖, commanded (controller model)",
    "",
    Scientific(1),
    "–",
    |s| real(s.max_commanded_momentum)
);
metric!(
    MAX_LINEAR_MOMENTUM_DRIFT,
    "max_linear_momentum_drift",
    "max ‖p − p₀‖, ground truth",
    "kg·m/s",
    Scientific(1),
    "–",
    |s| real(s.max_linear_momentum_drift)
);
metric!(
    MAX_ANGULAR_MOMENTUM_DRIFT,
    "max_angular_momentum_drift",
    "max ‖L − L₀‖, ground truth",
    "kg·m²/s",
    Scientific(1),
    "–",
    |s| real(s.max_angular_momentum_drift)
);
metric!(
    MAX_COMMANDED_MOMENTUM_RESIDUAL,
    "max_commanded_momentum_residual",
    "max ‖A q̇* − h₀‖, commanded (controller model)",
    "",
    Scientific(1),
    "–",
    |s| real(s.max_commanded_momentum_residual)
);
metric!(
    MAX_TORSO_YAW_RATIO,
    "max_torso_yaw_ratio",
    "max |torso yaw| / limit",
    "",
    Fixed(3),
    "–",
    |s| real(s.max_torso_yaw_ratio)
);
metric!(
    MAX_TORSO_YAW,
    "max_torso_yaw_rad",
    "max |torso yaw|",
    "rad",
    Fixed(3),
    "–",
    |s| real(s.max_torso_yaw_rad)
);
metric!(
    MAX_JOINT_LIMIT_EXCESS,
    "max_joint_limit_excess_rad",
    "max joint position past its limit, ground truth",
    "rad",
    Fixed(4),
    "–",
    |s| real(s.max_joint_limit_excess_rad)
);
metric!(
    SELF_CONTACT_TICKS,
    "self_contact_ticks",
    "self-contact ticks",
    "",
    Count,
    "–",
    |s| Reading::Count(s.self_collisions.ticks)
);
metric!(
    MAX_PENETRATION,
    "max_penetration_mm",
    "max self-contact penetration, ground truth",
    "mm",
    Fixed(1),
    "–",
    |s| real(s.self_collisions.max_penetration_mm)
);
metric!(
    MIN_SELF_DISTANCE,
    "min_self_distance_mm",
    "nearest links, ground truth",
    "mm",
    Fixed(1),
    "–",
    |s| maybe(s.min_self_distance_mm.measured)
);
metric!(
    COMMANDED_MIN_SELF_DISTANCE,
    "commanded_min_self_distance_mm",
    "nearest links, controller model",
    "mm",
    Fixed(1),
    "–",
    |s| maybe(s.min_self_distance_mm.commanded)
);
metric!(
    CONTROL_TICKS,
    "control_ticks",
    "control ticks",
    "",
    Count,
    "–",
    |s| Reading::Count(s.control_ticks)
);
metric!(
    QP_FAILURES,
    "qp_failures",
    "QP failures",
    "",
    Count,
    "–",
    |s| Reading::Count(s.qp_failures)
);
metric!(
    FEATURES_LOST_TICKS,
    "features_lost_ticks",
    "ticks without features",
    "",
    Count,
    "–",
    |s| Reading::Count(s.features_lost_ticks)
);
metric!(
    CAMERA_FRAMES_DROPPED,
    "camera_frames_dropped",
    "camera frames dropped",
    "",
    Count,
    "–",
    |s| Reading::Count(s.camera_frames_dropped)
);
metric!(
    FEET_DRIFT,
    "feet_drift_mm",
    "feet drift, ground truth",
    "mm",
    Fixed(4),
    "–",
    |s| maybe(s.feet_drift_mm)
);
metric!(
    SIM_TIME,
    "sim_time_s",
    "simulated",
    "s",
    Fixed(1),
    "–",
    |s| real(s.sim_time_s)
);

/// Every metric, in the order of the sweep's columns.
pub const METRICS: &[Metric] = &[
    INITIAL_VISUAL_ERROR,
    FINAL_VISUAL_ERROR,
    CONVERGED_AT,
    FINAL_BASE_YAW_COMMANDED,
    FINAL_BASE_YAW_MEASURED,
    MAX_BASE_YAW_ERROR,
    MAX_BASE_ORIENTATION_ERROR,
    FINAL_CAMERA_YAW,
    CAMERA_GOAL_POSITION,
    CAMERA_GOAL_ORIENTATION,
    COM_DRIFT,
    COMMANDED_COM_DRIFT,
    MAX_LINEAR_MOMENTUM,
    MAX_ANGULAR_MOMENTUM,
    MAX_COMMANDED_MOMENTUM,
    MAX_LINEAR_MOMENTUM_DRIFT,
    MAX_ANGULAR_MOMENTUM_DRIFT,
    MAX_COMMANDED_MOMENTUM_RESIDUAL,
    MAX_TORSO_YAW_RATIO,
    MAX_TORSO_YAW,
    MAX_JOINT_LIMIT_EXCESS,
    SELF_CONTACT_TICKS,
    MAX_PENETRATION,
    MIN_SELF_DISTANCE,
    COMMANDED_MIN_SELF_DISTANCE,
    CONTROL_TICKS,
    QP_FAILURES,
    FEATURES_LOST_TICKS,
    CAMERA_FRAMES_DROPPED,
    FEET_DRIFT,
    SIM_TIME,
];

/// The metric named `key`, if there is one.
pub fn by_key(key: &str) -> Option<&'static Metric> {
    METRICS.iter().find(|m| m.key == key)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keys_are_unique_and_every_reading_of_a_default_summary_is_written() {
        let mut keys: Vec<_> = METRICS.iter().map(|m| m.key).collect();
        keys.sort();
        keys.dedup();
        assert_eq!(keys.len(), METRICS.len());
        let s = Summary {
            converged_at_s: None,
            final_visual_error_px: 1.234_56,
            max_linear_momentum: 3.2e-12,
            ..Summary::default()
        };
        assert_eq!(CONVERGED_AT.text(&s), "never");
        assert_eq!(FINAL_VISUAL_ERROR.with_unit(&s), "1.23 px");
        assert_eq!(MAX_LINEAR_MOMENTUM.text(&s), "3.2e-12");
        assert_eq!(FINAL_VISUAL_ERROR.heading(), "final visual error [px]");
        assert_eq!(QP_FAILURES.of(&s).json(), serde_json::Value::from(0u64));
        assert_eq!(FEET_DRIFT.of(&s).json(), serde_json::Value::Null);
    }
}
