//! Shared helpers of the integration tests.
#![allow(dead_code)]

use std::path::PathBuf;
use std::process::{Command, Output};
use std::sync::Arc;

use floatsim::mujoco::{Data, Model};
use floatsim::robot::coman::Coman;
use floatsim::scene::SceneSource;

/// The built-in cabin scene.
pub fn cabin() -> (Arc<Model>, Coman) {
    let model = SceneSource::Cabin.load().expect("the built-in scene loads");
    let robot = Coman::new(model.clone()).expect("the built-in scene has COMAN");
    (model, robot)
}

/// A physics state at the initial keyframe, after mj_forward.
pub fn initial_state(model: &Arc<Model>, robot: &Coman) -> Data {
    let mut d = Data::new(model.clone());
    d.reset_to_key(robot.initial_key).unwrap();
    d.forward();
    d
}

/// Runs the floatsim binary.
pub fn floatsim(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_floatsim"))
        .args(args)
        .output()
        .expect("the binary runs")
}

/// stderr as text.
pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// A fresh temporary directory.
pub fn tempdir() -> tempfile::TempDir {
    tempfile::tempdir().expect("a temporary directory")
}

/// Path to a file in the repository.
pub fn repo(path: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(path)
}
