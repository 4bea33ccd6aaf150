//! Scenario: every parameter of a run (serde/TOML), with the paper's values as defaults.

use std::collections::BTreeMap;
use std::path::PathBuf;

use serde::{Deserialize, Serialize};

use crate::config::model_choice::{ModelChoice, BUILTIN_COMAN};
use crate::control::constraints::self_collision::SelfCollisionSettings;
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
    /// Built-in cabin with the pattern on the wall behind the robot (a 180° turn ends with VS).
    CabinPatternBehind,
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
    // The physics model and the controller's are one choice each ([`ModelChoice`]); these
    // are their keys in the file, read through `model()` and `controller_model()` and set
    // through `set_model()` and `set_controller_model()`.
    /// The built-in cabin of the physics; `None`: the cabin, or the feet-held cabin when the
    /// stack uses CONT. An alternative to `mjcf` and `robot`.
    pub scene: Option<SceneChoice>,
    /// An MJCF file for the physics instead of the built-in scene.
    pub mjcf: Option<PathBuf>,
    /// An MJCF file for the controller's own model (model-mismatch studies); default: the physics model.
    pub controller_mjcf: Option<PathBuf>,
    /// A robot profile (TOML) instead of the built-in COMAN (`coman`): floatsim builds the
    /// cabin around it.
    pub robot: Option<PathBuf>,
    /// A robot profile for the controller's own model (model-mismatch studies); default: `robot`.
    pub controller_robot: Option<PathBuf>,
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
    /// Seed of every random disturbance of the run (camera noise, frame drops): the same seed
    /// gives the same run, bit for bit.
    pub seed: u64,
    /// Gaussian noise added to every camera pixel, σ in intensity levels (0–255).
    pub camera_noise_sigma: f64,
    /// Fraction of camera pixels turned black or white (salt and pepper), 0–1.
    pub camera_salt_pepper: f64,
    /// Gaussian blur of the camera image, σ [px] (0: none).
    pub camera_blur: f64,
    /// Time from a frame to its features reaching the controller [s], a whole number of
    /// control periods.
    pub camera_latency: f64,
    /// Probability that a camera frame is lost (the controller keeps the last features).
    pub camera_drop_probability: f64,
    /// The base's twist at t = 0 [m/s, rad/s] as MuJoCo's free joint takes it (linear in the
    /// world frame, angular in the base frame); with CMC the controller keeps the measured
    /// initial momentum h₀ = A(q₀) q̇₀ instead of 0.
    #[serde(deserialize_with = "crate::input::numbers::exactly")]
    pub initial_base_twist: [f64; 6],
    /// Model error of the controller: link masses of the arms, legs and torso scaled by these.
    pub controller_mass_scale: GroupScale,
    /// Model error of the controller: link inertias of the arms, legs and torso scaled by these.
    pub controller_inertia_scale: GroupScale,
    /// The base attitude `ATT` tracks (w x y z, world frame); None: no target.
    #[serde(deserialize_with = "crate::input::numbers::exactly_if_given", default)]
    pub attitude_target: Option<[f64; 4]>,
    /// `ATT`'s gain [1/s].
    pub attitude_gain: f64,
    /// Turn toward `attitude_target` with cyclic joint motions first (None: no cycles).
    pub reorient: Option<ReorientSettings>,
    /// Each task's or constraint's own parameters, `[task.NAME]` (a task added to the
    /// registries reads its table here). The paper's tasks also take the flat keys above
    /// ([`TASK_KEYS`]); a table may not repeat one of those.
    #[serde(skip_serializing_if = "BTreeMap::is_empty")]
    pub task: BTreeMap<String, toml::Table>,
    /// Your own controller in the stack's place: `CMD ARGS`, started through `sh -c`, driven
    /// over the lockstep protocol (one JSON line per control tick each way); None: the stack.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub controller_exec: Option<String>,
    /// Seconds the `controller_exec` process has for each reply before the run ends
    /// (None: [`DEFAULT_CONTROLLER_DEADLINE_S`]).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub controller_deadline: Option<f64>,
}

/// How long a `controller_exec` process has for each reply unless `controller_deadline` says [s].
pub const DEFAULT_CONTROLLER_DEADLINE_S: f64 = 1.0;
/// The longest `controller_deadline` [s].
pub const MAX_CONTROLLER_DEADLINE_S: f64 = 3600.0;

/// The flat keys of the paper's tasks and the `[task.NAME]` keys they are: (task, key, flat key).
pub const TASK_KEYS: &[(&str, &str, &str)] = &[
    ("VS", "gain", "vs_gain"),
    ("VS", "weight", "vs_weight"),
    ("VS", "depth", "vs_depth"),
    ("P", "gain", "posture_gain"),
    ("P", "weight_base", "posture_weight_base"),
    ("P", "weight_torso_yaw", "posture_weight_torso_yaw"),
    ("P", "weight_joints", "posture_weight_joints"),
    ("ATT", "target", "attitude_target"),
    ("ATT", "gain", "attitude_gain"),
    ("JOINTS", "max_velocity", "max_joint_velocity"),
    ("JOINTS", "margin", "joint_limit_margin"),
    ("SCA", "safety_distance", "sca_safety_distance"),
    ("SCA", "influence_distance", "sca_influence_distance"),
    ("SCA", "gain", "sca_gain"),
];

/// The flat key that sets `task`'s parameter `key` (see [`TASK_KEYS`]), if there is one.
pub fn flat_key(task: &str, key: &str) -> Option<&'static str> {
    TASK_KEYS
        .iter()
        .find(|(t, k, _)| *t == task && *k == key)
        .map(|(_, _, flat)| *flat)
}

/// How a reorientation cycles (see `floatsim reorient`).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ReorientSettings {
    /// The largest amplitude of a loop [rad].
    pub max_amplitude: f64,
    /// Fraction of the joint velocity limit a loop may reach at its peak.
    pub speed_fraction: f64,
    /// Below this attitude error [deg] the cycles stop and `ATT` (with `VS`, the pattern in
    /// view) settles the rest reactively, by bending the posture (with CMC the attitude changes
    /// only through it): the smaller, the nearer its nominal the posture ends.
    pub settle_below_deg: f64,
    /// Cycle away the rotation off the turn's axis too, with the best loops about the base's
    /// axes (slower; for a turn that ends with VS, whose camera must face the pattern), instead
    /// of leaving it to `ATT`, which bends the torso to take it.
    pub correct_off_axis: bool,
}

impl Default for ReorientSettings {
    fn default() -> Self {
        ReorientSettings {
            max_amplitude: 0.5,
            speed_fraction: 0.8,
            settle_below_deg: 0.5,
            correct_off_axis: false,
        }
    }
}

/// A factor per link group of a humanoid (for model errors of the controller).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct GroupScale {
    /// Links of the limbs without a foot that hang off the torso (not the one that carries the
    /// camera: a head is the torso's).
    pub arms: f64,
    /// Links of the limbs that end in a foot (for a robot that names no feet: the limbs that
    /// hang off the base, except the one that carries the camera).
    pub legs: f64,
    /// The base, the links between it and the arms, and the chain that carries the camera.
    pub torso: f64,
}

impl Default for GroupScale {
    fn default() -> Self {
        GroupScale {
            arms: 1.0,
            legs: 1.0,
            torso: 1.0,
        }
    }
}

impl GroupScale {
    /// Whether every factor is 1.
    pub fn is_identity(&self) -> bool {
        self.arms == 1.0 && self.legs == 1.0 && self.torso == 1.0
    }
}

impl Default for Scenario {
    fn default() -> Self {
        // The tasks' own defaults: one place for each number.
        let vs = crate::control::tasks::visual_servo::VisualServoParameters::default();
        let p = crate::control::tasks::posture::PostureParameters::default();
        let joints = crate::control::constraints::joint_limits::JointLimitParameters::default();
        Scenario {
            stack: "(VS / P) << (CMC + JOINTS)".into(),
            duration: 60.0,
            yaw_target: 0.8,
            goal_camera_pose: None,
            control_rate: 1000.0,
            camera_rate: 10.0,
            log_rate: None,
            epsilon: 1e-3,
            vs_gain: vs.gain,
            vs_weight: vs.weight,
            vs_depth: vs.depth,
            posture_gain: p.gain,
            posture_weight_base: p.weight_base,
            posture_weight_torso_yaw: p.weight_torso_yaw,
            posture_weight_joints: p.weight_joints,
            max_joint_velocity: joints.max_velocity,
            joint_limit_margin: joints.margin,
            sca_safety_distance: SelfCollisionSettings::default().safety_distance,
            sca_influence_distance: SelfCollisionSettings::default().influence_distance,
            sca_gain: SelfCollisionSettings::default().gain,
            scene: None,
            mjcf: None,
            controller_mjcf: None,
            robot: None,
            controller_robot: None,
            seed: 0,
            camera_noise_sigma: 0.0,
            camera_salt_pepper: 0.0,
            camera_blur: 0.0,
            camera_latency: 0.0,
            camera_drop_probability: 0.0,
            initial_base_twist: [0.0; 6],
            controller_mass_scale: GroupScale::default(),
            controller_inertia_scale: GroupScale::default(),
            attitude_target: None,
            attitude_gain: crate::control::tasks::attitude::AttitudeParameters::default().gain,
            reorient: None,
            task: BTreeMap::new(),
            controller_exec: None,
            controller_deadline: None,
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

pub use crate::scene::PHYSICS_STEP;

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
    /// The run's camera disturbances.
    pub fn camera_disturbance(&self) -> crate::vision::disturbance::CameraDisturbance {
        crate::vision::disturbance::CameraDisturbance {
            seed: self.seed,
            noise_sigma: self.camera_noise_sigma,
            salt_pepper: self.camera_salt_pepper,
            blur: self.camera_blur,
            drop_probability: self.camera_drop_probability,
        }
    }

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
        [
            ("yaw_target", "goal_camera_pose"),
            ("scene", "mjcf"),
            ("robot", "mjcf"),
            ("robot", "scene"),
            ("controller_robot", "controller_mjcf"),
        ]
        .iter()
        .find(|(a, b)| has(a) && has(b))
        .map(|(a, b)| format!("'{a}' and '{b}' are alternatives: set one of them"))
    }

    /// Every task's and constraint's table: the flat keys of [`TASK_KEYS`], then the
    /// `[task.NAME]` tables.
    pub fn task_tables(&self) -> crate::control::settings::TaskTables {
        let flat = toml::Table::try_from(self).expect("a Scenario always serializes");
        let mut tables = self.task.clone();
        for (task, key, flat_key) in TASK_KEYS {
            if let Some(v) = flat.get(*flat_key) {
                tables
                    .entry(task.to_string())
                    .or_default()
                    .insert(key.to_string(), v.clone());
            }
        }
        crate::control::settings::TaskTables::new(tables)
    }

    /// `SCA`'s distances and gain, read as `SCA` reads them: its table of [`Self::task_tables`]
    /// (the flat keys through [`TASK_KEYS`], then `[task.SCA]`), ranges not checked yet (see
    /// [`SelfCollisionSettings::first_invalid`]).
    pub fn self_collision_settings(
        &self,
    ) -> Result<SelfCollisionSettings, crate::control::parameter::ParameterError> {
        self.task_tables().read()
    }

    /// The physics model: `robot` (a profile, or `coman`), else `mjcf`, else the built-in
    /// COMAN in the `scene` chosen.
    pub fn model(&self) -> ModelChoice {
        match (&self.robot, &self.mjcf) {
            (Some(r), _) => match ModelChoice::robot(r) {
                ModelChoice::Builtin(_) => ModelChoice::Builtin(self.scene.clone()),
                m => m,
            },
            (None, Some(m)) => ModelChoice::Mjcf(m.clone()),
            (None, None) => ModelChoice::Builtin(self.scene.clone()),
        }
    }

    /// Sets the physics model: the one of the keys `scene`, `mjcf` and `robot` it names, the
    /// other two cleared (they are alternatives).
    pub fn set_model(&mut self, m: ModelChoice) {
        (self.scene, self.mjcf, self.robot) = match m {
            ModelChoice::Builtin(scene) => (scene, None, None),
            ModelChoice::Mjcf(p) => (None, Some(p), None),
            ModelChoice::Robot(p) => (None, None, Some(p)),
        };
    }

    /// The controller's own model, if it is not the physics model (`controller_robot`, else
    /// `controller_mjcf`).
    pub fn controller_model(&self) -> Option<ModelChoice> {
        match (&self.controller_robot, &self.controller_mjcf) {
            (Some(r), _) => match ModelChoice::robot(r) {
                ModelChoice::Builtin(_) if self.model().is_builtin() => None,
                m => Some(m),
            },
            (None, Some(p)) => Some(ModelChoice::Mjcf(p.clone())),
            (None, None) => None,
        }
    }

    /// Sets the controller's own model (`None`: the physics model's).
    pub fn set_controller_model(&mut self, m: Option<ModelChoice>) {
        (self.controller_robot, self.controller_mjcf) = match m {
            None => (None, None),
            Some(ModelChoice::Builtin(_)) => (Some(BUILTIN_COMAN.into()), None),
            Some(ModelChoice::Mjcf(p)) => (None, Some(p)),
            Some(ModelChoice::Robot(p)) => (Some(p), None),
        };
    }

    /// The physics scene of [`Self::model`]; the built-in cabin with the feet held when `stack`
    /// holds them (`CONT`) and no scene is chosen.
    pub fn scene_source(
        &self,
        stack: &crate::control::stack::Stack,
    ) -> Result<crate::scene::SceneSource, crate::scene::compose::ComposeError> {
        self.model()
            .scene_source(crate::control::constraints::hold_feet(&stack.constraints))
    }

    /// The scene of the controller's own model, if it is not the physics model.
    pub fn controller_scene_source(
        &self,
        stack: &crate::control::stack::Stack,
    ) -> Result<Option<crate::scene::SceneSource>, crate::scene::compose::ComposeError> {
        let feet_held = crate::control::constraints::hold_feet(&stack.constraints);
        self.controller_model()
            .map(|m| m.scene_source(feet_held))
            .transpose()
    }

    /// This scenario with every default that depends on others written out: the self-collision
    /// mode, the log rate and, for the built-in scenes, the scene the stack implies. Its
    /// `config.toml` then says which physics ran, and repeats the run whatever later defaults.
    pub fn effective(&self) -> Scenario {
        let mut s = self.clone();
        s.self_collision = Some(self.self_collision_mode());
        s.log_rate = Some(self.log_rate.unwrap_or(self.camera_rate));
        if s.model() == ModelChoice::Builtin(None) {
            let holds_feet = crate::control::stack::Stack::parse(
                &s.stack,
                &crate::control::controller::vocabulary(),
            )
            .is_ok_and(|stack| crate::control::constraints::hold_feet(&stack.constraints));
            s.set_model(ModelChoice::Builtin(Some(if holds_feet {
                SceneChoice::CabinFeetHeld
            } else {
                SceneChoice::Cabin
            })));
        }
        s
    }

    /// The self-collision mode of the physics (physical unless set).
    pub fn self_collision_mode(&self) -> crate::scene::SelfCollision {
        self.self_collision
            .unwrap_or(crate::scene::SelfCollision::Physical)
    }

    /// `attitude_target` as a rotation.
    pub fn attitude_target_rotation(&self) -> Option<nalgebra::UnitQuaternion<f64>> {
        self.attitude_target
            .map(|q| crate::robot::frames::quat_wxyz(&q))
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
