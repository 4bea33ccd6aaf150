//! A sweep directory loses no data: every run is claimed by the one process that runs it (two
//! sweeps resuming one directory at once share its runs, neither deletes the other's run in
//! progress, and both end with the whole sweep), and every path comes from a checked name (a
//! `plan.json` whose run names leave `runs/` is refused before anything is touched).

mod common;

use std::path::Path;
use std::process::Command;

const SPEC: &str = "[base]\nstack = \"VS << (CMC + JOINTS)\"\nduration = 0.3\nimages = false\n[axes]\nyaw_target = [0.5, 0.6, 0.7, 0.8]\n";

fn sweep(spec: &Path, out: &Path) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_floatsim"));
    c.args(["sweep", spec.to_str().unwrap(), "--jobs", "1", "--out"])
        .arg(out);
    c
}

/// The spec written into `tmp` and the sweep directory `tmp/name` it was run into, complete.
fn swept(tmp: &Path, name: &str) -> (std::path::PathBuf, std::path::PathBuf) {
    let spec = tmp.join("spec.toml");
    std::fs::write(&spec, SPEC).unwrap();
    let out = tmp.join(name);
    assert!(sweep(&spec, &out).output().unwrap().status.success());
    (spec, out)
}

#[test]
fn two_sweeps_resuming_one_directory_at_once_both_end_with_every_run_done() {
    let tmp = common::tempdir();
    let (spec, reference) = swept(tmp.path(), "reference");

    // Planned (a dry run prepares the directory and runs nothing), then resumed twice at once.
    let shared = tmp.path().join("shared");
    let o = sweep(&spec, &shared)
        .args(["--slurm", "--dry-run"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", common::stderr(&o));
    let a = sweep(&spec, &shared).spawn().unwrap();
    let b = sweep(&spec, &shared)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let (a, b) = (a.wait_with_output().unwrap(), b.wait_with_output().unwrap());
    for o in [&a, &b] {
        assert_eq!(common::exit_code(o), 0, "{}", common::stderr(o));
    }
    // Each waited for the other's runs rather than deleting them, so each merged all four.
    assert!(
        common::stdout(&b).contains("\n4 runs: 4 done ("),
        "{}",
        common::stdout(&b)
    );
    let status = common::floatsim(&["sweep", "status", shared.to_str().unwrap()]);
    assert_eq!(
        common::stdout(&status),
        "4 runs: 4 done, 0 failed, 0 missing\n"
    );
    for file in ["sweep.csv", "sweep.json"] {
        assert_eq!(
            std::fs::read(shared.join(file)).unwrap(),
            std::fs::read(reference.join(file)).unwrap(),
            "{file}"
        );
    }
}

#[test]
fn a_run_held_by_another_process_is_left_to_it_then_found_complete() {
    let tmp = common::tempdir();
    let (spec, out) = swept(tmp.path(), "s");
    // Run 2 looks half-written, and another process holds its claim while this one resumes.
    let run = out.join("runs/0002-yaw_target=0.7");
    std::fs::remove_file(run.join("timing.json")).unwrap();
    let lock = std::fs::OpenOptions::new()
        .write(true)
        .open(out.join("claims/2.lock"))
        .unwrap();
    lock.try_lock().unwrap();
    let mut resume = sweep(&spec, &out)
        .stdout(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(std::time::Duration::from_millis(1500));
    // Not deleted while held: the holder's files are still there.
    assert!(run.join("summary.json").is_file());
    assert!(resume.try_wait().unwrap().is_none(), "it did not wait");
    // The holder completes it, then lets go.
    std::fs::write(run.join("timing.json"), "{}").unwrap();
    drop(lock);
    let o = resume.wait_with_output().unwrap();
    assert_eq!(common::exit_code(&o), 0);
    assert!(
        common::stdout(&o).contains("\n4 runs: 4 done (4 were complete already)"),
        "{}",
        common::stdout(&o)
    );
}

#[test]
fn a_run_that_still_holds_its_claim_is_run_again() {
    let tmp = common::tempdir();
    let (spec, out) = swept(tmp.path(), "s");
    // As a crash of the machine leaves a run whose files were all in place but not all synced
    // to disk: its directory's claim, let go only after the sync, is still there.
    let run = out.join("runs/0001-yaw_target=0.6");
    assert!(run.join("summary.json").is_file() && run.join("timing.json").is_file());
    std::fs::write(run.join(".floatsim-run"), "").unwrap();
    let o = sweep(&spec, &out).output().unwrap();
    assert_eq!(common::exit_code(&o), 0, "{}", common::stderr(&o));
    assert!(
        common::stdout(&o).contains("\n4 runs: 4 done (3 were complete already)"),
        "{}",
        common::stdout(&o)
    );
    assert!(!run.join(".floatsim-run").exists(), "run again and let go");
}

#[test]
fn an_incomplete_run_that_is_a_link_is_replaced_and_its_target_kept() {
    let tmp = common::tempdir();
    let (spec, out) = swept(tmp.path(), "s");
    let elsewhere = tmp.path().join("elsewhere");
    std::fs::create_dir(&elsewhere).unwrap();
    std::fs::write(elsewhere.join("precious.txt"), "keep").unwrap();
    let run = out.join("runs/0001-yaw_target=0.6");
    std::fs::remove_dir_all(&run).unwrap();
    std::os::unix::fs::symlink(&elsewhere, &run).unwrap();
    let o = sweep(&spec, &out).output().unwrap();
    assert_eq!(common::exit_code(&o), 0, "{}", common::stderr(&o));
    assert_eq!(
        std::fs::read_to_string(elsewhere.join("precious.txt")).unwrap(),
        "keep"
    );
    assert!(run.join("summary.json").is_file() && !run.is_symlink());
}

/// A copy of `plan.json` with run 1's `key` set to `value`.
fn edit_plan(dir: &Path, key: &str, value: serde_json::Value) {
    let path = dir.join("plan.json");
    let mut plan: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    plan["runs"][1][key] = value;
    std::fs::write(&path, serde_json::to_string_pretty(&plan).unwrap()).unwrap();
}

#[test]
fn run_names_that_leave_runs_are_refused_by_every_command_and_touch_nothing() {
    let tmp = common::tempdir();
    let spec = tmp.path().join("spec.toml");
    std::fs::write(&spec, SPEC).unwrap();
    let base = tmp.path().join("a/b");
    let out = base.join("sweep");
    assert!(sweep(&spec, &out).output().unwrap().status.success());
    // What `runs/../../x` names: a directory of someone else's, beside the sweep.
    let victim = base.join("x");
    std::fs::create_dir_all(&victim).unwrap();
    std::fs::write(victim.join("precious.txt"), "keep").unwrap();
    std::fs::remove_dir_all(out.join("runs/0001-yaw_target=0.6")).unwrap();
    let plan = out.join("plan.json");
    let pristine = std::fs::read(&plan).unwrap();
    for (name, why) in [
        ("../../x", "name '../../x' has '/' at byte 2: a run's name is letters, digits, '.', '-', '=' and '_' (one directory inside runs/)"),
        ("..", "name '..' does not start with its index '0001'"),
        ("/tmp/x", "name '/tmp/x' has '/' at byte 0: a run's name is letters, digits, '.', '-', '=' and '_' (one directory inside runs/)"),
        ("0001-a/../../../x", "name '0001-a/../../../x' has '/' at byte 6: a run's name is letters, digits, '.', '-', '=' and '_' (one directory inside runs/)"),
        ("0000-yaw_target=0.5", "name '0000-yaw_target=0.5' does not start with its index '0001'"),
        ("", "name '' does not start with its index '0001'"),
    ] {
        std::fs::write(&plan, &pristine).unwrap();
        edit_plan(&out, "name", serde_json::json!(name));
        let message = format!("floatsim: error: '{}': run 1: {why}\n", plan.display());
        for args in [
            vec!["sweep", "run-one", out.to_str().unwrap(), "--index", "1"],
            vec!["sweep", "status", out.to_str().unwrap()],
            vec!["sweep", "merge", out.to_str().unwrap()],
        ] {
            let o = common::floatsim(&args);
            assert_eq!(common::stderr(&o), message, "{args:?}");
            assert_eq!(common::exit_code(&o), 1);
        }
        let o = sweep(&spec, &out).output().unwrap();
        assert_eq!(common::exit_code(&o), 1, "{name}");
        assert_eq!(common::stderr(&o), message);
        assert_eq!(common::file_names(&victim), vec!["precious.txt".to_string()]);
        assert_eq!(
            std::fs::read_to_string(victim.join("precious.txt")).unwrap(),
            "keep"
        );
    }
    // A run listed out of its place is as wrong as a wrong name.
    std::fs::write(&plan, &pristine).unwrap();
    edit_plan(&out, "index", serde_json::json!(3));
    let o = common::floatsim(&["sweep", "status", out.to_str().unwrap()]);
    assert_eq!(
        common::stderr(&o),
        format!(
            "floatsim: error: '{}': run 1 has index 3: plan.json must be as floatsim wrote it\n",
            plan.display()
        )
    );
    assert_eq!(common::exit_code(&o), 1);
}
