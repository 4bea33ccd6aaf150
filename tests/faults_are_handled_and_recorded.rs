//! Faults during a run are handled and recorded: lost features drop VS and come back, a failed
//! QP level holds still for that tick (a QP failing at every tick is an error), and physics
//! trouble stops the run with complete files.

mod common;

use std::path::Path;

use floatsim::config::scenario::Scenario;
use floatsim::config::setup::Setup;
use floatsim::control::context::Observation;
use floatsim::control::error::ControlError;

fn column(header: &[String], name: &str) -> usize {
    header
        .iter()
        .position(|h| h == name)
        .unwrap_or_else(|| panic!("no column {name}"))
}

/// The run directory holds complete files and no temporary ones.
fn assert_complete_files(dir: &Path) {
    let names = common::file_names(dir);
    for f in [
        "config.toml",
        "summary.json",
        "timeseries.csv",
        "timeseries.md",
        "timing.json",
    ] {
        assert!(names.iter().any(|n| n == f), "{f} missing: {names:?}");
    }
    assert!(
        !names.iter().any(|n| n.starts_with('.')),
        "temporary files left: {names:?}"
    );
    common::timeseries(dir);
    common::summary(dir);
}

#[test]
fn features_lost_mid_run_drop_vs_and_servoing_resumes_when_they_are_back() {
    // λ_VS = 20/s with a 10 Hz camera overshoots: the pattern leaves the view at 0.6 s and is
    // back at 1.7 s (the robot swings through its goal).
    let tmp = common::tempdir();
    let out = tmp.path().join("run");
    let o = common::floatsim(&[
        "run",
        "--vs-gain",
        "20",
        "--duration",
        "2",
        "--no-images",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(common::exit_code(&o), 0, "{}", common::stderr(&o));
    let s = common::summary(&out);
    let lost = s["features_lost_ticks"].as_u64().unwrap();
    let events = s["events"].as_array().unwrap();
    let first = events[0]["time_s"].as_f64().unwrap();
    let last = events.last().unwrap();
    let back = match last["what"].as_str().unwrap() {
        w if w.starts_with("features back") => format!(
            ", in view again from {:.1} s",
            last["time_s"].as_f64().unwrap()
        ),
        _ => String::new(),
    };
    let result = common::stdout(&o);
    let result = result.lines().nth(1).unwrap_or_default();
    assert!(
        result.contains(&format!(
            "⚠ features lost for {lost} control ticks, the first at {first:.1} s{back} (VS dropped while lost)"
        )) && !result.contains("QP failed"),
        "the result line names the lost features and when: {result}"
    );
    let what = |i: usize| events[i]["what"].as_str().unwrap().to_string();
    let time = |i: usize| events[i]["time_s"].as_f64().unwrap();
    assert!(events.len() >= 2, "{events:?}");
    assert!(
        what(0).starts_with("features lost: ") && what(0).ends_with(" blobs in view; VS dropped"),
        "{}",
        what(0)
    );
    assert_ne!(what(0), "features lost: 4 blobs in view; VS dropped");
    assert_eq!(what(1), "features back: visual servoing resumes");
    assert!(0.0 < time(0) && time(0) < time(1) && time(1) < 2.0);
    // The count is the control ticks (1 kHz) between each loss and its return.
    let mut ticks = 0.0;
    for pair in events.chunks(2) {
        let end = pair.get(1).map_or(2.0, |e| e["time_s"].as_f64().unwrap());
        ticks += (end - pair[0]["time_s"].as_f64().unwrap()) * 1000.0;
    }
    assert_eq!(lost, ticks.round() as u64);
    assert_eq!(s["qp_failures"], 0);
    assert_eq!(s["stopped_early"], serde_json::Value::Null);
    assert_eq!(s["sim_time_s"], 2.0);

    // While lost: no visual error, and the rest of the stack (P) still moves the robot.
    let (header, rows) = common::timeseries(&out);
    let (t, flag, err) = (
        column(&header, "time_s"),
        column(&header, "features_lost"),
        column(&header, "visual_error_px"),
    );
    let joint = column(&header, "commanded_WaistYaw_rad");
    let lost_rows: Vec<&Vec<String>> = rows.iter().filter(|r| r[flag] == "1").collect();
    assert!(lost_rows.len() >= 2);
    // Each lost row lies within a streak, from its "lost" event to its "back" event.
    let streaks: Vec<(f64, f64)> = events
        .chunks(2)
        .map(|p| {
            (
                p[0]["time_s"].as_f64().unwrap(),
                p.get(1)
                    .map_or(f64::INFINITY, |e| e["time_s"].as_f64().unwrap()),
            )
        })
        .collect();
    for r in &lost_rows {
        let t: f64 = r[t].parse().unwrap();
        assert!(
            streaks.iter().any(|&(a, b)| a <= t && t < b),
            "lost at {t}, streaks {streaks:?}"
        );
        assert_eq!(r[err], "NaN");
    }
    assert!(
        lost_rows.windows(2).any(|w| w[0][joint] != w[1][joint]),
        "the posture task did not run while VS was dropped"
    );
    // Back: the last row sees the features again.
    assert_eq!(rows.last().unwrap()[flag], "0");
    assert_ne!(rows.last().unwrap()[err], "NaN");
}

/// The arguments of a stack whose QP is infeasible from the first tick: the legs start 3–5 cm
/// apart, SCA with d_s = 5 cm demands they separate, and 1 µrad/s joints cannot.
/// Feet held by `CONT`, a base that must turn (CMC keeps the momentum of its initial twist) and
/// joints that cannot move: no command satisfies level 0.
const INFEASIBLE: [&str; 11] = [
    "--stack",
    "VS << (CMC + CONT + JOINTS)",
    "--initial-base-twist",
    "0",
    "0",
    "0",
    "0",
    "0",
    "0.1",
    "--max-joint-velocity",
    "1e-6",
];

fn infeasible_scenario() -> Scenario {
    Scenario {
        stack: INFEASIBLE[1].into(),
        initial_base_twist: [0.0, 0.0, 0.0, 0.0, 0.0, 0.1],
        max_joint_velocity: 1e-6,
        ..Scenario::default()
    }
}

#[test]
fn a_qp_that_fails_at_every_tick_holds_still_and_ends_in_an_error_naming_the_level() {
    let tmp = common::tempdir();
    let out = tmp.path().join("run");
    let mut args = vec![
        "run",
        "--duration",
        "0.5",
        "--no-images",
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend_from_slice(&INFEASIBLE);
    let o = common::floatsim(&args);
    let s = common::summary(&out);
    let what = s["events"][0]["what"].as_str().unwrap().to_string();
    assert!(
        what.starts_with("QP failed at level 0: ") && what.ends_with("; holding"),
        "{what}"
    );
    assert_eq!(
        common::stderr(&o),
        format!(
            "floatsim: error: the QP failed at every one of the 500 control ticks, so the robot was never controlled; the first, at t = 0 s: {} (files in {} are complete up to t = 0.5 s)\n",
            what.trim_end_matches("; holding"),
            out.display()
        )
    );
    assert_eq!(common::exit_code(&o), 1);
    let stdout = common::stdout(&o);
    let result = stdout.lines().nth(1).unwrap_or_default();
    assert!(
        result.starts_with(
            "VS << (CMC + CONT + JOINTS): ⚠ QP failed at 500 control ticks, the first at 0.0 s (held still); "
        ),
        "the result line names the failures and when, first: {stdout}"
    );
    assert_complete_files(&out);
    assert_eq!(s["qp_failures"], 500);
    assert_eq!(s["control_ticks"], 500);
    assert_eq!(s["sim_time_s"], 0.5);
    // One event for the streak of failures (every failing tick is counted above).
    assert_eq!(s["events"].as_array().unwrap().len(), 1, "{}", s["events"]);
    assert_eq!(s["events"][0]["time_s"], 0.0);
    // Holding: the commanded posture stays the initial one.
    let (header, rows) = common::timeseries(&out);
    let status = column(&header, "qp_status_level0");
    let commanded: Vec<usize> = (0..header.len())
        .filter(|&i| header[i].starts_with("commanded_") && header[i].ends_with("_rad"))
        .collect();
    assert!(commanded.len() > 20, "{header:?}");
    for r in &rows[1..] {
        assert_eq!(r[status], "hold");
        for &i in &commanded {
            assert_eq!(r[i], rows[0][i], "{} moved", header[i]);
        }
    }
}

#[test]
fn the_controller_reports_the_level_that_failed_and_does_not_move() {
    let mut setup = Setup::new(infeasible_scenario()).unwrap();
    let obs = Observation {
        features: Some(setup.goal.desired),
        ..Default::default()
    };
    let c = &mut setup.controller;
    let before = c.configuration().qpos().to_vec();
    match c.step(&obs) {
        Err(e @ ControlError::Qp { level: 0, .. }) => {
            assert!(
                e.to_string()
                    .starts_with("QP failed at level 0 of the stack: "),
                "{e}"
            )
        }
        other => panic!("expected a QP failure at level 0, got {other:?}"),
    }
    assert_eq!(c.configuration().qpos(), &before[..], "a failed tick moved");
}

/// Servo gains multiplied into absurdity in a copy of the built-in scene.
fn scene_with_heavy_servo_gain(dir: &Path, gain: &str) -> std::path::PathBuf {
    let mjcf = common::scene_copy(dir);
    common::edit(
        &dir.join("coman.xml"),
        r#"gainprm="75" biasprm="0 -75 -1.5""#,
        &format!(r#"gainprm="{gain}" biasprm="0 -{gain} -1.5""#),
    );
    mjcf
}

#[test]
fn a_runaway_joint_stops_the_run_with_the_time_and_complete_files() {
    let tmp = common::tempdir();
    let mjcf = scene_with_heavy_servo_gain(&tmp.path().join("scene"), "1e5");
    let out = tmp.path().join("run");
    let o = common::floatsim(&[
        "run",
        "--mjcf",
        mjcf.to_str().unwrap(),
        "--duration",
        "2",
        "--log-rate",
        "1000",
        "--no-images",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(
        common::stderr(&o),
        format!(
            "floatsim: error: the run stopped early: joint RHipLat ran away (|q̇| = 136 rad/s > 100 rad/s) at t = 0.009 s (files in {} are complete up to t = 0.008 s)\n",
            out.display()
        )
    );
    assert_eq!(common::exit_code(&o), 1);
    assert_complete_files(&out);
    let s = common::summary(&out);
    assert_eq!(
        s["stopped_early"],
        "joint RHipLat ran away (|q̇| = 136 rad/s > 100 rad/s) at t = 0.009 s"
    );
    assert_eq!(s["interrupted"], false);
    assert_eq!(s["sim_time_s"], 0.008);
    let (_, rows) = common::timeseries(&out);
    assert_eq!(rows.len(), 9, "one row per millisecond up to 0.008 s");
    assert_eq!(rows.last().unwrap()[0], "0.008");
}

#[test]
fn a_mujoco_warning_stops_the_run_with_mujocos_text_and_complete_files() {
    let tmp = common::tempdir();
    let mjcf = scene_with_heavy_servo_gain(&tmp.path().join("scene"), "1e20");
    let out = tmp.path().join("run");
    let o = common::floatsim(&[
        "run",
        "--mjcf",
        mjcf.to_str().unwrap(),
        "--duration",
        "2",
        "--no-images",
        "--out",
        out.to_str().unwrap(),
    ]);
    let why = "MuJoCo warning at t = 0.001 s: Nan, Inf or huge value in QACC at DOF 0. The simulation is unstable. Time = 0.0000.";
    assert_eq!(
        common::stderr(&o),
        format!(
            "floatsim: error: the run stopped early: {why} (files in {} are complete up to t = {} s)\n",
            out.display(),
            common::summary(&out)["sim_time_s"].as_f64().unwrap()
        )
    );
    assert_eq!(common::exit_code(&o), 1);
    assert_complete_files(&out);
    assert_eq!(common::summary(&out)["stopped_early"], why);
}
