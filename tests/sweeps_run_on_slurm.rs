//! A sweep submitted to a real Slurm cluster — three nodes on localhost (Debian's slurmd runs
//! several on one host), started here from Debian's slurm-wlm and munge (which `.ci/run`
//! installs) and stopped at the end — runs as several job arrays when `MaxArraySize` is small,
//! spreads over the nodes, survives losing a node mid-array or an array task cancelled
//! mid-run (`sweep resubmit` runs what is missing; `sweep status` names the runs lost, cancelled
//! and redone) and merges to the same files as the
//! local pool, byte for byte. If the daemons cannot start, the tests fail with their logs: they
//! never pass silently.

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::Mutex;

/// One cluster at a time: they share the ports.
static PORTS: Mutex<()> = Mutex::new(());

/// The cluster, stopped when dropped.
struct Cluster {
    dir: PathBuf,
}

impl Cluster {
    fn start(dir: &Path, max_array_size: usize) -> Self {
        let o = Command::new(common::repo("tests/slurm/cluster.sh"))
            .args(["start", dir.to_str().unwrap(), &max_array_size.to_string()])
            .output()
            .expect("bash runs tests/slurm/cluster.sh");
        assert!(
            o.status.success(),
            "the Slurm cluster did not start (needs root, slurm-wlm and munge: .ci/run installs them):\n{}\n{}",
            String::from_utf8_lossy(&o.stdout),
            String::from_utf8_lossy(&o.stderr)
        );
        Cluster {
            dir: dir.to_path_buf(),
        }
    }

    fn conf(&self) -> PathBuf {
        self.dir.join("slurm.conf")
    }

    /// Loses `node` as a crash would: its slurmd, job steps and tasks killed outright.
    fn kill_node(&self, node: &str) {
        let o = Command::new(common::repo("tests/slurm/cluster.sh"))
            .args(["kill-node", self.dir.to_str().unwrap(), node])
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }

    /// `floatsim ARGS` as a client of this cluster.
    fn floatsim(&self, args: &[&str]) -> Output {
        Command::new(env!("CARGO_BIN_EXE_floatsim"))
            .env("SLURM_CONF", self.conf())
            .args(args)
            .output()
            .unwrap()
    }
}

impl Drop for Cluster {
    fn drop(&mut self) {
        let _ = Command::new(common::repo("tests/slurm/cluster.sh"))
            .args(["stop", self.dir.to_str().unwrap()])
            .output();
    }
}

fn write_spec(path: &Path, axes: &str, duration: f64) {
    std::fs::write(
        path,
        format!(
            "repeats = 2\n[base]\nstack = \"VS << (CMC + JOINTS)\"\nduration = {duration}\nimages = false\n[axes]\n{axes}"
        ),
    )
    .unwrap();
}

/// The local pool's sweep of `spec` into `out`.
fn local(spec: &Path, out: &Path) {
    let o = common::floatsim(&[
        "sweep",
        spec.to_str().unwrap(),
        "--jobs",
        "2",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", common::stderr(&o));
}

/// Every array task's log, for failure messages.
fn task_logs(dir: &Path) -> String {
    std::fs::read_dir(dir.join("slurm"))
        .map(|d| {
            d.filter_map(|e| e.ok())
                .map(|e| std::fs::read_to_string(e.path()).unwrap_or_default())
                .collect::<Vec<_>>()
                .join("\n")
        })
        .unwrap_or_default()
}

fn assert_same_merge(local: &Path, remote: &Path) {
    for f in ["sweep.csv", "sweep.json"] {
        assert_eq!(
            std::fs::read(local.join(f)).unwrap(),
            std::fs::read(remote.join(f)).unwrap(),
            "{f}: Slurm and the local pool disagree\n{}",
            task_logs(remote)
        );
    }
}

/// The attempts files of a sweep: the text of each run's.
fn attempts(dir: &Path) -> Vec<String> {
    std::fs::read_dir(dir.join("attempts"))
        .map(|d| {
            d.filter_map(|e| e.ok())
                .map(|e| std::fs::read_to_string(e.path()).unwrap_or_default())
                .collect()
        })
        .unwrap_or_default()
}

#[test]
fn a_sweep_past_max_array_size_runs_as_several_arrays_over_three_nodes_and_merges_to_the_local_pools_files(
) {
    let _one = PORTS.lock().unwrap_or_else(|p| p.into_inner());
    let tmp = common::tempdir();
    let cluster = Cluster::start(&tmp.path().join("cluster"), 5);
    let spec = tmp.path().join("spec.toml");
    write_spec(
        &spec,
        "yaw_target = [0.6, 0.7, 0.8]\nvs_gain = [0.2, 0.4]\n",
        0.3,
    );
    let local_dir = tmp.path().join("local");
    local(&spec, &local_dir);

    // The limits come from the cluster (`scontrol show config`): 12 tasks, indices below 5.
    let dry = tmp.path().join("dry");
    let o = cluster.floatsim(&[
        "sweep",
        spec.to_str().unwrap(),
        "--slurm",
        "--dry-run",
        "--out",
        dry.to_str().unwrap(),
    ]);
    let script = common::stdout(&o);
    assert!(o.status.success(), "{}", common::stderr(&o));
    let arrays: Vec<&str> = script
        .lines()
        .filter(|l| l.starts_with("#SBATCH --array="))
        .collect();
    assert_eq!(
        arrays,
        [
            "#SBATCH --array=0-4",
            "#SBATCH --array=0-4",
            "#SBATCH --array=0-1"
        ],
        "{script}"
    );
    for offset in [0, 5, 10] {
        assert!(
            script.contains(&format!("--index \"$(({offset} + SLURM_ARRAY_TASK_ID))\"")),
            "{script}"
        );
    }

    let remote = tmp.path().join("slurm");
    let o = cluster.floatsim(&[
        "sweep",
        spec.to_str().unwrap(),
        "--slurm",
        "--wait",
        "--out",
        remote.to_str().unwrap(),
    ]);
    assert!(
        o.status.success(),
        "{}\n{}\ntask logs:\n{}",
        common::stdout(&o),
        common::stderr(&o),
        task_logs(&remote)
    );
    assert!(
        common::stdout(&o).contains("submitted 3 job arrays"),
        "{}",
        common::stdout(&o)
    );
    assert_eq!(
        std::fs::read_dir(remote.join("slurm")).unwrap().count(),
        12,
        "one log per array task"
    );
    let nodes: std::collections::BTreeSet<String> = attempts(&remote)
        .iter()
        .flat_map(|a| a.lines().map(str::to_string).collect::<Vec<_>>())
        .filter_map(|l| {
            l.strip_prefix("started on node ")
                .and_then(|w| w.split(',').next())
                .map(str::to_string)
        })
        .collect();
    assert_eq!(
        nodes.into_iter().collect::<Vec<_>>(),
        ["n1", "n2", "n3"],
        "the tasks ran on every node"
    );
    assert_same_merge(&local_dir, &remote);
    let status = common::floatsim(&["sweep", "status", remote.to_str().unwrap()]);
    assert_eq!(
        common::stdout(&status),
        "12 runs: 12 done, 0 failed, 0 missing\n"
    );
}

#[test]
fn a_node_lost_mid_array_is_resubmitted_and_the_sweep_completes_to_the_same_bytes() {
    let _one = PORTS.lock().unwrap_or_else(|p| p.into_inner());
    let tmp = common::tempdir();
    let cluster = Cluster::start(&tmp.path().join("cluster"), 5);
    let spec = tmp.path().join("spec.toml");
    // 6 runs in two arrays (5 + 1), long enough to be caught running.
    write_spec(&spec, "yaw_target = [0.6, 0.7, 0.8]\n", 1.5);
    let local_dir = tmp.path().join("local");
    local(&spec, &local_dir);

    let remote = tmp.path().join("slurm");
    let sweep = Command::new(env!("CARGO_BIN_EXE_floatsim"))
        .env("SLURM_CONF", cluster.conf())
        .args([
            "sweep",
            spec.to_str().unwrap(),
            "--slurm",
            "--wait",
            "--out",
        ])
        .arg(&remote)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // Lose n2 while one of its runs is under way (started, not ended).
    let started = std::time::Instant::now();
    let running_on_n2 = || {
        attempts(&remote).iter().any(|a| {
            a.lines()
                .last()
                .is_some_and(|l| l.starts_with("started on node n2,"))
        })
    };
    while !running_on_n2() {
        assert!(
            started.elapsed().as_secs() < 120,
            "no run started on n2\n{}",
            task_logs(&remote)
        );
        std::thread::sleep(std::time::Duration::from_millis(100));
    }
    cluster.kill_node("n2");
    let o = sweep.wait_with_output().unwrap();
    let err = common::stderr(&o);
    assert!(!o.status.success(), "{}", common::stdout(&o));
    assert!(
        err.contains("1 of 6 runs are missing") && err.contains("floatsim sweep resubmit"),
        "{err}"
    );
    let status = cluster.floatsim(&["sweep", "status", remote.to_str().unwrap()]);
    let text = common::stdout(&status);
    assert!(
        text.starts_with("6 runs: 5 done, 0 failed, 1 missing\n1 run started and not finished (lost, or still running): run ")
            && text.contains("(on node n2, job "),
        "{text}"
    );

    let o = cluster.floatsim(&["sweep", "resubmit", remote.to_str().unwrap(), "--wait"]);
    assert!(
        o.status.success(),
        "{}\n{}\n{}",
        common::stdout(&o),
        common::stderr(&o),
        task_logs(&remote)
    );
    assert!(
        common::stdout(&o).contains("1 of 6 array tasks have runs that are not complete"),
        "{}",
        common::stdout(&o)
    );
    let status = cluster.floatsim(&["sweep", "status", remote.to_str().unwrap()]);
    let text = common::stdout(&status);
    assert!(
        text.starts_with("6 runs: 6 done, 0 failed, 0 missing\n1 run lost and redone: run ")
            && text.contains("(lost on node n2, job "),
        "{text}"
    );
    // Redone on a node that is still up.
    let redone: Vec<String> = attempts(&remote)
        .into_iter()
        .filter(|a| a.matches("started on").count() == 2)
        .collect();
    assert_eq!(redone.len(), 1, "{redone:?}");
    assert!(
        !redone[0].lines().nth(1).unwrap().contains("node n2"),
        "{redone:?}"
    );
    assert_same_merge(&local_dir, &remote);
}

#[test]
fn a_task_cancelled_mid_run_is_named_by_status_and_resubmitted_to_the_same_bytes() {
    let _one = PORTS.lock().unwrap_or_else(|p| p.into_inner());
    let tmp = common::tempdir();
    let cluster = Cluster::start(&tmp.path().join("cluster"), 5);
    let spec = tmp.path().join("spec.toml");
    write_spec(&spec, "yaw_target = [0.6, 0.7, 0.8]\n", 1.5);
    let local_dir = tmp.path().join("local");
    local(&spec, &local_dir);

    let remote = tmp.path().join("slurm");
    let sweep = Command::new(env!("CARGO_BIN_EXE_floatsim"))
        .env("SLURM_CONF", cluster.conf())
        .args([
            "sweep",
            spec.to_str().unwrap(),
            "--slurm",
            "--wait",
            "--out",
        ])
        .arg(&remote)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // `scancel` one array task while its run is under way (started, not ended).
    let started = std::time::Instant::now();
    let job = loop {
        let running = attempts(&remote).iter().find_map(|a| {
            a.lines()
                .last()
                .and_then(|l| l.strip_prefix("started on node "))
                .and_then(|l| l.split_once(", job "))
                .map(|(_, job)| job.to_string())
        });
        if let Some(job) = running {
            break job;
        }
        assert!(
            started.elapsed().as_secs() < 120,
            "no run started\n{}",
            task_logs(&remote)
        );
        std::thread::sleep(std::time::Duration::from_millis(100));
    };
    let o = Command::new("scancel")
        .env("SLURM_CONF", cluster.conf())
        .arg(&job)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", common::stderr(&o));
    let o = sweep.wait_with_output().unwrap();
    assert!(!o.status.success(), "{}", common::stdout(&o));
    let status = cluster.floatsim(&["sweep", "status", remote.to_str().unwrap()]);
    let text = common::stdout(&status);
    assert!(
        text.starts_with("6 runs: 5 done, 0 failed, 1 missing\n1 run interrupted by a signal (scancel, a node's shutdown) and not finished: run ")
            && text.contains(&format!(", job {job})")),
        "{text}"
    );

    let o = cluster.floatsim(&["sweep", "resubmit", remote.to_str().unwrap(), "--wait"]);
    assert!(
        o.status.success(),
        "{}\n{}\n{}",
        common::stdout(&o),
        common::stderr(&o),
        task_logs(&remote)
    );
    let status = cluster.floatsim(&["sweep", "status", remote.to_str().unwrap()]);
    assert_eq!(
        common::stdout(&status),
        "6 runs: 6 done, 0 failed, 0 missing\n"
    );
    assert_same_merge(&local_dir, &remote);
}
