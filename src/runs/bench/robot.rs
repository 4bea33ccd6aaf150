//! RobotTick: a robot profile's control tick with `SCA` against COMAN's, as a ratio measured
//! in one process (`floatsim bench --robot PROFILE`).

use std::path::{Path, PathBuf};

use serde::Serialize;

use crate::config::scenario::Scenario;
use crate::config::setup::{Setup, SetupError};
use crate::control::context::Observation;
use crate::control::tasks::visual_servo::FeatureMeasurement;
use crate::vision::pinhole::ImagePoint;

use super::{time, BenchError, Stats, SCA_STACK};

/// Rounds of alternating timings: each side keeps the round of its lowest median.
pub const ROUNDS: usize = 3;

/// The control tick of `(VS / P) << (CMC + JOINTS + SCA)` for a robot and for COMAN.
#[derive(Debug, Clone, Serialize)]
pub struct RobotTick {
    /// The robot profile timed.
    pub profile: PathBuf,
    /// Its velocity dimension `nv` (6 + joints).
    pub nv: usize,
    /// The profile's control tick [µs].
    pub robot: Stats,
    /// COMAN's control tick [µs].
    pub coman: Stats,
    /// The first median over the second.
    pub robot_over_coman: f64,
}

/// A run's first tick: the features where the camera sees the pattern at t = 0.
fn first_observation(setup: &Setup) -> Result<Observation, BenchError> {
    let g = &setup.goal;
    let mut points = [(ImagePoint { x: 0.0, y: 0.0 }, 0.0); 4];
    for (p, d) in points.iter_mut().zip(&g.dots_world) {
        *p = setup
            .camera
            .project(&g.world_from_optical_initial, d)
            .ok_or_else(|| {
                BenchError::Robot(format!(
                    "{}: the pattern is not in the camera's view at t = 0",
                    setup.scenario.stack
                ))
            })?;
    }
    Ok(Observation {
        features: Some(FeatureMeasurement {
            points: points.map(|p| p.0),
            depths: points.map(|p| p.1),
        }),
        ..Default::default()
    })
}

/// One side of the ratio: a controller and its first observation.
struct Side {
    setup: Setup,
    observation: Observation,
}

impl Side {
    fn new(robot: Option<&Path>) -> Result<Self, BenchError> {
        let setup = Setup::new(Scenario {
            stack: SCA_STACK.into(),
            robot: robot.map(Path::to_path_buf),
            ..Scenario::default()
        })
        .map_err(|e: SetupError| match robot {
            Some(p) => BenchError::Robot(format!("robot profile {}: {e}", p.display())),
            None => BenchError::Setup(e),
        })?;
        let observation = first_observation(&setup)?;
        Ok(Side { setup, observation })
    }

    fn tick(&mut self) -> f64 {
        self.setup
            .controller
            .step(&self.observation)
            .map(|c| c.qdot[0])
            .unwrap_or(f64::NAN)
    }
}

/// Times `profile`'s control tick with `SCA` and COMAN's, `samples` ticks each per round,
/// alternating for [`ROUNDS`] rounds.
pub fn measure(profile: &Path, samples: usize) -> Result<RobotTick, BenchError> {
    let mut robot = Side::new(Some(profile))?;
    let mut coman = Side::new(None)?;
    let nv = robot.setup.physics_model.nv();
    let (mut best_robot, mut best_coman): (Option<Stats>, Option<Stats>) = (None, None);
    let keep = |best: &mut Option<Stats>, s: Stats| {
        if best.as_ref().is_none_or(|b| s.median_us < b.median_us) {
            *best = Some(s);
        }
    };
    for _ in 0..ROUNDS {
        keep(&mut best_robot, time(samples, || robot.tick()));
        keep(&mut best_coman, time(samples, || coman.tick()));
    }
    let (robot, coman) = match (best_robot, best_coman) {
        (Some(r), Some(c)) => (r, c),
        _ => return Err(BenchError::Robot("no rounds were timed".into())),
    };
    Ok(RobotTick {
        profile: profile.to_path_buf(),
        nv,
        robot_over_coman: robot.median_us / coman.median_us,
        robot,
        coman,
    })
}
