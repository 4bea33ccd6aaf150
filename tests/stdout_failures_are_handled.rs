//! Class 6, writing to stdout: a closed pipe (`floatsim model | head -3`) ends the command
//! quietly with status 141, as a tool killed by SIGPIPE; a full device (`> /dev/full`) is an
//! error that says so, with status 1. Never a panic (101).

mod common;

use std::process::{Command, Stdio};

/// Runs floatsim with stdout on `/dev/full`.
fn to_dev_full(args: &[&str]) -> std::process::Output {
    let full = std::fs::OpenOptions::new()
        .write(true)
        .open("/dev/full")
        .expect("/dev/full exists on Linux");
    Command::new(env!("CARGO_BIN_EXE_floatsim"))
        .args(args)
        .stdout(full)
        .stderr(Stdio::piped())
        .output()
        .expect("the binary runs")
}

/// Runs floatsim with stdout on a pipe whose reading end is closed before anything is written.
fn to_closed_pipe(args: &[&str]) -> std::process::Output {
    let mut child = Command::new(env!("CARGO_BIN_EXE_floatsim"))
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the binary starts");
    drop(child.stdout.take());
    child.wait_with_output().unwrap()
}

const FULL: &str =
    "floatsim: error: cannot write to standard output: No space left on device (os error 28)\n";

#[test]
fn a_full_device_is_an_error_that_names_it() {
    let tmp = common::tempdir();
    let image = tmp.path().join("view.png");
    let o = common::floatsim(&["render", "--out", image.to_str().unwrap()]);
    assert!(o.status.success(), "{}", common::stderr(&o));
    let state = tmp.path().join("state.json");
    let mut qpos = vec![0.0; 36];
    qpos[3] = 1.0;
    std::fs::write(
        &state,
        serde_json::json!({"qpos": qpos, "qvel": vec![0.0; 35]}).to_string(),
    )
    .unwrap();
    for args in [
        vec!["model"],
        vec!["model", "--json"],
        vec!["features", image.to_str().unwrap()],
        vec!["features", "--json", image.to_str().unwrap()],
        vec!["cmm", "--state", state.to_str().unwrap()],
        vec!["--help"],
        vec!["--version"],
        vec!["run", "--help"],
    ] {
        let o = to_dev_full(&args);
        assert_eq!(common::stderr(&o), FULL, "{args:?}");
        assert_eq!(common::exit_code(&o), 1, "{args:?}");
    }
}

#[test]
fn a_run_into_a_full_stdout_fails_after_writing_its_files() {
    let tmp = common::tempdir();
    let out = tmp.path().join("run");
    let o = to_dev_full(&[
        "run",
        "--duration",
        "0.05",
        "--no-images",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(common::stderr(&o), FULL);
    assert_eq!(common::exit_code(&o), 1);
    assert_eq!(common::summary(&out)["sim_time_s"], 0.05);
}

#[test]
fn a_closed_pipe_ends_the_command_quietly_with_status_141() {
    for args in [
        vec!["model"],
        vec!["model", "--json"],
        vec!["--help"],
        vec!["bench", "--help"],
    ] {
        let o = to_closed_pipe(&args);
        assert_eq!(common::stderr(&o), "", "{args:?}");
        assert_eq!(common::exit_code(&o), 141, "{args:?}");
    }
}
