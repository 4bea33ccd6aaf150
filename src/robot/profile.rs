//! A robot profile (TOML): which file holds the robot and what its parts are called, so that any
//! floating humanoid in MJCF or URDF runs every stack without its file being edited.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

/// Why a profile cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum ProfileError {
    /// Reading it.
    #[error(transparent)]
    Input(#[from] crate::input::InputError),
    /// Its TOML (with line and column) or a key.
    #[error("robot profile '{}': {message}", path.display())]
    Invalid {
        /// The profile.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
}

/// The on-board camera: one of the model, or one floatsim mounts on a body.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum CameraSpec {
    /// A camera of the model, by name.
    Named(String),
    /// A camera on `body` at `pos` [m] and `quat` (w x y z), MuJoCo's camera convention (looks
    /// along its −z, y up), with a vertical field of view `fovy` [deg].
    Mounted {
        /// The body it rides on.
        body: String,
        /// Position in the body's frame [m].
        pos: [f64; 3],
        /// Orientation in the body's frame (w x y z).
        #[serde(default = "identity")]
        quat: [f64; 4],
        /// Vertical field of view [deg].
        #[serde(default = "default_fovy")]
        fovy: f64,
    },
}

fn identity() -> [f64; 4] {
    [1.0, 0.0, 0.0, 0.0]
}

fn default_fovy() -> f64 {
    45.0
}

/// The initial posture: a keyframe of the model, or joint angles (missing joints stay at the
/// model's `qpos0`, each hinge's `ref`, 0 unless the file sets one).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum PostureSpec {
    /// A keyframe name.
    Key(String),
    /// Joint name → angle [rad].
    Angles(BTreeMap<String, f64>),
}

/// Position-servo gains.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Gains {
    /// Stiffness [N·m/rad].
    pub kp: f64,
    /// Damping [N·m·s/rad].
    pub kv: f64,
}

/// The servos floatsim drives: gains for all joints, and per joint where given.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ServoSpec {
    /// Stiffness of every servo [N·m/rad].
    pub kp: f64,
    /// Damping of every servo [N·m·s/rad].
    pub kv: f64,
    /// Joint name → its own gains.
    #[serde(default)]
    pub joints: BTreeMap<String, Gains>,
}

impl ServoSpec {
    /// The gains of `joint`.
    pub fn gains(&self, joint: &str) -> Gains {
        self.joints.get(joint).copied().unwrap_or(Gains {
            kp: self.kp,
            kv: self.kv,
        })
    }
}

/// Where the four-dot pattern goes, if not where floatsim puts it.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PatternSpec {
    /// Distance from the camera [m] (default 2).
    pub distance: Option<f64>,
    /// Side of the dots' square [m] (default: 0.3 m scaled to the camera's field of view, so
    /// that it covers the share of the image it covers for COMAN).
    pub size: Option<f64>,
    /// An explicit placement instead: the pattern's centre in the cabin [m]…
    pub pos: Option<[f64; 3]>,
    /// …and its x and y axes (x right and y up as the camera sees it; MuJoCo's `xyaxes`).
    pub xyaxes: Option<[f64; 6]>,
}

/// A robot profile, as written.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Profile {
    /// The MJCF or URDF of the robot alone (relative to the profile).
    pub model: PathBuf,
    /// The floating base body.
    pub base_body: String,
    /// The on-board camera.
    pub camera: CameraSpec,
    /// The initial posture (default: the model's rest configuration, `qpos0`).
    #[serde(default)]
    pub posture: Option<PostureSpec>,
    /// The controlled hinges (default: every hinge).
    #[serde(default)]
    pub joints: Option<Vec<String>>,
    /// Bodies that `CONT` holds.
    #[serde(default)]
    pub feet: Vec<String>,
    /// The joint whose |angle| / limit the report tracks.
    #[serde(default)]
    pub reported_joint: Option<String>,
    /// The position servos.
    pub servo: ServoSpec,
    /// The pattern's placement.
    #[serde(default)]
    pub pattern: PatternSpec,
    /// Where `package://NAME/…` paths point: NAME → its directory (relative to the profile),
    /// tried before `ROS_PACKAGE_PATH`.
    #[serde(default)]
    pub packages: BTreeMap<String, PathBuf>,
    /// The profile's own path (set when read; relative paths are relative to its directory).
    #[serde(skip)]
    pub path: PathBuf,
}

impl Profile {
    /// Reads and checks `path`.
    pub fn read(path: &Path) -> Result<Self, ProfileError> {
        let text = crate::input::read_text(path, "robot profile", crate::input::CONFIG_BYTES)?;
        let invalid = |message: String| ProfileError::Invalid {
            path: path.to_path_buf(),
            message,
        };
        let mut p: Profile = toml::from_str(&text).map_err(|e| invalid(e.to_string()))?;
        p.path = path.to_path_buf();
        let positive = |v: f64| v.is_finite() && v > 0.0;
        for (joint, g) in std::iter::once((
            "all joints",
            Gains {
                kp: p.servo.kp,
                kv: p.servo.kv,
            },
        ))
        .chain(p.servo.joints.iter().map(|(k, g)| (k.as_str(), *g)))
        {
            if !(positive(g.kp) && g.kv.is_finite() && g.kv >= 0.0 && g.kp <= 1e6 && g.kv <= 1e5) {
                return Err(invalid(format!(
                    "[servo] of {joint}: kp = {} and kv = {} must be 0 < kp ≤ 1e6 [N·m/rad] and 0 ≤ kv ≤ 1e5 [N·m·s/rad]",
                    g.kp, g.kv
                )));
            }
        }
        if let CameraSpec::Mounted {
            fovy, quat, pos, ..
        } = &p.camera
        {
            if !(fovy.is_finite() && *fovy > 1.0 && *fovy < 170.0) {
                return Err(invalid(format!(
                    "[camera] fovy = {fovy}: a field of view between 1 and 170 degrees"
                )));
            }
            let n = quat.iter().map(|q| q * q).sum::<f64>().sqrt();
            if !(n.is_finite() && n > 1e-6) || pos.iter().any(|v| !v.is_finite() || v.abs() > 10.0)
            {
                return Err(invalid(
                    "[camera] needs a finite pos (|x| ≤ 10 m) and a non-zero quat (w x y z)".into(),
                ));
            }
        }
        if let Some(PostureSpec::Angles(a)) = &p.posture {
            if let Some((j, v)) = a.iter().find(|(_, v)| !v.is_finite() || v.abs() > 10.0) {
                return Err(invalid(format!(
                    "[posture] {j} = {v}: an angle within ±10 rad"
                )));
            }
        }
        check_feet(&p).map_err(invalid)?;
        if p.pattern.pos.is_some() != p.pattern.xyaxes.is_some() {
            return Err(invalid(
                "[pattern] pos and xyaxes go together: give both or neither".into(),
            ));
        }
        if let (Some(pos), Some(axes)) = (p.pattern.pos, p.pattern.xyaxes) {
            let x = nalgebra::Vector3::new(axes[0], axes[1], axes[2]);
            let y = nalgebra::Vector3::new(axes[3], axes[4], axes[5]);
            if pos.iter().chain(&axes).any(|v| !v.is_finite())
                || x.norm() < 1e-6
                || x.cross(&y).norm() < 1e-6 * x.norm() * y.norm().max(1e-12)
            {
                return Err(invalid(
                    "[pattern] pos must be finite and xyaxes two non-parallel, non-zero vectors"
                        .into(),
                ));
            }
        }
        for (key, v) in [("distance", p.pattern.distance), ("size", p.pattern.size)] {
            if let Some(v) = v {
                if !(v.is_finite() && v > 0.05 && v < 10.0) {
                    return Err(invalid(format!(
                        "[pattern] {key} = {v}: between 0.05 and 10 m"
                    )));
                }
            }
        }
        Ok(p)
    }

    /// Checks the profile against its robot `model` (the robot alone, its hinges `hinges` in
    /// model order) and the posture's `angles`: every `[servo.joints]` entry names a hinge (its
    /// gains would be dropped otherwise), every foot is a body of the robot, and every angle of
    /// the posture lies within its hinge's range (the run would start where the robot cannot be).
    /// Returns the angles, checked.
    pub fn check_against<'a>(
        &self,
        model: &crate::mujoco::Model,
        hinges: &[String],
        angles: &'a [(String, f64)],
    ) -> Result<&'a [(String, f64)], ProfileError> {
        let invalid = |message: String| ProfileError::Invalid {
            path: self.path.clone(),
            message,
        };
        if let Some(j) = self.servo.joints.keys().find(|j| !hinges.contains(j)) {
            return Err(invalid(format!(
                "[servo.joints] {j}: not a hinge of the model, so its gains would drive nothing (hinges: {})",
                hinges.join(", ")
            )));
        }
        let base = model
            .body(&self.base_body)
            .map_err(|e| invalid(e.to_string()))?;
        for f in &self.feet {
            let on_robot = model.body(f).is_ok_and(|b| model.body_root(b) == base);
            if !on_robot {
                return Err(invalid(format!(
                    "feet: '{f}' is not a body of the robot (under base_body '{}')",
                    self.base_body
                )));
            }
        }
        for (joint, angle) in angles {
            let Some((lo, hi)) = model.joint(joint).ok().and_then(|j| model.joint_range(j)) else {
                continue;
            };
            if !(lo..=hi).contains(angle) {
                let table = match &self.posture {
                    Some(PostureSpec::Key(k)) => format!("[posture] keyframe '{k}': {joint}"),
                    _ => format!("[posture] {joint}"),
                };
                return Err(invalid(format!(
                    "{table} = {angle}: outside the joint's range [{lo}, {hi}] rad, so the run would start where the robot cannot be"
                )));
            }
        }
        Ok(angles)
    }

    /// The model file, resolved against the profile's directory.
    pub fn model_path(&self) -> PathBuf {
        if self.model.is_absolute() {
            self.model.clone()
        } else {
            self.path
                .parent()
                .unwrap_or(Path::new("."))
                .join(&self.model)
        }
    }

    /// Where `package://` paths point: the profile's table (relative to the profile), then
    /// `ROS_PACKAGE_PATH`.
    pub fn package_dirs(&self) -> crate::input::mesh_uri::PackageDirs {
        let dir = self.path.parent().unwrap_or(Path::new("."));
        crate::input::mesh_uri::PackageDirs::with_environment(
            self.packages
                .iter()
                .map(|(k, v)| (k.clone(), dir.join(v)))
                .collect(),
        )
    }

    /// Whether the model is a URDF (by its extension).
    pub fn is_urdf(&self) -> bool {
        self.model
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("urdf"))
    }
}

/// The feet are distinct bodies, none of them the base (a weld on the base would hold the
/// whole robot, not its feet).
fn check_feet(p: &Profile) -> Result<(), String> {
    for (i, f) in p.feet.iter().enumerate() {
        if *f == p.base_body {
            return Err(format!(
                "feet: '{f}' is base_body: CONT would weld the floating base to the cabin; list the bodies of the feet"
            ));
        }
        if p.feet[..i].contains(f) {
            return Err(format!(
                "feet: '{f}' is listed twice: each foot is a body of its own"
            ));
        }
    }
    Ok(())
}
