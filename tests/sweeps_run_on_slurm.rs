//! A sweep submitted to a real Slurm cluster — a single node on localhost, started here from
//! Debian's slurm-wlm and munge (which `.ci/run` installs) and stopped at the end — runs as a
//! job array and merges to the same files as the local engine, byte for byte. If the daemons
//! cannot start, the test fails with their logs: it never passes silently.

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

/// The cluster, stopped when dropped.
struct Cluster {
    dir: PathBuf,
}

impl Cluster {
    fn start(dir: &Path) -> Self {
        let o = Command::new(common::repo("tests/slurm/cluster.sh"))
            .args(["start", dir.to_str().unwrap()])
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
}

impl Drop for Cluster {
    fn drop(&mut self) {
        let _ = Command::new(common::repo("tests/slurm/cluster.sh"))
            .args(["stop", self.dir.to_str().unwrap()])
            .output();
    }
}

#[test]
fn a_sweep_on_slurm_merges_to_the_local_engines_files() {
    let tmp = common::tempdir();
    let cluster = Cluster::start(&tmp.path().join("cluster"));
    let spec = tmp.path().join("spec.toml");
    std::fs::write(
        &spec,
        "repeats = 2\n[base]\nstack = \"VS << (CMC + JOINTS)\"\nduration = 0.3\nimages = false\n\
         [axes]\nyaw_target = [0.6, 0.8]\nvs_gain = [0.2, 0.4]\n",
    )
    .unwrap();
    let local = tmp.path().join("local");
    let o = common::floatsim(&[
        "sweep",
        spec.to_str().unwrap(),
        "--jobs",
        "2",
        "--out",
        local.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", common::stderr(&o));

    let dry = Command::new(env!("CARGO_BIN_EXE_floatsim"))
        .args([
            "sweep",
            spec.to_str().unwrap(),
            "--slurm",
            "--array-chunk",
            "3",
            "--dry-run",
            "--out",
        ])
        .arg(tmp.path().join("dry"))
        .output()
        .unwrap();
    let script = String::from_utf8_lossy(&dry.stdout);
    assert!(
        script.contains("#SBATCH --array=0-2"),
        "8 runs in chunks of 3: {script}"
    );
    assert!(script.contains("sweep run-one"), "{script}");

    let remote = tmp.path().join("slurm");
    let o = Command::new(env!("CARGO_BIN_EXE_floatsim"))
        .env("SLURM_CONF", cluster.conf())
        .args([
            "sweep",
            spec.to_str().unwrap(),
            "--slurm",
            "--array-chunk",
            "3",
            "--wait",
            "--out",
        ])
        .arg(&remote)
        .output()
        .unwrap();
    let logs = std::fs::read_dir(remote.join("slurm"))
        .map(|d| {
            d.filter_map(|e| e.ok())
                .map(|e| std::fs::read_to_string(e.path()).unwrap_or_default())
                .collect::<Vec<_>>()
                .join("\n")
        })
        .unwrap_or_default();
    assert!(
        o.status.success(),
        "{}\n{}\ntask logs:\n{logs}",
        common::stdout(&o),
        common::stderr(&o)
    );
    assert!(
        common::stdout(&o).contains("submitted job array"),
        "{}",
        common::stdout(&o)
    );
    assert_eq!(
        std::fs::read_dir(remote.join("slurm")).unwrap().count(),
        3,
        "one log per array task"
    );
    for f in ["sweep.csv", "sweep.json"] {
        assert_eq!(
            std::fs::read(local.join(f)).unwrap(),
            std::fs::read(remote.join(f)).unwrap(),
            "{f}: Slurm and the local engine disagree\n{logs}"
        );
    }
    let status = common::floatsim(&["sweep", "status", remote.to_str().unwrap()]);
    assert_eq!(
        common::stdout(&status),
        "8 runs: 8 done, 0 failed, 0 missing\n"
    );
}
