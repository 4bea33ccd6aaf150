//! The cabin scene: the MJCF files built into the binary (MuJoCo's VFS) or a user's file on disk.

use std::path::PathBuf;
use std::sync::Arc;

use crate::mujoco::{BodyId, GeomId, Model, MujocoError};

pub mod cabin;
pub mod compose;
pub mod contact_probe;
pub mod meshes;
pub mod pattern;
pub mod servo;
pub mod urdf_options;
pub mod xml;

/// The physics step of a scene floatsim builds around a profile's robot [s] (the built-in
/// scenes' too).
pub const PHYSICS_STEP: f64 = 0.001;

/// The built-in files, by the names their `<include>`s use.
const BUILTIN: &[(&str, &str)] = &[
    (
        "space_vehicle.xml",
        include_str!("../../mjcf/space_vehicle.xml"),
    ),
    (
        "space_vehicle_feet_held.xml",
        include_str!("../../mjcf/space_vehicle_feet_held.xml"),
    ),
    ("coman.xml", include_str!("../../mjcf/coman.xml")),
    (
        "coman_servos.xml",
        include_str!("../../mjcf/coman_servos.xml"),
    ),
    (
        "coman_servos_feet_held.xml",
        include_str!("../../mjcf/coman_servos_feet_held.xml"),
    ),
    (
        "initial_posture.xml",
        include_str!("../../mjcf/initial_posture.xml"),
    ),
    ("cabin.xml", include_str!("../../mjcf/cabin.xml")),
];

/// The built-in MJCF files (name, contents), e.g. to load a variant of them from memory.
pub fn builtin_files() -> &'static [(&'static str, &'static str)] {
    BUILTIN
}

/// How robot links that touch each other behave.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize, clap::ValueEnum,
)]
#[serde(rename_all = "lowercase")]
pub enum SelfCollision {
    /// Detected and reported, no force (the built-in model's setting, as in the paper's Gazebo runs).
    Detect,
    /// Detected, reported, and the links push each other.
    Physical,
}

impl SelfCollision {
    /// The name in configs and reports: `detect` or `physical`.
    pub fn name(self) -> &'static str {
        match self {
            SelfCollision::Detect => "detect",
            SelfCollision::Physical => "physical",
        }
    }
}

/// The offscreen buffer of a run's renderer [px]: the camera image, twice for supersampling.
pub const OFFSCREEN: (usize, usize) = (
    2 * crate::vision::pinhole::IMAGE_SIZE.0,
    2 * crate::vision::pinhole::IMAGE_SIZE.1,
);

/// Why a scene cannot be loaded.
#[derive(Debug, thiserror::Error)]
pub enum SceneError {
    /// A file of the scene is beyond its budget (before MuJoCo reads it).
    #[error(transparent)]
    Budget(#[from] crate::input::mjcf::BudgetError),
    /// MuJoCo refused it, or a name or value in it.
    #[error(transparent)]
    Model(#[from] MujocoError),
    /// MuJoCo warned while loading it.
    #[error("'{file}': MuJoCo warns: {warning}")]
    Warning {
        /// The scene.
        file: String,
        /// MuJoCo's text.
        warning: String,
    },
    /// A number of the model is not finite or out of its range.
    #[error("'{file}': {what}")]
    OutOfRange {
        /// The scene.
        file: String,
        /// Which element and field, with its values.
        what: String,
    },
}

/// A gap larger than any penetration: contacts are listed but never active.
const DETECT_ONLY_GAP: f64 = 10.0;

/// Which scene to load.
#[derive(Debug, Clone, PartialEq, Default)]
pub enum SceneSource {
    /// The built-in cabin with the robot floating free.
    #[default]
    Cabin,
    /// The built-in cabin with the feet held by a foot restraint (for `S_VS-CONT`).
    CabinFeetHeld,
    /// The built-in cabin with the pattern turned to the wall behind the robot.
    CabinPatternBehind,
    /// An MJCF file on disk.
    File(PathBuf),
    /// A scene floatsim built around a profile's robot.
    Composed(Arc<compose::ComposedScene>),
}

impl SceneSource {
    /// Loads the model.
    pub fn load(&self) -> Result<Arc<Model>, SceneError> {
        self.load_with(None)
    }

    /// Loads the model, setting how the robot's links collide with each other (None: as the MJCF says).
    pub fn load_with(
        &self,
        self_collision: Option<SelfCollision>,
    ) -> Result<Arc<Model>, SceneError> {
        Ok(Arc::new(self.load_owned(self_collision)?))
    }

    /// As [`load_with`](Self::load_with), not yet shared (so it can still be adjusted), with
    /// the offscreen buffer floatsim needs for its camera and external views.
    pub fn load_owned(&self, self_collision: Option<SelfCollision>) -> Result<Model, SceneError> {
        self.load_sized(self_collision, OFFSCREEN)
    }

    /// As [`load_owned`](Self::load_owned), with an offscreen buffer of `offscreen` [px]
    /// (whatever the file's `<visual><global offwidth offheight>` asks). A file on disk is
    /// checked against its budget before MuJoCo reads it, and its numbers after.
    pub fn load_sized(
        &self,
        self_collision: Option<SelfCollision>,
        offscreen: (usize, usize),
    ) -> Result<Model, SceneError> {
        // Only this load's warnings count below.
        crate::mujoco::take_warnings();
        let mut model = match self {
            SceneSource::Cabin => Model::from_memory("space_vehicle.xml", BUILTIN)?,
            SceneSource::CabinFeetHeld => {
                Model::from_memory("space_vehicle_feet_held.xml", BUILTIN)?
            }
            SceneSource::CabinPatternBehind => {
                let cabin = cabin::pattern_behind();
                let files: Vec<(&str, &str)> = BUILTIN
                    .iter()
                    .map(|&(n, t)| {
                        if n == "cabin.xml" {
                            (n, cabin.as_str())
                        } else {
                            (n, t)
                        }
                    })
                    .collect();
                Model::from_memory("space_vehicle.xml", &files)?
            }
            SceneSource::File(p) => {
                crate::input::mjcf::check(p)?;
                Model::from_xml_file(p)?
            }
            SceneSource::Composed(scene) => scene.load()?,
        };
        // A warning while loading is a defect of the file (MuJoCo goes on regardless).
        if let Some(warning) = crate::mujoco::take_warnings().into_iter().next() {
            return Err(SceneError::Warning {
                file: self.describe(),
                warning,
            });
        }
        if let Some(what) = model.first_out_of_range() {
            return Err(SceneError::OutOfRange {
                file: self.describe(),
                what,
            });
        }
        model.set_offscreen_size(offscreen.0, offscreen.1);
        if let Some(mode) = self_collision {
            let gap = if mode == SelfCollision::Physical {
                0.0
            } else {
                DETECT_ONLY_GAP
            };
            let base: BodyId = model.body(&self.robot_names().base)?;
            for g in 0..model.ngeom() {
                let geom: GeomId = model.checked(g)?;
                // Only the robot's own geoms: the cabin is never touched.
                if model.geom_collides(geom) && model.body_root(model.geom_body(geom)) == base {
                    model.set_geom_gap(geom, gap)?;
                }
            }
        }
        Ok(model)
    }

    /// The names of the robot's parts in it.
    pub fn robot_names(&self) -> crate::robot::parts::RobotNames {
        match self {
            SceneSource::Composed(scene) => scene.names.clone(),
            _ => crate::robot::coman::names(),
        }
    }

    /// How a user would name it.
    pub fn describe(&self) -> String {
        match self {
            SceneSource::Composed(scene) => format!(
                "the scene floatsim built around the robot of '{}'",
                scene.profile.display()
            ),
            SceneSource::Cabin => "built-in mjcf/space_vehicle.xml".into(),
            SceneSource::CabinFeetHeld => "built-in mjcf/space_vehicle_feet_held.xml".into(),
            SceneSource::CabinPatternBehind => {
                "built-in mjcf/space_vehicle.xml, the pattern on the wall behind the robot".into()
            }
            SceneSource::File(p) => p.display().to_string(),
        }
    }
}

/// Whether any of the model's contacts can exert force: false when every colliding geom's gap is
/// at least [`DETECT_ONLY_GAP`] (contacts are only reported), or collision detection is off.
pub fn contacts_can_push(model: &Model) -> bool {
    model.contacts_enabled()
        && (0..model.ngeom()).any(|g| {
            let geom: GeomId = model.checked(g).expect("index below ngeom");
            model.geom_collides(geom) && model.geom_gap(geom) < DETECT_ONLY_GAP
        })
}
