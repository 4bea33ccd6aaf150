//! A sweep's table counts only what its runs hold: a run whose QP failed at every tick is
//! `failed` with its reason (not `done`, not in the aggregates) and the sweep exits 1; no two
//! runs share an effective config (seed axes with repeats, repeated list values and random
//! draws with replacement are refused or drawn distinct); and a sweep resumed by another build
//! is refused, so one table never mixes two programs' results.

mod common;

use std::path::Path;

fn write(dir: &Path, name: &str, text: &str) -> std::path::PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

/// Feet held, a base that must turn (CMC keeps its initial twist's momentum) and, in the second
/// run, joints that cannot move: its level 0 is infeasible at every tick.
const ONE_INFEASIBLE: &str = "[base]\nstack = \"VS << (CMC + CONT + JOINTS)\"\ninitial_base_twist = [0.0, 0.0, 0.0, 0.0, 0.0, 0.1]\nduration = 0.3\nimages = false\n[axes]\nmax_joint_velocity = [1.0, 1e-6]\n";

#[test]
fn a_run_whose_qp_failed_at_every_tick_is_failed_with_its_reason_and_the_sweep_exits_1() {
    let tmp = common::tempdir();
    let spec = write(tmp.path(), "spec.toml", ONE_INFEASIBLE);
    let out = tmp.path().join("sweep");
    let args = [
        "sweep",
        spec.to_str().unwrap(),
        "--jobs",
        "2",
        "--out",
        out.to_str().unwrap(),
    ];
    let o = common::floatsim(&args);
    assert_eq!(common::exit_code(&o), 1, "{}", common::stderr(&o));
    assert!(
        common::stdout(&o)
            .contains("\n2 runs: 1 done (0 were complete already), 1 failed, 0 missing"),
        "{}",
        common::stdout(&o)
    );
    assert!(
        common::stderr(&o).ends_with(&format!(
            "floatsim: error: 1 of 2 runs failed (failed/<index>.txt in {})\n",
            out.display()
        )),
        "{}",
        common::stderr(&o)
    );
    let mut csv = csv::Reader::from_path(out.join("sweep.csv")).unwrap();
    let header = csv.headers().unwrap().clone();
    let col = |name: &str| header.iter().position(|h| h == name).unwrap();
    let rows: Vec<csv::StringRecord> = csv.records().map(Result::unwrap).collect();
    assert_eq!(&rows[0][col("status")], "done");
    assert_eq!(&rows[1][col("status")], "failed");
    assert!(
        rows[1][col("error")]
            .starts_with("the QP failed at every one of the 300 control ticks, so the robot was never controlled"),
        "{}",
        &rows[1][col("error")]
    );
    // Its complete files keep their figures in the row, for a reader to see what it did.
    assert_eq!(&rows[1][col("qp_failures")], "300");
    let status = common::floatsim(&["sweep", "status", out.to_str().unwrap()]);
    assert_eq!(
        common::stdout(&status),
        "2 runs: 1 done, 1 failed, 0 missing\n"
    );
    // Runs are deterministic: resuming does not run the failed one again, and still exits 1.
    let again = common::floatsim(&args);
    assert_eq!(common::exit_code(&again), 1);
    assert!(
        common::stdout(&again).contains("\n2 runs: 1 done (2 were complete already), 1 failed"),
        "{}",
        common::stdout(&again)
    );
}

fn refused(spec_text: &str) -> String {
    let tmp = common::tempdir();
    let spec = write(tmp.path(), "spec.toml", spec_text);
    let out = tmp.path().join("sweep");
    let o = common::floatsim(&[
        "sweep",
        spec.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(common::exit_code(&o), 1, "{}", common::stderr(&o));
    assert!(!out.exists(), "nothing is written for a refused spec");
    common::stderr(&o).replace(&spec.display().to_string(), "SPEC")
}

#[test]
fn seed_as_an_axis_with_repeats_is_refused_because_the_seeds_would_overlap() {
    assert_eq!(
        refused("repeats = 2\n[base]\nduration = 0.1\n[axes]\nseed = [0, 1]\n"),
        "floatsim: error: sweep spec 'SPEC': [axes] seed with repeats = 2: repeat r runs with seed + r, so the seeds of neighbouring points would overlap (0, 1 and 1, 2) and one config would count as two samples; sweep seed as an axis with repeats = 1, or use repeats alone\n"
    );
}

#[test]
fn two_runs_with_one_effective_config_are_refused_by_name() {
    assert_eq!(
        refused("[base]\nduration = 0.1\n[axes]\nyaw_target = [0.6, 0.8, 0.6]\n"),
        "floatsim: error: sweep spec 'SPEC': runs 0 (yaw_target = 0.6) and 2 (yaw_target = 0.6) have the same effective config, so they would count as two samples of one run: remove the repeated value (a list with a value twice, or an axis that another key of the config overrides)\n"
    );
    // A goal camera pose replaces the yaw target: sweeping the yaw then changes nothing.
    let e = refused("[base]\nduration = 0.1\ngoal_camera_pose = [0, 0, 0.5, 1, 0, 0, 0]\n[axes]\nyaw_target = [0.6, 0.8]\n");
    assert!(
        e.contains(
            "runs 0 (yaw_target = 0.6) and 1 (yaw_target = 0.8) have the same effective config"
        ),
        "{e}"
    );
}

#[test]
fn random_sampling_draws_distinct_points_and_refuses_more_than_the_lists_hold() {
    assert_eq!(
        refused("[sampling]\nmode = \"random\"\nsamples = 5\n[base]\nduration = 0.1\n[axes]\nyaw_target = [0.6, 0.8]\nvs_gain = [0.1, 0.2]\n"),
        "floatsim: error: sweep spec 'SPEC': [sampling] samples = 5: the list axes have only 4 distinct combinations; draw at most 4, or use mode = \"grid\" for all of them\n"
    );
    let tmp = common::tempdir();
    let spec = write(
        tmp.path(),
        "spec.toml",
        "[sampling]\nmode = \"random\"\nsamples = 4\nseed = 7\n[base]\nduration = 0.1\n[axes]\nyaw_target = [0.6, 0.8]\nvs_gain = [0.1, 0.2]\n",
    );
    let sweep = floatsim::sweep::spec::Sweep::read(&spec).unwrap();
    let mut points: Vec<String> = sweep
        .runs
        .iter()
        .map(|r| format!("{:?}", r.params))
        .collect();
    points.sort();
    points.dedup();
    assert_eq!(points.len(), 4, "every combination once: {points:?}");
}

#[test]
fn a_sweep_planned_by_another_build_is_refused_on_resume_and_by_run_one() {
    let tmp = common::tempdir();
    let spec = write(
        tmp.path(),
        "spec.toml",
        "[base]\nduration = 0.1\nimages = false\n[axes]\nyaw_target = [0.6]\n",
    );
    let out = tmp.path().join("sweep");
    let args = [
        "sweep",
        spec.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ];
    assert!(common::floatsim(&args).status.success());
    let plan_path = out.join("plan.json");
    let plan = std::fs::read_to_string(&plan_path).unwrap();
    let mut v: serde_json::Value = serde_json::from_str(&plan).unwrap();
    let here = v["build"].as_str().unwrap().to_string();
    assert!(here.starts_with("floatsim 0."), "{here}");
    v["build"] = serde_json::Value::from("floatsim 0.0.1 (0123456789ab, sources 0000000000000000)");
    std::fs::write(&plan_path, serde_json::to_string_pretty(&v).unwrap()).unwrap();
    let want = format!(
        "floatsim: error: '{}': planned by floatsim 0.0.1 (0123456789ab, sources 0000000000000000), and this is {here}: its runs would mix the results of two builds in one table; finish the sweep with the build that planned it, or sweep into a new --out\n",
        plan_path.display()
    );
    let o = common::floatsim(&args);
    assert_eq!(common::exit_code(&o), 1);
    assert_eq!(common::stderr(&o), want);
    let o = common::floatsim(&["sweep", "run-one", out.to_str().unwrap(), "--index", "0"]);
    assert_eq!(common::exit_code(&o), 1);
    assert_eq!(common::stderr(&o), want);
}
