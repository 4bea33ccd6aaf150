//! Everything inside a sweep or run directory is input too: `plan.json`, a run's
//! `summary.json`, `config.toml`, `failed/<index>.txt` and `timeseries.csv` are read through the
//! same kind and budget checks as the files users give, so a pipe, a device, a directory or a
//! huge file in their place is an error naming it (status 1) and never a hang.

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

const SPEC: &str = "[base]\nstack = \"VS << (CMC + JOINTS)\"\nduration = 0.1\nimages = false\n[axes]\nyaw_target = [0.6, 0.8]\n";

/// floatsim with `args`, killed (and the test failed) if it has not ended within 30 s.
fn bounded(args: &[&str]) -> std::process::Output {
    let mut child = Command::new(env!("CARGO_BIN_EXE_floatsim"))
        .args(args)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let start = Instant::now();
    while child.try_wait().unwrap().is_none() {
        if start.elapsed() > Duration::from_secs(30) {
            child.kill().unwrap();
            panic!("floatsim {args:?} hung");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    child.wait_with_output().unwrap()
}

fn swept(tmp: &Path) -> (PathBuf, PathBuf) {
    let spec = tmp.join("spec.toml");
    std::fs::write(&spec, SPEC).unwrap();
    let out = tmp.join("sweep");
    let o = common::floatsim(&[
        "sweep",
        spec.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", common::stderr(&o));
    (spec, out)
}

fn fifo(path: &Path) {
    let _ = std::fs::remove_file(path);
    assert!(Command::new("mkfifo").arg(path).status().unwrap().success());
}

#[test]
fn a_pipe_device_or_directory_as_plan_json_is_refused_by_every_command() {
    let tmp = common::tempdir();
    let (spec, out) = swept(tmp.path());
    let plan = out.join("plan.json");
    let s = out.to_str().unwrap();
    for (make, kind) in [
        (&(|p: &Path| fifo(p)) as &dyn Fn(&Path), "a pipe"),
        (
            &|p: &Path| std::os::unix::fs::symlink("/dev/zero", p).unwrap(),
            "a device",
        ),
        (&|p: &Path| std::fs::create_dir(p).unwrap(), "a directory"),
    ] {
        let _ = std::fs::remove_file(&plan);
        let _ = std::fs::remove_dir(&plan);
        make(&plan);
        let message = format!(
            "floatsim: error: sweep plan '{}' is not a regular file ({kind})\n",
            plan.display()
        );
        for args in [
            vec!["sweep", "status", s],
            vec!["sweep", "merge", s],
            vec!["sweep", "run-one", s, "--index", "0"],
            vec!["sweep", spec.to_str().unwrap(), "--out", s],
        ] {
            let o = bounded(&args);
            assert_eq!(common::stderr(&o), message, "{args:?}");
            assert_eq!(common::exit_code(&o), 1);
        }
    }
    // Larger than any plan (sparse: nothing is written, and nothing must be read).
    let _ = std::fs::remove_dir(&plan);
    let f = std::fs::File::create(&plan).unwrap();
    f.set_len(600 << 20).unwrap();
    let o = bounded(&["sweep", "status", s]);
    assert_eq!(
        common::stderr(&o),
        format!(
            "floatsim: error: sweep plan '{}' is larger than 512 MB (the budget for sweep plans)\n",
            plan.display()
        )
    );
}

#[test]
fn a_pipe_or_a_huge_file_in_a_run_is_named_by_status_merge_and_resume() {
    let tmp = common::tempdir();
    let (spec, out) = swept(tmp.path());
    let run = out.join("runs/0001-yaw_target=0.8");
    let s = out.to_str().unwrap();
    for file in ["summary.json", "config.toml"] {
        let pristine = std::fs::read(run.join(file)).unwrap();
        fifo(&run.join(file));
        let message = format!(
            "floatsim: error: run file '{}' is not a regular file (a pipe)\n",
            run.join(file).display()
        );
        for args in [
            vec!["sweep", "status", s],
            vec!["sweep", "merge", s],
            vec!["sweep", "run-one", s, "--index", "1"],
            vec!["sweep", spec.to_str().unwrap(), "--out", s],
        ] {
            let o = bounded(&args);
            assert_eq!(common::stderr(&o), message, "{args:?}");
            assert_eq!(common::exit_code(&o), 1);
        }
        std::fs::remove_file(run.join(file)).unwrap();
        std::fs::write(run.join(file), &pristine).unwrap();
    }
    let big = run.join("summary.json");
    std::fs::File::create(&big)
        .unwrap()
        .set_len(2 << 20)
        .unwrap();
    let o = bounded(&["sweep", "status", s]);
    assert_eq!(
        common::stderr(&o),
        format!(
            "floatsim: error: run file '{}' is larger than 1 MB (the budget for run files)\n",
            big.display()
        )
    );
    // A failure note that is a pipe.
    std::fs::remove_dir_all(&run).unwrap();
    std::fs::create_dir_all(out.join("failed")).unwrap();
    fifo(&out.join("failed/1.txt"));
    let o = bounded(&["sweep", "status", s]);
    assert_eq!(
        common::stderr(&o),
        format!(
            "floatsim: error: run file '{}' is not a regular file (a pipe)\n",
            out.join("failed/1.txt").display()
        )
    );
    assert_eq!(common::exit_code(&o), 1);
}

#[test]
fn a_pipe_as_a_runs_time_series_is_refused_by_replay_export_and_render() {
    let tmp = common::tempdir();
    let run = tmp.path().join("run");
    let o = common::floatsim(&[
        "run",
        "--duration",
        "0.1",
        "--no-images",
        "--out",
        run.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", common::stderr(&o));
    fifo(&run.join("timeseries.csv"));
    let out = tmp.path().join("o");
    let message = format!(
        "floatsim: error: time series '{}' is not a regular file (a pipe)\n",
        run.join("timeseries.csv").display()
    );
    for args in [
        vec!["replay", run.to_str().unwrap(), "--out", "o.gif"],
        vec!["export", run.to_str().unwrap(), "--out", "o.mcap"],
        vec![
            "render",
            "--run",
            run.to_str().unwrap(),
            "--time",
            "0",
            "--out",
            "o.png",
        ],
    ] {
        let args: Vec<String> = args
            .iter()
            .map(|a| {
                if a.starts_with("o.") {
                    out.with_extension(&a[2..]).to_str().unwrap().to_string()
                } else {
                    a.to_string()
                }
            })
            .collect();
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        let o = bounded(&args);
        assert_eq!(common::stderr(&o), message, "{args:?}");
        assert_eq!(common::exit_code(&o), 1);
    }
    assert_eq!(common::file_names(tmp.path()), vec!["run".to_string()]);
}
