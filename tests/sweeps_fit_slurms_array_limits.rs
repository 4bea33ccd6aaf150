//! A sweep larger than Slurm's `MaxArraySize` is split into arrays whose `--array` indices all
//! stay below it, each task mapping its index plus an offset to the sweep's task; past
//! `MaxJobCount` the runs are chunked so that the tasks fit; an integer parameter's range
//! expands to integers. Checked on `--dry-run`, which prints every array and needs no cluster.

mod common;

use std::path::Path;

/// 50 yaw targets × seeds 0 … 99: 5000 runs, the seeds an integer range.
fn spec(dir: &Path) -> std::path::PathBuf {
    let path = dir.join("spec.toml");
    std::fs::write(
        &path,
        "[base]\nduration = 0.3\nimages = false\n[axes]\nyaw_target = { from = 0.1, to = 0.8, steps = 50 }\nseed = { from = 0, to = 99, steps = 100 }\n",
    )
    .unwrap();
    path
}

/// The (offset, first index, last index) of every array in a dry run's output.
fn arrays(out: &str) -> Vec<(usize, usize, usize)> {
    let mut found = Vec::new();
    let mut range = None;
    for line in out.lines() {
        if let Some(r) = line.strip_prefix("#SBATCH --array=") {
            let (a, b) = r.split_once('-').unwrap_or((r, r));
            range = Some((a.parse().unwrap(), b.parse().unwrap()));
        }
        if let Some(rest) = line.split("--index \"$((").nth(1) {
            let offset: usize = rest.split(' ').next().unwrap().parse().unwrap();
            let (a, b) = range.take().expect("an --array line before its exec line");
            found.push((offset, a, b));
        }
    }
    found
}

#[test]
fn a_dry_run_of_5000_runs_against_max_array_size_1001_keeps_every_index_in_range() {
    let tmp = common::tempdir();
    let spec = spec(tmp.path());
    let out = tmp.path().join("sweep");
    let o = common::floatsim(&[
        "sweep",
        spec.to_str().unwrap(),
        "--slurm",
        "--dry-run",
        "--max-array-size",
        "1001",
        "--max-job-count",
        "10000",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", common::stderr(&o));
    let text = common::stdout(&o);
    let found = arrays(&text);
    assert_eq!(found.len(), 5, "{text}");
    let mut tasks = Vec::new();
    for (offset, first, last) in &found {
        assert!(
            *last <= 1000,
            "--array={first}-{last} passes MaxArraySize 1001"
        );
        tasks.extend((*first..=*last).map(|i| offset + i));
    }
    assert_eq!(
        tasks,
        (0..5000).collect::<Vec<_>>(),
        "every run's task once, in order"
    );
    assert!(
        text.contains("# array 5 of 5: 996 tasks"),
        "each array is announced: {text}"
    );
    // The seeds expanded to integers, so every run is a valid config.
    let plan: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("plan.json")).unwrap()).unwrap();
    let runs = plan["runs"].as_array().unwrap();
    assert_eq!(runs.len(), 5000);
    assert_eq!(runs[4999]["params"]["seed"], serde_json::json!(99));
    assert!(runs[4999]["config"]
        .as_str()
        .unwrap()
        .contains("seed = 99\n"));
}

#[test]
fn past_max_job_count_runs_are_chunked_so_that_the_tasks_fit() {
    let tmp = common::tempdir();
    let spec = spec(tmp.path());
    let o = common::floatsim(&[
        "sweep",
        spec.to_str().unwrap(),
        "--slurm",
        "--dry-run",
        "--max-array-size",
        "1001",
        "--max-job-count",
        "1200",
        "--out",
        tmp.path().join("sweep").to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", common::stderr(&o));
    let text = common::stdout(&o);
    let found = arrays(&text);
    let tasks: usize = found.iter().map(|(_, a, b)| b - a + 1).sum();
    // ⌈5000 / 1200⌉ = 5 runs per task: 1000 tasks, one array.
    assert_eq!(tasks, 1000, "{text}");
    assert_eq!(found, [(0, 0, 999)]);
    assert!(text.contains("# 5000 runs, 5 per array task"), "{text}");
}

#[test]
fn an_integer_range_that_does_not_land_on_integers_is_refused_naming_the_key() {
    let tmp = common::tempdir();
    let path = tmp.path().join("spec.toml");
    std::fs::write(
        &path,
        "[base]\nduration = 0.3\n[axes]\nseed = { from = 0, to = 49, steps = 20 }\n",
    )
    .unwrap();
    let o = common::floatsim(&[
        "sweep",
        path.to_str().unwrap(),
        "--out",
        tmp.path().join("s").to_str().unwrap(),
    ]);
    assert!(!o.status.success());
    let err = common::stderr(&o);
    assert!(
        err.contains("[axes] seed: 'seed' takes whole numbers, and from = 0 to = 49 in 20 steps is not whole steps"),
        "{err}"
    );
    assert!(err.contains("steps that fit: 2, 8, 50"), "{err}");
    assert!(!tmp.path().join("s").exists(), "nothing is created");
}
