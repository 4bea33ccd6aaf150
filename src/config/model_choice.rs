//! Which model a run simulates, or its controller uses: one choice among the built-in COMAN in
//! its cabin, an MJCF file and a robot profile. A config file writes it as one of the keys
//! `scene`, `mjcf` and `robot` (`controller_mjcf` and `controller_robot` for the controller's),
//! the command line as `--mjcf` or `--robot`; everything past the reading uses this type.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use crate::config::scenario::SceneChoice;
use crate::scene::compose::ComposeError;
use crate::scene::{SceneSource, PHYSICS_STEP};

/// The name that selects the built-in COMAN where a profile's path is expected
/// (`--robot coman`, `robot = "coman"`).
pub const BUILTIN_COMAN: &str = "coman";

/// The model of a run's physics or of its controller.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum ModelChoice {
    /// The built-in COMAN in the cabin; `None`: the cabin the stack implies (feet held when it
    /// holds them).
    Builtin(Option<SceneChoice>),
    /// An MJCF file.
    Mjcf(PathBuf),
    /// A robot profile (TOML): floatsim builds the cabin around its robot.
    Robot(PathBuf),
}

impl Default for ModelChoice {
    fn default() -> Self {
        ModelChoice::Builtin(None)
    }
}

impl ModelChoice {
    /// The value of `--robot` or of a `robot` key: a profile's path, or `coman`.
    pub fn robot(path: &Path) -> Self {
        if path.as_os_str() == BUILTIN_COMAN {
            ModelChoice::Builtin(None)
        } else {
            ModelChoice::Robot(path.to_path_buf())
        }
    }

    /// A command's `--robot` (first) or `--mjcf`; the built-in COMAN when neither is given.
    pub fn from_flags(mjcf: Option<&Path>, robot: Option<&Path>) -> Self {
        match (robot, mjcf) {
            (Some(r), _) => Self::robot(r),
            (None, Some(m)) => ModelChoice::Mjcf(m.to_path_buf()),
            (None, None) => ModelChoice::default(),
        }
    }

    /// Whether this is the built-in COMAN (in any of its cabins).
    pub fn is_builtin(&self) -> bool {
        matches!(self, ModelChoice::Builtin(_))
    }

    /// The file this choice reads, if any.
    pub fn path(&self) -> Option<&Path> {
        match self {
            ModelChoice::Builtin(_) => None,
            ModelChoice::Mjcf(p) | ModelChoice::Robot(p) => Some(p),
        }
    }

    /// The same choice with its file's path passed through `f` (made absolute, say).
    pub fn map_path<E>(self, f: impl FnOnce(&Path) -> Result<PathBuf, E>) -> Result<Self, E> {
        Ok(match self {
            ModelChoice::Builtin(s) => ModelChoice::Builtin(s),
            ModelChoice::Mjcf(p) => ModelChoice::Mjcf(f(&p)?),
            ModelChoice::Robot(p) => ModelChoice::Robot(f(&p)?),
        })
    }

    /// The scene to load; `feet_held` is whether the stack holds the feet (`CONT`), which picks
    /// the built-in cabin when none is chosen and the foot restraint of a profile's cabin.
    pub fn scene_source(&self, feet_held: bool) -> Result<SceneSource, ComposeError> {
        Ok(match self {
            ModelChoice::Builtin(Some(SceneChoice::Cabin)) => SceneSource::Cabin,
            ModelChoice::Builtin(Some(SceneChoice::CabinFeetHeld)) => SceneSource::CabinFeetHeld,
            ModelChoice::Builtin(Some(SceneChoice::CabinPatternBehind)) => {
                SceneSource::CabinPatternBehind
            }
            ModelChoice::Builtin(None) if feet_held => SceneSource::CabinFeetHeld,
            ModelChoice::Builtin(None) => SceneSource::Cabin,
            ModelChoice::Mjcf(p) => SceneSource::File(p.clone()),
            ModelChoice::Robot(p) => {
                let profile = crate::robot::profile::Profile::read(p)?;
                SceneSource::Composed(Arc::new(crate::scene::compose::compose(
                    &profile,
                    feet_held,
                    PHYSICS_STEP,
                )?))
            }
        })
    }

    /// In words, for a figure's label: "the built-in COMAN", "the model in P", "the robot of
    /// profile P".
    pub fn describe(&self) -> String {
        match self {
            ModelChoice::Builtin(_) => "the built-in COMAN".to_string(),
            ModelChoice::Mjcf(p) => format!("the model in {}", p.display()),
            ModelChoice::Robot(p) => format!("the robot of profile {}", p.display()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn coman_is_the_builtin_robot_and_any_other_name_a_profile() {
        assert_eq!(
            ModelChoice::robot(Path::new("coman")),
            ModelChoice::Builtin(None)
        );
        assert_eq!(
            ModelChoice::robot(Path::new("./coman")),
            ModelChoice::Robot("./coman".into())
        );
        assert_eq!(
            ModelChoice::from_flags(Some(Path::new("a.xml")), Some(Path::new("coman"))),
            ModelChoice::Builtin(None)
        );
        assert_eq!(
            ModelChoice::from_flags(Some(Path::new("a.xml")), None),
            ModelChoice::Mjcf("a.xml".into())
        );
    }
}
