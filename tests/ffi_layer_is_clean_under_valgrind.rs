//! The MuJoCo/OSMesa layer is clean under valgrind: no invalid reads or writes, no use of
//! uninitialised memory, and nothing definitely leaked except Mesa's own two blocks
//! (tests/valgrind.supp says why they are Mesa's). About 40 s on 2 cores.

mod common;

use std::path::Path;
use std::process::Command;

/// Fails (never skips) when valgrind is missing: CI installs it, and a check that does not run
/// proves nothing.
fn require_valgrind() {
    let present = Command::new("valgrind")
        .arg("--version")
        .output()
        .is_ok_and(|o| o.status.success());
    assert!(
        present,
        "valgrind is not installed: apt-get install -y valgrind (.ci/run installs it)"
    );
}

/// Runs floatsim under memcheck with `args`; returns its exit status and valgrind's log.
fn memcheck(log: &Path, args: &[&str]) -> (i32, String) {
    let o = Command::new("valgrind")
        .arg("--error-exitcode=99")
        .arg("--leak-check=full")
        .arg("--errors-for-leak-kinds=definite")
        .arg("--show-leak-kinds=definite")
        .arg(format!(
            "--suppressions={}",
            common::repo("tests/valgrind.supp").display()
        ))
        .arg(format!("--log-file={}", log.display()))
        .arg(env!("CARGO_BIN_EXE_floatsim"))
        .args(args)
        .output()
        .expect("valgrind runs");
    let text = std::fs::read_to_string(log).expect("valgrind wrote its log");
    (common::exit_code(&o), text)
}

fn assert_clean(status: i32, log: &str) {
    assert_ne!(status, 99, "valgrind found errors:\n{log}");
    assert_eq!(status, 0, "floatsim failed under valgrind:\n{log}");
    assert!(
        log.contains("ERROR SUMMARY: 0 errors from 0 contexts"),
        "valgrind found errors:\n{log}"
    );
    for bad in [
        "Invalid read",
        "Invalid write",
        "uninitialised",
        "definitely lost in",
    ] {
        assert!(!log.contains(bad), "'{bad}' in valgrind's log:\n{log}");
    }
}

#[test]
fn rendering_a_camera_with_depth_is_clean() {
    require_valgrind();
    let tmp = common::tempdir();
    let (rgb, depth) = (tmp.path().join("x.png"), tmp.path().join("d.png"));
    let (status, log) = memcheck(
        &tmp.path().join("render.log"),
        &[
            "render",
            "--out",
            rgb.to_str().unwrap(),
            "--depth",
            depth.to_str().unwrap(),
        ],
    );
    assert_clean(status, &log);
    assert!(rgb.exists() && depth.exists());
}

#[test]
fn a_short_run_is_clean() {
    require_valgrind();
    let tmp = common::tempdir();
    let out = tmp.path().join("run");
    // 50 physics steps, 50 control ticks and one camera frame with depth: every FFI call of a run.
    let (status, log) = memcheck(
        &tmp.path().join("run.log"),
        &[
            "run",
            "--duration",
            "0.05",
            "--no-images",
            "--out",
            out.to_str().unwrap(),
        ],
    );
    assert_clean(status, &log);
    assert_eq!(common::summary(&out)["sim_time_s"], 0.05);
}
