//! Scenario: every parameter of a run (serde/TOML), with the paper's values as defaults.

use std::path::PathBuf;

use serde::{Deserialize, Serialize};

use crate::control::constraints::self_collision::SelfCollisionSettings;
use crate::input::shown;
use crate::vision::interaction::DepthChoice;

/// Which scene the physics runs.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum SceneChoice {
    /// Built-in cabin, robot floating free.
    #[default]
    Cabin,
    /// Built-in cabin, feet held by the foot restraint.
    CabinFeetHeld,
}

/// All the parameters of one run; `floatsim run` writes it as `config.toml` into the run
/// directory, and `floatsim run --config that-file` repeats the run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Scenario {
    /// The stack in the Math-of-Tasks notation, e.g. `(VS / P) << (CMC + JOINTS)`.
    pub stack: String,
    /// Simulated time [s].
    pub duration: f64,
    /// Task: rotation of the camera about the world vertical through the initial CoM [rad].
    pub yaw_target: f64,
    /// A goal camera pose instead of the yaw target: x y z [m] and the quaternion w x y z of
    /// the camera in the world, MuJoCo's camera convention (looks along −z, y up).
    #[serde(deserialize_with = "seven_numbers", default)]
    pub goal_camera_pose: Option<[f64; 7]>,
    /// Controller rate [Hz] (divides the physics rate).
    pub control_rate: f64,
    /// Camera rate [Hz] (divides the control rate).
    pub camera_rate: f64,
    /// Rows per second in timeseries.csv (divides the control rate); default: the camera rate.
    pub log_rate: Option<f64>,
    /// Regularization ε of every level.
    pub epsilon: f64,
    /// Visual-servo gain λ_VS [1/s].
    pub vs_gain: f64,
    /// Weight of the VS task.
    pub vs_weight: f64,
    /// Depth used in the interaction matrix.
    pub vs_depth: DepthChoice,
    /// Postural gain λ_P [1/s].
    pub posture_gain: f64,
    /// Postural weight of the six base dofs.
    pub posture_weight_base: f64,
    /// Postural weight of the torso yaw.
    pub posture_weight_torso_yaw: f64,
    /// Postural weight of every other joint.
    pub posture_weight_joints: f64,
    /// Joint velocity limit [rad/s].
    pub max_joint_velocity: f64,
    /// Margin inside the joint position limits [rad].
    pub joint_limit_margin: f64,
    /// `SCA`'s safety distance d_s [m]: no pair of links comes closer.
    pub sca_safety_distance: f64,
    /// `SCA`'s influence distance d_i [m]: pairs closer than this are constrained.
    pub sca_influence_distance: f64,
    /// `SCA`'s gain ξ [1/s]: how fast a pair may close in on d_s.
    pub sca_gain: f64,
    /// Scene of the physics; `None`: the cabin, or the feet-held cabin when the stack uses CONT.
    pub scene: Option<SceneChoice>,
    /// An MJCF file for the physics instead of the built-in scene.
    pub mjcf: Option<PathBuf>,
    /// An MJCF file for the controller's own model (model-mismatch studies); default: the physics model.
    pub controller_mjcf: Option<PathBuf>,
    /// How the robot's links collide with each other: "physical" (they push each other) or
    /// "detect" (reported, no force: the paper's Gazebo runs); None: physical for `run`, and for
    /// `reproduce` detect on the paper's four stacks and physical on the SCA stacks.
    pub self_collision: Option<crate::scene::SelfCollision>,
    /// QP solver: "auto" (exact fast paths — the equality-only optimum, then warm-started active
    /// sets — with clarabel when they do not apply) or "clarabel" (every level by clarabel).
    pub solver: Solver,
    /// Render quality of the camera frames.
    pub render_quality_high: bool,
    /// Write the image files (frames, animation, external views).
    pub images: bool,
}

impl Default for Scenario {
    fn default() -> Self {
        Scenario {
            stack: "(VS / P) << (CMC + JOINTS)".into(),
            duration: 60.0,
            yaw_target: 0.8,
            goal_camera_pose: None,
            control_rate: 1000.0,
            camera_rate: 10.0,
            log_rate: None,
            epsilon: 1e-3,
            vs_gain: 0.2,
            vs_weight: 1.0,
            vs_depth: DepthChoice::Current,
            posture_gain: 0.1,
            posture_weight_base: 0.0,
            posture_weight_torso_yaw: 100.0,
            posture_weight_joints: 1.0,
            max_joint_velocity: 1.0,
            joint_limit_margin: 0.0,
            sca_safety_distance: SelfCollisionSettings::default().safety_distance,
            sca_influence_distance: SelfCollisionSettings::default().influence_distance,
            sca_gain: SelfCollisionSettings::default().gain,
            scene: None,
            mjcf: None,
            controller_mjcf: None,
            self_collision: None,
            solver: Solver::Auto,
            render_quality_high: false,
            images: true,
        }
    }
}

/// How the QP levels are solved; both give the optimum (to clarabel's tolerance).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum Solver {
    /// Exact fast paths first, clarabel when they do not apply.
    #[default]
    Auto,
    /// Clarabel for every level (the reference to compare with).
    Clarabel,
}

/// `[x, y, z, qw, qx, qy, qz]`, exactly seven numbers (TOML's own reading would drop extra ones).
fn seven_numbers<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Option<[f64; 7]>, D::Error> {
    let v: Option<Vec<f64>> = Option::deserialize(d)?;
    v.map(|v| {
        <[f64; 7]>::try_from(v.as_slice()).map_err(|_| {
            serde::de::Error::custom(format!(
                "{} numbers where x y z [m] and the quaternion qw qx qy qz take exactly 7",
                v.len()
            ))
        })
    })
    .transpose()
}

/// The largest weight of a task or of ε (beyond it the level's cost loses the other tasks).
pub const MAX_WEIGHT: f64 = 1e6;
/// The fastest joint velocity limit [rad/s]: beyond it the physics counts a joint as run away.
pub const MAX_JOINT_SPEED: f64 = 100.0;
/// The farthest a goal pose may be from the cabin's centre [m].
pub const MAX_POSITION: f64 = 100.0;

/// The longest run [s] (one day of simulated time).
pub const MAX_DURATION_S: f64 = 86_400.0;

/// The most rows a timeseries may have (it is kept in memory until written).
pub const MAX_LOG_ROWS: f64 = 2e6;

/// A scenario value out of range, named by its key.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("invalid value for '{key}': {message}")]
pub struct ScenarioError {
    /// The TOML key / flag.
    pub key: &'static str,
    /// What is wrong.
    pub message: String,
}

impl Scenario {
    /// Parses a TOML configuration; unknown keys are rejected by name.
    pub fn from_toml(text: &str) -> Result<Self, String> {
        toml::from_str(text).map_err(|e| e.to_string())
    }

    /// The TOML text of this scenario; with a goal camera pose it leaves `yaw_target` out, since
    /// the two are alternatives (the file then repeats the run without a conflict).
    pub fn to_toml(&self) -> String {
        let mut table = toml::Table::try_from(self).expect("a Scenario always serializes");
        if self.goal_camera_pose.is_some() {
            table.remove("yaw_target");
        }
        toml::to_string(&table).expect("a table always serializes")
    }

    /// The conflicts between keys a config file sets: a yaw target and a goal pose, a built-in
    /// scene and an MJCF; the first found, as a message naming both keys.
    pub fn conflict(keys: &[String]) -> Option<String> {
        let has = |k: &str| keys.iter().any(|x| x == k);
        [("yaw_target", "goal_camera_pose"), ("scene", "mjcf")]
            .iter()
            .find(|(a, b)| has(a) && has(b))
            .map(|(a, b)| format!("'{a}' and '{b}' are alternatives: set one of them"))
    }

    /// `SCA`'s distances and gain.
    pub fn self_collision_settings(&self) -> SelfCollisionSettings {
        SelfCollisionSettings {
            safety_distance: self.sca_safety_distance,
            influence_distance: self.sca_influence_distance,
            gain: self.sca_gain,
        }
    }

    /// The physics scene: the MJCF if one is given, else the built-in cabin chosen, else the
    /// cabin with the feet held when `stack` holds them (`CONT`).
    pub fn scene_source(&self, stack: &crate::control::stack::Stack) -> crate::scene::SceneSource {
        use crate::scene::SceneSource;
        let uses_contact = stack.constraints.iter().any(|c| c == "CONT");
        match (&self.mjcf, &self.scene) {
            (Some(p), _) => SceneSource::File(p.clone()),
            (None, Some(SceneChoice::Cabin)) => SceneSource::Cabin,
            (None, Some(SceneChoice::CabinFeetHeld)) => SceneSource::CabinFeetHeld,
            (None, None) if uses_contact => SceneSource::CabinFeetHeld,
            (None, None) => SceneSource::Cabin,
        }
    }

    /// The self-collision mode of the physics (physical unless set).
    pub fn self_collision_mode(&self) -> crate::scene::SelfCollision {
        self.self_collision
            .unwrap_or(crate::scene::SelfCollision::Physical)
    }

    /// Checks every number; the first bad one is named.
    pub fn validate(&self) -> Result<(), ScenarioError> {
        // Each number within the range that makes sense for it, said in the error.
        let within = |key: &'static str, v: f64, lo: f64, hi: f64, open_lo: bool, unit: &str| {
            let above = if open_lo { v > lo } else { v >= lo };
            if v.is_finite() && above && v <= hi {
                Ok(())
            } else {
                let lower = if open_lo {
                    format!("> {lo}")
                } else {
                    format!("≥ {lo}")
                };
                Err(ScenarioError {
                    key,
                    message: format!(
                        "{} is out of range: valid {lower} and ≤ {hi}{unit}",
                        shown(v)
                    ),
                })
            }
        };
        let positive = |key: &'static str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(ScenarioError {
                    key,
                    message: format!("{} must be a finite number > 0", shown(v)),
                })
            }
        };
        // A gain above the control rate overshoots within one tick.
        let gain = |key: &'static str, v: f64| {
            within(
                key,
                v,
                0.0,
                self.control_rate.max(0.0),
                false,
                " 1/s (the control rate)",
            )
        };
        let weight = |key: &'static str, v: f64| within(key, v, 0.0, MAX_WEIGHT, false, "");
        if self.scene.is_some() && self.mjcf.is_some() {
            return Err(ScenarioError {
                key: "scene",
                message: "a built-in scene and an MJCF ('mjcf') are alternatives: set one of them"
                    .into(),
            });
        }
        positive("duration", self.duration)?;
        if self.duration > MAX_DURATION_S {
            return Err(ScenarioError {
                key: "duration",
                message: format!(
                    "{} s is longer than the {MAX_DURATION_S} s a run may last",
                    shown(self.duration)
                ),
            });
        }
        let rows = self.duration * self.log_rate.unwrap_or(self.camera_rate);
        if rows.is_finite() && rows > MAX_LOG_ROWS {
            return Err(ScenarioError {
                key: "log_rate",
                message: format!("{rows:.0} rows of timeseries.csv are more than the {MAX_LOG_ROWS:.0} a run keeps; lower the log rate or the duration"),
            });
        }
        if !self.yaw_target.is_finite() {
            return Err(ScenarioError {
                key: "yaw_target",
                message: format!("{} must be a finite angle [rad]", shown(self.yaw_target)),
            });
        }
        if let Some(p) = self.goal_camera_pose {
            let norm = (p[3] * p[3] + p[4] * p[4] + p[5] * p[5] + p[6] * p[6]).sqrt();
            if p[..3].iter().any(|v| !(v.abs() <= MAX_POSITION)) {
                return Err(ScenarioError {
                    key: "goal_camera_pose",
                    message: format!(
                        "position {:?} m is out of range: valid |x|, |y|, |z| ≤ {MAX_POSITION} m",
                        &p[..3]
                    ),
                });
            }
            if p.iter().any(|v| !v.is_finite()) || (norm - 1.0).abs() > 1e-6 {
                return Err(ScenarioError {
                    key: "goal_camera_pose",
                    message: format!("{p:?} must be 7 finite numbers: x y z [m] and a unit quaternion w x y z (its norm is {norm})"),
                });
            }
        }
        positive("control_rate", self.control_rate)?;
        positive("camera_rate", self.camera_rate)?;
        if self.duration < 1.0 / self.control_rate {
            return Err(ScenarioError {
                key: "duration",
                message: format!(
                    "{} s is shorter than one control period ({} s): nothing would be simulated",
                    self.duration,
                    1.0 / self.control_rate
                ),
            });
        }
        // A run is a whole number of control ticks; say so rather than round without a word.
        let periods = self.duration * self.control_rate;
        if (periods - periods.round()).abs() > 1e-9 * periods.max(1.0) {
            let dt = 1.0 / self.control_rate;
            return Err(ScenarioError {
                key: "duration",
                message: format!(
                    "{} s is not a whole number of control periods ({dt} s); the nearest are {} s and {} s",
                    self.duration,
                    periods.floor() / self.control_rate,
                    periods.ceil() / self.control_rate
                ),
            });
        }
        if let Some(r) = self.log_rate {
            positive("log_rate", r)?;
        }
        within("epsilon", self.epsilon, 0.0, MAX_WEIGHT, false, "")?;
        gain("vs_gain", self.vs_gain)?;
        weight("vs_weight", self.vs_weight)?;
        gain("posture_gain", self.posture_gain)?;
        weight("posture_weight_base", self.posture_weight_base)?;
        weight("posture_weight_torso_yaw", self.posture_weight_torso_yaw)?;
        weight("posture_weight_joints", self.posture_weight_joints)?;
        within(
            "max_joint_velocity",
            self.max_joint_velocity,
            0.0,
            MAX_JOINT_SPEED,
            true,
            " rad/s",
        )?;
        within(
            "joint_limit_margin",
            self.joint_limit_margin,
            0.0,
            std::f64::consts::PI,
            false,
            " rad",
        )?;
        gain("sca_gain", self.sca_gain)?;
        if let Some((field, message)) = self.self_collision_settings().first_invalid() {
            return Err(ScenarioError {
                key: match field {
                    "safety_distance" => "sca_safety_distance",
                    "influence_distance" => "sca_influence_distance",
                    _ => "sca_gain",
                },
                message: format!("SCA: {message}"),
            });
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_round_trip_through_toml() {
        let s = Scenario::default();
        assert_eq!(Scenario::from_toml(&s.to_toml()).unwrap(), s);
    }

    #[test]
    fn unknown_keys_are_rejected_by_name() {
        let err = Scenario::from_toml("duration = 5.0\nvs_gian = 0.3\n").unwrap_err();
        assert!(err.contains("unknown field `vs_gian`"), "{err}");
    }

    #[test]
    fn rejects_bad_numbers_naming_the_key() {
        let s = Scenario {
            duration: -1.0,
            ..Scenario::default()
        };
        assert_eq!(
            s.validate().unwrap_err().to_string(),
            "invalid value for 'duration': -1 must be a finite number > 0"
        );
        let s = Scenario {
            posture_gain: f64::NAN,
            ..Scenario::default()
        };
        assert_eq!(s.validate().unwrap_err().key, "posture_gain");
    }
}
