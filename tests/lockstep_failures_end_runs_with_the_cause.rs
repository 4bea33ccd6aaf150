//! A lockstep client that crashes, stalls past the deadline, writes garbage or a command of the
//! wrong shape ends the run with status 1, a message naming the cause (and the line it sent),
//! and complete files; a client that cannot start leaves no run directory.

mod common;

/// A Python client that behaves at tick 5 as `mode` says, and answers zeros otherwise.
const CLIENT: &str = r#"
import json, sys, time
mode = sys.argv[1]
n = len(json.loads(sys.stdin.readline())["joints"])
print('{"images": false}', flush=True)
for k, line in enumerate(sys.stdin):
    if k == 5:
        if mode == "crash": sys.exit(3)
        if mode == "stall": time.sleep(30)
        if mode == "garbage": print("the robot is fine " * 30, flush=True); continue
        if mode == "shape": print('{"qdot": [0, 0, 0]}', flush=True); continue
        if mode == "nan": print('{"qdot": [NaN]}', flush=True); continue
    print(json.dumps({"qdot": [0.0] * n}), flush=True)
"#;

fn run(mode: &str) -> (i32, String, std::path::PathBuf, tempfile::TempDir) {
    let tmp = common::tempdir();
    let client = tmp.path().join("client.py");
    std::fs::write(&client, CLIENT).unwrap();
    let dir = tmp.path().join("run");
    let command = format!("python3 '{}' {mode}", client.display());
    let o = common::floatsim(&[
        "run",
        "--duration",
        "0.5",
        "--no-images",
        "--controller-exec",
        &command,
        "--controller-deadline",
        "0.5",
        "--out",
        dir.to_str().unwrap(),
    ]);
    (common::exit_code(&o), common::stderr(&o), dir, tmp)
}

/// The run stopped at tick 5 with `cause` in its message and in summary.json, files complete.
fn assert_stopped(mode: &str, cause: &str) {
    let (code, err, dir, _tmp) = run(mode);
    assert_eq!(code, 1, "{mode}: {err}");
    assert!(err.contains(cause), "{mode}: {err}");
    assert!(err.contains("t = 0.005 s"), "{mode}: {err}");
    assert!(
        err.contains("are complete up to t = 0.005 s"),
        "{mode}: {err}"
    );
    let s = common::summary(&dir);
    assert!(
        s["stopped_early"].as_str().unwrap().contains(cause),
        "{mode}: {s}"
    );
    let (_, rows) = common::timeseries(&dir);
    assert!(!rows.is_empty());
    let names = common::file_names(&dir);
    for f in ["config.toml", "timing.json", "report.html"] {
        assert!(
            names.iter().any(|n| n == f),
            "{mode}: {f} missing: {names:?}"
        );
    }
}

#[test]
fn a_client_that_crashes_ends_the_run_with_its_exit_status() {
    assert_stopped("crash", "` exited with status 3 (tick 5)");
}

#[test]
fn a_client_that_stalls_is_stopped_at_the_deadline() {
    assert_stopped(
        "stall",
        "sent nothing within the deadline of 0.5 s (it was stopped; --controller-deadline S allows more) (tick 5)",
    );
}

#[test]
fn a_client_that_writes_garbage_is_quoted_truncated() {
    let quoted = format!("`{}th…`", "the robot is fine ".repeat(11));
    assert_stopped("garbage", "sent a line that is not a command {\"qdot\": [...]} or {\"q\": [...]} (expected ident at line 1 column 2): ");
    assert_stopped("garbage", &quoted);
}

#[test]
fn a_command_of_the_wrong_shape_or_not_a_number_is_refused_by_name() {
    assert_stopped(
        "shape",
        "the velocity command has 3 entries; it takes 29 joint velocities or 35 (with the base twist first)",
    );
    assert_stopped("nan", "`{\"qdot\": [NaN]}`");
}

#[test]
fn a_client_that_cannot_start_leaves_no_run_directory() {
    let tmp = common::tempdir();
    let dir = tmp.path().join("run");
    let o = common::floatsim(&[
        "run",
        "--controller-exec",
        "no-such-controller-anywhere",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert_eq!(common::exit_code(&o), 1);
    assert!(
        common::stderr(&o).contains(
            "the controller `no-such-controller-anywhere` exited with status 127 (the shell found no such command) in the handshake"
        ),
        "{}",
        common::stderr(&o)
    );
    assert!(!dir.exists());
    let o = common::floatsim(&[
        "run",
        "--controller-exec",
        "true",
        "--controller-deadline",
        "0",
    ]);
    assert_eq!(common::exit_code(&o), 1);
    assert!(common::stderr(&o).contains(
        "invalid value for 'controller_deadline': 0 is out of range: valid > 0 and ≤ 3600 s"
    ));
}
