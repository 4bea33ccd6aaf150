//! RunOptions: the parameters of a run as a user gives them — a TOML file and flags over the
//! paper's defaults, flags winning — resolved into a [`Scenario`].

use std::path::{Path, PathBuf};

use crate::config::model_choice::ModelChoice;
use crate::config::scenario::{Scenario, ScenarioError, Solver};
use crate::mujoco::RenderQuality;
use crate::scene::SelfCollision;
use crate::vision::interaction::DepthChoice;

/// Why the options do not make a scenario.
#[derive(Debug, thiserror::Error)]
pub enum OptionsError {
    /// The config file cannot be read.
    #[error("cannot read config file '{}': {source}", path.display())]
    Read {
        /// The file.
        path: PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
    /// The config file is not a valid scenario (TOML's message, with line and column).
    #[error("config file '{}': {message}", path.display())]
    Parse {
        /// The file.
        path: PathBuf,
        /// What TOML or serde said.
        message: String,
    },
    /// A path cannot be made absolute.
    #[error("cannot resolve the path '{}': {source}", path.display())]
    Path {
        /// The path.
        path: PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
    /// A flag takes a number of values it was not given, or two settings conflict.
    #[error("{0}")]
    Flag(String),
    /// The config file is too large, not a file, or not text.
    #[error(transparent)]
    Input(#[from] crate::input::InputError),
    /// Two keys of the config file conflict.
    #[error("config file '{}': {message}", path.display())]
    Conflict {
        /// The file.
        path: PathBuf,
        /// Which keys, and why.
        message: String,
    },
    /// A value out of range.
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
}

/// The parameters of a run; each flag overrides the `--config` file, which overrides the paper's defaults.
#[derive(Debug, Clone, Default, clap::Args)]
pub struct RunOptions {
    // Numbers take `allow_hyphen_values`: `-5`, `-inf` and `-1*VS` must reach our checks, which
    // say what is wrong, rather than clap's "unexpected argument '-i' found".
    /// A TOML file with any of the parameters below (unknown keys are rejected).
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// The stack, e.g. "(VS / P) << (CMC + JOINTS)" (run only).
    #[arg(long, allow_hyphen_values = true)]
    pub stack: Option<String>,
    /// Simulated time [s].
    #[arg(long, allow_hyphen_values = true)]
    pub duration: Option<f64>,
    /// Camera rotation about the world vertical that the task asks for [rad];
    /// replaces a goal_camera_pose of the config file.
    #[arg(long, allow_hyphen_values = true, conflicts_with = "goal_camera_pose")]
    pub yaw_target: Option<f64>,
    /// Goal camera pose instead of --yaw-target: x y z [m] qw qx qy qz, MuJoCo's camera convention.
    #[arg(long, num_args = 7, value_names = ["X", "Y", "Z", "QW", "QX", "QY", "QZ"], allow_negative_numbers = true)]
    pub goal_camera_pose: Option<Vec<f64>>,
    /// Controller rate [Hz].
    #[arg(long, allow_hyphen_values = true)]
    pub control_rate: Option<f64>,
    /// Camera rate [Hz].
    #[arg(long, allow_hyphen_values = true)]
    pub camera_rate: Option<f64>,
    /// Rows per second in timeseries.csv (up to the control rate).
    #[arg(long, allow_hyphen_values = true)]
    pub log_rate: Option<f64>,
    /// Regularization ε.
    #[arg(long, allow_hyphen_values = true)]
    pub epsilon: Option<f64>,
    /// Visual-servo gain λ_VS [1/s].
    #[arg(long, allow_hyphen_values = true)]
    pub vs_gain: Option<f64>,
    /// Depth in the interaction matrix.
    #[arg(long, value_enum)]
    pub vs_depth: Option<DepthChoice>,
    /// Postural gain λ_P [1/s].
    #[arg(long, allow_hyphen_values = true)]
    pub posture_gain: Option<f64>,
    /// Joint velocity limit [rad/s].
    #[arg(long, allow_hyphen_values = true)]
    pub max_joint_velocity: Option<f64>,
    /// Physics MJCF instead of the built-in cabin (replaces a scene of the config file).
    #[arg(long)]
    pub mjcf: Option<PathBuf>,
    /// Controller MJCF (model mismatch studies).
    #[arg(long, conflicts_with = "controller_robot")]
    pub controller_mjcf: Option<PathBuf>,
    /// A robot profile (TOML), or `coman` for the built-in robot; floatsim builds the cabin
    /// around it (replaces a scene or mjcf of the config file).
    #[arg(long, conflicts_with = "mjcf")]
    pub robot: Option<PathBuf>,
    /// A robot profile for the controller's own model (model-mismatch studies).
    #[arg(long)]
    pub controller_robot: Option<PathBuf>,
    /// QP solver: auto (exact fast paths, clarabel when needed) or clarabel (every level).
    #[arg(long, value_enum)]
    pub solver: Option<Solver>,
    /// Self-collisions: physical (the links push each other; the default of run) or detect
    /// (reported, no force, as in the paper's Gazebo runs; reproduce's default for the paper's stacks).
    #[arg(long, value_enum)]
    pub self_collision: Option<SelfCollision>,
    /// SCA's safety distance d_s [m]: no pair of links comes closer.
    #[arg(long, allow_hyphen_values = true)]
    pub sca_safety_distance: Option<f64>,
    /// SCA's influence distance d_i [m]: pairs closer than this are constrained.
    #[arg(long, allow_hyphen_values = true)]
    pub sca_influence_distance: Option<f64>,
    /// SCA's gain ξ [1/s]: how fast a pair may close in on d_s.
    #[arg(long, allow_hyphen_values = true)]
    pub sca_gain: Option<f64>,
    /// Seed of the run's random disturbances (camera noise, frame drops).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Gaussian pixel noise of the camera, σ in intensity levels (0–255).
    #[arg(long, allow_hyphen_values = true)]
    pub camera_noise_sigma: Option<f64>,
    /// Fraction of camera pixels turned black or white (salt and pepper).
    #[arg(long, allow_hyphen_values = true)]
    pub camera_salt_pepper: Option<f64>,
    /// Gaussian blur of the camera image, σ [px].
    #[arg(long, allow_hyphen_values = true)]
    pub camera_blur: Option<f64>,
    /// Time from a frame to its features reaching the controller [s] (whole control periods).
    #[arg(long, allow_hyphen_values = true)]
    pub camera_latency: Option<f64>,
    /// Probability that a camera frame is lost.
    #[arg(long, allow_hyphen_values = true)]
    pub camera_drop_probability: Option<f64>,
    /// The base's twist at t = 0: vx vy vz [m/s, world] wx wy wz [rad/s, base frame].
    #[arg(long, num_args = 6, value_names = ["VX", "VY", "VZ", "WX", "WY", "WZ"], allow_negative_numbers = true)]
    pub initial_base_twist: Option<Vec<f64>>,
    /// Controller-model error: link masses of the arms, legs and torso scaled by these.
    #[arg(long, num_args = 3, value_names = ["ARMS", "LEGS", "TORSO"], allow_negative_numbers = true)]
    pub controller_mass_scale: Option<Vec<f64>>,
    /// Controller-model error: link inertias of the arms, legs and torso scaled by these.
    #[arg(long, num_args = 3, value_names = ["ARMS", "LEGS", "TORSO"], allow_negative_numbers = true)]
    pub controller_inertia_scale: Option<Vec<f64>>,
    /// Render quality of the camera.
    #[arg(long, value_enum)]
    pub render_quality: Option<RenderQuality>,
    /// Skip the image files (frames, animation, external views).
    #[arg(long)]
    pub no_images: bool,
}

/// An absolute path, so that a run directory's config.toml repeats the run from anywhere.
fn absolute(path: &Path) -> Result<PathBuf, OptionsError> {
    std::path::absolute(path).map_err(|source| OptionsError::Path {
        path: path.to_path_buf(),
        source,
    })
}

/// A config file as a scenario over the defaults (not yet checked), and the keys it sets; its
/// paths are made relative to the file.
pub fn read_config(p: &Path) -> Result<(Scenario, Vec<String>), OptionsError> {
    let text = crate::input::read_text(p, "config file", crate::input::CONFIG_BYTES)?;
    config_from_text(&text, p, p.parent().unwrap_or(Path::new("")))
}

/// A config's TOML `text` as a scenario over the defaults (not yet checked), and the keys it
/// sets; `origin` names it in messages (a file, or Python's keyword arguments) and its paths
/// are relative to `base`.
pub fn config_from_text(
    text: &str,
    origin: &Path,
    base: &Path,
) -> Result<(Scenario, Vec<String>), OptionsError> {
    let p = origin;
    let mut s = Scenario::from_toml(text).map_err(|message| OptionsError::Parse {
        path: p.to_path_buf(),
        message,
    })?;
    let keys: Vec<String> = toml::from_str::<toml::Table>(text)
        .map(|t| t.keys().cloned().collect())
        .unwrap_or_default();
    if let Some(message) = Scenario::conflict(&keys) {
        return Err(OptionsError::Conflict {
            path: p.to_path_buf(),
            message,
        });
    }
    // A config file's paths are relative to the file, as in Cargo.toml.
    resolve_paths(&mut s, base)?;
    Ok((s, keys))
}

/// Makes a scenario's file paths absolute, relative to `base` (the directory of the file that
/// gave them), so that its config.toml repeats the run from anywhere.
pub fn resolve_paths(s: &mut Scenario, base: &Path) -> Result<(), OptionsError> {
    let in_base = |p: &Path| absolute(&base.join(p));
    s.set_model(s.model().map_path(in_base)?);
    s.set_controller_model(
        s.controller_model()
            .map(|m| m.map_path(in_base))
            .transpose()?,
    );
    Ok(())
}

impl RunOptions {
    /// The scenario: the defaults, then the config file, then the flags; checked.
    pub fn scenario(&self) -> Result<Scenario, OptionsError> {
        self.scenario_and_file_keys().map(|(s, _)| s)
    }

    /// [`scenario`](Self::scenario), and the keys the config file set (for commands that refuse
    /// some of them).
    pub fn scenario_and_file_keys(&self) -> Result<(Scenario, Vec<String>), OptionsError> {
        let (mut s, keys) = match &self.config {
            Some(p) => read_config(p)?,
            None => (Scenario::default(), Vec::new()),
        };
        macro_rules! set {
            ($($f:ident),*) => { $( if let Some(v) = &self.$f { s.$f = v.clone(); } )* };
        }
        set!(
            stack,
            duration,
            yaw_target,
            control_rate,
            camera_rate,
            epsilon,
            vs_gain,
            vs_depth,
            posture_gain,
            max_joint_velocity,
            solver,
            sca_safety_distance,
            sca_influence_distance,
            sca_gain,
            seed,
            camera_noise_sigma,
            camera_salt_pepper,
            camera_blur,
            camera_latency,
            camera_drop_probability
        );
        if let Some(v) = &self.initial_base_twist {
            s.initial_base_twist = v
                .as_slice()
                .try_into()
                .map_err(|_| OptionsError::Flag("--initial-base-twist takes 6 numbers".into()))?;
        }
        for (flag, given, field) in [
            (
                "--controller-mass-scale",
                &self.controller_mass_scale,
                &mut s.controller_mass_scale,
            ),
            (
                "--controller-inertia-scale",
                &self.controller_inertia_scale,
                &mut s.controller_inertia_scale,
            ),
        ] {
            if let Some(v) = given {
                let [arms, legs, torso]: [f64; 3] = v.as_slice().try_into().map_err(|_| {
                    OptionsError::Flag(format!("{flag} takes 3 numbers: arms legs torso"))
                })?;
                *field = crate::config::scenario::GroupScale { arms, legs, torso };
            }
        }
        if let Some(p) = &self.goal_camera_pose {
            s.goal_camera_pose =
                Some(p.as_slice().try_into().map_err(|_| {
                    OptionsError::Flag("--goal-camera-pose takes 7 numbers".into())
                })?);
        }
        // A yaw target on the command line replaces the file's goal pose (its alternative).
        if self.yaw_target.is_some() {
            s.goal_camera_pose = None;
        }
        if self.log_rate.is_some() {
            s.log_rate = self.log_rate;
        }
        // The command line's model replaces the file's (its alternatives).
        if self.mjcf.is_some() || self.robot.is_some() {
            let m = ModelChoice::from_flags(self.mjcf.as_deref(), self.robot.as_deref());
            s.set_model(m.map_path(absolute)?);
        }
        if let Some(p) = &self.controller_mjcf {
            s.set_controller_model(Some(ModelChoice::Mjcf(absolute(p)?)));
        }
        if let Some(p) = &self.controller_robot {
            s.set_controller_model(Some(ModelChoice::robot(p).map_path(absolute)?));
        }
        // `coman` for the controller of the built-in COMAN is no model of its own.
        s.set_controller_model(s.controller_model());
        if self.self_collision.is_some() {
            s.self_collision = self.self_collision;
        }
        if let Some(q) = self.render_quality {
            s.render_quality_high = q == RenderQuality::High;
        }
        if self.no_images {
            s.images = false;
        }
        s.validate()?;
        Ok((s, keys))
    }
}

/// What each flag of [`RunOptions`] is when neither it nor the config file sets it, by the
/// flag's id (its field name), from [`Scenario::default`] — for `--help`, so that the help
/// cannot drift from the code. `run` is true for `floatsim run`, false for `reproduce`.
pub fn flag_defaults(run: bool) -> Vec<(String, String)> {
    let d = Scenario::default();
    let mut out: Vec<(String, String)> = toml::Table::try_from(&d)
        .expect("a Scenario always serializes")
        .into_iter()
        .map(|(k, v)| {
            let shown = match v {
                toml::Value::String(s) if s.contains(' ') => format!("\"{s}\""),
                toml::Value::String(s) => s,
                other => other.to_string(),
            };
            (k, shown)
        })
        .collect();
    out.push(("log_rate".into(), "the camera rate".into()));
    out.push((
        "self_collision".into(),
        if run {
            "physical".into()
        } else {
            "detect for the paper's four stacks, physical for the two with SCA".into()
        },
    ));
    out.push(("mjcf".into(), "the built-in cabin".into()));
    out.push((
        "render_quality".into(),
        if d.render_quality_high {
            "high"
        } else {
            "fast"
        }
        .into(),
    ));
    out.push(("controller_mjcf".into(), "the physics model".into()));
    out.push(("robot".into(), "coman (built in)".into()));
    out.push(("controller_robot".into(), "the physics robot".into()));
    if !run {
        out.retain(|(k, _)| k != "stack");
    }
    out
}
