//! Preflight: every run of a sweep built as its run will build it ([`Setup::new`]: the stack,
//! the scene or robot profile, both models, the task tables, the rates, the goal), when the spec
//! is expanded and before anything is written, so that a run that cannot start is refused now
//! rather than hours later on a cluster, after the runs before it.
//!
//! Building a setup loads models; a sweep of 100 000 runs cannot afford one each. Runs whose
//! configs differ only in [`PER_RUN`] keys share one: those keys reach the setup only as
//! numbers that [`Scenario::validate`] checks whole (every planned run passed it), or as the
//! rates and the goal, which are checked for each run against the shared setup's model and
//! initial state, exactly as [`Setup::new`] checks them.

use std::collections::HashMap;

use crate::config::clock::Clock;
use crate::config::goal::{goal, GoalSpec};
use crate::config::scenario::Scenario;
use crate::config::setup::{Setup, SetupError};
use crate::sweep::spec::{describe, PlannedRun};

/// The run keys that do not change how a run's setup is built, only numbers checked by
/// [`Scenario::validate`] or, per run, by [`check_against`] (the rates and the goal).
pub const PER_RUN: &[&str] = &[
    "seed",
    "duration",
    "images",
    "render_quality_high",
    "solver",
    "yaw_target",
    "goal_camera_pose",
    "camera_rate",
    "log_rate",
    "camera_noise_sigma",
    "camera_salt_pepper",
    "camera_blur",
    "camera_drop_probability",
    "camera_latency",
    "initial_base_twist",
    "vs_gain",
    "vs_weight",
    "posture_gain",
    "posture_weight_base",
    "posture_weight_torso_yaw",
    "posture_weight_joints",
];

/// The class of run `r`: its swept values of keys not in [`PER_RUN`]. The runs of one spec
/// share its base, so runs of one class differ only in [`PER_RUN`] keys.
fn class_of(r: &PlannedRun) -> Vec<&(String, toml::Value)> {
    r.params
        .iter()
        .filter(|(k, _)| !PER_RUN.contains(&k.as_str()))
        .collect()
}

/// What [`Setup::new`] checks of the [`PER_RUN`] keys of `s` beyond [`Scenario::validate`],
/// on `setup` (a run of the same class): its rates on the model's timestep, and its goal
/// (the pattern in view at the goal pose) from the initial state.
fn check_against(setup: &Setup, s: &Scenario) -> Result<(), SetupError> {
    Clock::new(
        setup.physics_model.timestep(),
        s.control_rate,
        s.camera_rate,
        s.log_rate.unwrap_or(s.camera_rate),
    )?;
    goal(&setup.physics, &setup.robot, &setup.camera, GoalSpec::of(s))?;
    Ok(())
}

/// Builds every run of `runs` as its run will, one setup per class of runs (see the module);
/// the first run that cannot start is named, by its index and swept values, with the reason
/// `floatsim run` would give.
pub fn check(runs: &[PlannedRun]) -> Result<(), String> {
    let mut setups: HashMap<String, Setup> = HashMap::new();
    let mut key = String::new();
    for r in runs {
        let named = |e: SetupError| format!("run {} ({}): {e}", r.index, describe(&r.params));
        key.clear();
        for (k, v) in class_of(r) {
            key.push_str(&format!("{k}={v}\n"));
        }
        match setups.get(&key) {
            Some(setup) => check_against(setup, &r.scenario).map_err(named)?,
            None => {
                let setup = Setup::new(r.scenario.clone()).map_err(named)?;
                setups.insert(key.clone(), setup);
            }
        }
    }
    Ok(())
}
