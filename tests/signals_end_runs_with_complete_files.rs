//! SIGINT (Ctrl-C), SIGTERM (`timeout`, `kill`, a CI cancel) and SIGHUP (a dropped ssh session)
//! end a run alike: complete files marked `"interrupted": true`, exit status 128 + the signal. A
//! kill (SIGKILL) leaves only complete files, because every file is written atomically
//! (temporary file, then rename).

mod common;

use std::io::Read;
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// A 60 s run into `out`, in the background.
fn start_long_run(out: &Path) -> Child {
    Command::new(env!("CARGO_BIN_EXE_floatsim"))
        .args(["run", "--duration", "60", "--no-images", "--out"])
        .arg(out)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the binary starts")
}

/// Waits (polling) until `path` exists; panics with the child's stderr if it ends first. The
/// deadline only guards against a hang, it is not a timing assertion.
fn wait_for(child: &mut Child, path: &Path) {
    let deadline = Instant::now() + Duration::from_secs(120);
    while !path.exists() {
        if let Some(status) = child.try_wait().unwrap() {
            let mut err = String::new();
            child
                .stderr
                .take()
                .unwrap()
                .read_to_string(&mut err)
                .unwrap();
            panic!(
                "the run ended ({status}) before {} appeared: {err}",
                path.display()
            );
        }
        assert!(
            Instant::now() < deadline,
            "{} never appeared",
            path.display()
        );
        std::thread::sleep(Duration::from_millis(50));
    }
}

fn signal(child: &Child, name: &str) {
    let status = Command::new("kill")
        .args([name, &child.id().to_string()])
        .status()
        .expect("kill runs");
    assert!(status.success());
}

/// Waits for the child to end (killing it after a generous deadline) and returns its output.
fn finish(mut child: Child) -> std::process::Output {
    let deadline = Instant::now() + Duration::from_secs(120);
    while child.try_wait().unwrap().is_none() {
        if Instant::now() > deadline {
            let _ = child.kill();
            panic!("the run did not end after the signal");
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    child.wait_with_output().unwrap()
}

/// Sends `name` (e.g. `TERM`) two seconds into a 60 s run and checks what it leaves.
fn interrupt_with(name: &str, status: i32) {
    let tmp = common::tempdir();
    let out = tmp.path().join("run");
    let mut child = start_long_run(&out);
    wait_for(&mut child, &out.join("config.toml"));
    std::thread::sleep(Duration::from_secs(2));
    signal(&child, &format!("-{name}"));
    let o = finish(child);

    assert_eq!(common::exit_code(&o), status, "{}", common::stderr(&o));
    let s = common::summary(&out);
    assert_eq!(s["interrupted"], true);
    assert_eq!(s["stopped_early"], serde_json::Value::Null);
    let t = s["sim_time_s"].as_f64().unwrap();
    assert!(0.0 < t && t < 60.0, "sim_time_s = {t}");
    assert_eq!(
        common::stderr(&o),
        format!(
            "\nfloatsim: SIG{name} received; finishing the files of what was simulated (send it again to quit at once)\n\
             floatsim: interrupted by SIG{name} at t = {t} s; the files in {} are complete up to then (\"interrupted\": true in summary.json)\n",
            out.display()
        )
    );
    assert!(
        common::stdout(&o).contains(" — INTERRUPTED\n"),
        "{}",
        common::stdout(&o)
    );

    // The last row is the instant the run stopped at.
    let (_, rows) = common::timeseries(&out);
    assert_eq!(rows.last().unwrap()[0].parse::<f64>().unwrap(), t);
    let names = common::file_names(&out);
    for f in [
        "config.toml",
        "summary.json",
        "timeseries.csv",
        "timeseries.md",
        "timing.json",
        "visual_error.png",
    ] {
        assert!(names.iter().any(|n| n == f), "{f} missing: {names:?}");
    }
    assert!(
        !names.iter().any(|n| n.starts_with('.')),
        "temporary files or the run's claim left: {names:?}"
    );
}

#[test]
fn ctrl_c_ends_the_run_with_complete_files_marked_interrupted() {
    interrupt_with("INT", 130);
}

#[test]
fn sigterm_ends_the_run_as_ctrl_c_does() {
    interrupt_with("TERM", 143);
}

#[test]
fn sighup_ends_the_run_as_ctrl_c_does() {
    interrupt_with("HUP", 129);
}

#[test]
fn a_killed_run_leaves_only_complete_files() {
    let tmp = common::tempdir();
    let out = tmp.path().join("run");
    let mut child = start_long_run(&out);
    // The first checkpoint (10 s simulated) has written summary.json; kill during the next stretch.
    wait_for(&mut child, &out.join("summary.json"));
    std::thread::sleep(Duration::from_millis(1500));
    signal(&child, "-KILL");
    let o = finish(child);
    assert_eq!(
        o.status.code(),
        None,
        "SIGKILL ends the process by a signal"
    );

    // Whatever is there is complete: config.toml, timeseries.md, the last checkpoint's CSV and
    // summary.
    let config = std::fs::read_to_string(out.join("config.toml")).unwrap();
    floatsim::config::scenario::Scenario::from_toml(&config).expect("config.toml is complete");
    let s = common::summary(&out);
    let t = s["sim_time_s"].as_f64().unwrap();
    assert!(
        t > 0.0 && t < 60.0 && t % 10.0 == 0.0,
        "checkpoint at {t} s"
    );
    assert_eq!(s["interrupted"], false);
    let (_, rows) = common::timeseries(&out);
    let last: f64 = rows.last().unwrap()[0].parse().unwrap();
    assert!(last >= t && last % 10.0 == 0.0, "CSV ends at {last} s");
    // A kill during a write may leave that write's temporary file (never a real name half-written).
    for name in common::file_names(&out) {
        if let Some(rest) = name.strip_prefix('.') {
            // The run's claim on its directory stays too: a killed run cannot release it.
            assert!(
                rest.starts_with("summary.json.") || rest == "floatsim-run",
                "unexpected file {name}"
            );
        } else {
            assert!(
                [
                    "config.toml",
                    "summary.json",
                    "timeseries.csv",
                    "timeseries.md"
                ]
                .contains(&name.as_str()),
                "unexpected file {name}"
            );
        }
    }
}

#[test]
fn ctrl_c_ends_a_reproduction_with_every_stack_marked_interrupted() {
    let tmp = common::tempdir();
    let out = tmp.path().join("repro");
    let mut child = Command::new(env!("CARGO_BIN_EXE_floatsim"))
        .args([
            "reproduce",
            "--duration",
            "60",
            "--no-images",
            "--threads",
            "2",
            "--out",
        ])
        .arg(&out)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the binary starts");
    wait_for(&mut child, &out.join("S_VS").join("config.toml"));
    std::thread::sleep(Duration::from_secs(1));
    signal(&child, "-INT");
    let o = finish(child);
    assert_eq!(common::exit_code(&o), 130, "{}", common::stderr(&o));
    let err = common::stderr(&o);
    assert!(
        err.ends_with(&format!(
            "; the files in {} are complete up to then (\"interrupted\": true in summary.json)\n",
            out.display()
        )),
        "{err}"
    );
    for name in [
        "S_VS",
        "S_VS-CMC",
        "S_VS-P-CMC",
        "S_VS-CONT",
        "S_VS-CMC-SCA",
        "S_VS-P-CMC-SCA",
    ] {
        let dir = out.join(name);
        let s = common::summary(&dir);
        assert_eq!(s["interrupted"], true, "{name}");
        assert!(s["sim_time_s"].as_f64().unwrap() < 60.0, "{name}");
        common::timeseries(&dir);
        assert!(!common::file_names(&dir).iter().any(|n| n.starts_with('.')));
    }
    assert!(out.join("report.html").exists());
    common::summary(&out);
}
