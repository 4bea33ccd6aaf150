//! Shared helpers of the integration tests.
#![allow(dead_code)]

use std::path::PathBuf;
use std::process::{Command, Output};
use std::sync::Arc;

use floatsim::mujoco::{Data, Model};
use floatsim::robot::parts::Robot;
use floatsim::scene::SceneSource;

/// The built-in cabin scene.
pub fn cabin() -> (Arc<Model>, Robot) {
    let model = SceneSource::Cabin.load().expect("the built-in scene loads");
    let robot = Robot::coman(model.clone()).expect("the built-in scene has COMAN");
    (model, robot)
}

/// A physics state at the initial keyframe, after mj_forward.
pub fn initial_state(model: &Arc<Model>, robot: &Robot) -> Data {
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

/// stdout as text.
pub fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// The exit status, or a panic naming the signal that ended the process.
pub fn exit_code(o: &Output) -> i32 {
    o.status
        .code()
        .unwrap_or_else(|| panic!("ended by a signal: {:?}\n{}", o.status, stderr(o)))
}

/// A copy of the built-in MJCF files (mjcf/*.xml) in `dir`, to edit; returns the copy of
/// `space_vehicle.xml`.
pub fn scene_copy(dir: &std::path::Path) -> PathBuf {
    std::fs::create_dir_all(dir).expect("a directory for the copy");
    for entry in std::fs::read_dir(repo("mjcf")).expect("mjcf/ is readable") {
        let path = entry.expect("a directory entry").path();
        if path.extension().is_some_and(|e| e == "xml") {
            std::fs::copy(&path, dir.join(path.file_name().expect("a file name")))
                .expect("the MJCF file copies");
        }
    }
    dir.join("space_vehicle.xml")
}

/// Replaces the only occurrence of `from` in the file by `to` (panics if it is not exactly once).
pub fn edit(path: &std::path::Path, from: &str, to: &str) {
    let text = std::fs::read_to_string(path).expect("the file to edit is readable");
    assert_eq!(
        text.matches(from).count(),
        1,
        "'{from}' should occur once in {}",
        path.display()
    );
    std::fs::write(path, text.replacen(from, to, 1)).expect("the edited file is writable");
}

/// `summary.json` of a run directory, parsed.
pub fn summary(dir: &std::path::Path) -> serde_json::Value {
    let path = dir.join("summary.json");
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{} is not JSON: {e}", path.display()))
}

/// `timeseries.csv` of a run directory: the header's names and the rows, each checked to
/// have as many fields as the header and a numeric time in its first field.
pub fn timeseries(dir: &std::path::Path) -> (Vec<String>, Vec<Vec<String>>) {
    let path = dir.join("timeseries.csv");
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    assert!(
        text.ends_with('\n'),
        "{} does not end with a newline",
        path.display()
    );
    let mut lines = text.lines();
    let header: Vec<String> = lines
        .next()
        .expect("a header line")
        .split(',')
        .map(String::from)
        .collect();
    let rows: Vec<Vec<String>> = lines
        .map(|l| l.split(',').map(String::from).collect())
        .collect();
    for (i, row) in rows.iter().enumerate() {
        assert_eq!(
            row.len(),
            header.len(),
            "row {i} of {} has {} fields, the header {}",
            path.display(),
            row.len(),
            header.len()
        );
        row[0]
            .parse::<f64>()
            .unwrap_or_else(|e| panic!("row {i}: time '{}' is not a number: {e}", row[0]));
    }
    (header, rows)
}

/// The names of the files in a directory, sorted.
pub fn file_names(dir: &std::path::Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| {
            e.expect("a directory entry")
                .file_name()
                .to_string_lossy()
                .into_owned()
        })
        .collect();
    names.sort();
    names
}

/// Runs the floatsim binary in the working directory `cwd`.
pub fn floatsim_in(cwd: &std::path::Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_floatsim"))
        .current_dir(cwd)
        .args(args)
        .output()
        .expect("the binary runs")
}

/// An image of `w × h` with the given green discs (centre u, v and radius [px]) on grey noise.
pub fn green_dots(w: u32, h: u32, seed: u8, discs: &[(f64, f64, f64)]) -> image::RgbImage {
    image::RgbImage::from_fn(w, h, |x, y| {
        let (u, v) = (f64::from(x), f64::from(y));
        if discs
            .iter()
            .any(|&(cu, cv, r)| (u - cu).powi(2) + (v - cv).powi(2) <= r * r)
        {
            image::Rgb([25, 204, 25])
        } else {
            let g = 150u8.wrapping_add(((x * 31 + y * 17) as u8) ^ seed) / 2;
            image::Rgb([g, g, g])
        }
    })
}

/// The default scenario's setup (images off), its controller's model, robot and initial
/// posture: what the loop searches of a reorientation start from.
pub fn controller_at_rest() -> (floatsim::config::setup::Setup, Arc<Model>, Robot, Vec<f64>) {
    let setup = floatsim::config::setup::Setup::new(floatsim::config::scenario::Scenario {
        images: false,
        ..Default::default()
    })
    .expect("the default scenario sets up");
    let model = setup.controller.model().clone();
    let robot = Robot::new(model.clone(), &setup.robot.names).expect("COMAN's names");
    let q0 = setup.controller.configuration().qpos().to_vec();
    (setup, model, robot, q0)
}

/// The guide's loop limits on the default reorientation settings of `setup` (its joint speed at
/// the allowed fraction of the limit, the largest amplitude, the SCA safety distance).
pub fn default_loop_limits(
    setup: &floatsim::config::setup::Setup,
) -> floatsim::reorient::fourier::Limits {
    let settings = floatsim::config::scenario::ReorientSettings::default();
    floatsim::reorient::fourier::Limits {
        speed: setup.scenario.max_joint_velocity * settings.speed_fraction,
        max_amplitude: settings.max_amplitude,
        safety_distance: setup.scenario.sca_safety_distance,
    }
}
