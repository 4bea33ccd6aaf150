//! A failed submission leaves nothing half-made: `--slurm` without `sbatch` on PATH, or with an
//! sbatch that refuses the job, leaves no sweep directory when it made one, and leaves a resumed
//! one as it was and says that it is resumable.

mod common;

use std::path::Path;
use std::process::Command;

const SPEC: &str = "[base]\nstack = \"VS << (CMC + JOINTS)\"\nduration = 0.02\nimages = false\n[axes]\nyaw_target = [0.6, 0.8]\n";

fn submit(spec: &Path, out: &Path, path: &str) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_floatsim"))
        .env("PATH", path)
        // The cluster's limits given: without scontrol floatsim would say it assumes defaults.
        .args(["sweep", spec.to_str().unwrap(), "--slurm"])
        .args([
            "--max-array-size",
            "1001",
            "--max-job-count",
            "10000",
            "--out",
        ])
        .arg(out)
        .output()
        .unwrap()
}

#[test]
fn no_sbatch_on_path_leaves_no_sweep_directory() {
    let tmp = common::tempdir();
    let spec = tmp.path().join("spec.toml");
    std::fs::write(&spec, SPEC).unwrap();
    let out = tmp.path().join("s");
    let empty = tmp.path().join("bin");
    std::fs::create_dir(&empty).unwrap();
    let o = submit(&spec, &out, empty.to_str().unwrap());
    assert_eq!(
        common::stderr(&o),
        format!(
            "floatsim: error: sbatch is not on PATH: is Slurm installed and this a submit host?; nothing was submitted, and nothing is left in {}\n",
            out.display()
        )
    );
    assert_eq!(common::exit_code(&o), 1);
    assert!(!out.exists(), "{:?}", common::file_names(&out));
}

#[test]
fn a_refused_submission_leaves_nothing_new_and_a_resumed_directory_as_it_was() {
    let tmp = common::tempdir();
    let spec = tmp.path().join("spec.toml");
    std::fs::write(&spec, SPEC).unwrap();
    let bin = tmp.path().join("bin");
    std::fs::create_dir(&bin).unwrap();
    let sbatch = bin.join("sbatch");
    std::fs::write(
        &sbatch,
        "#!/bin/sh\necho 'sbatch: error: Batch job submission failed: Invalid partition name specified' >&2\nexit 1\n",
    )
    .unwrap();
    std::fs::set_permissions(&sbatch, std::os::unix::fs::PermissionsExt::from_mode(0o755)).unwrap();
    let path = format!("{}:/usr/bin:/bin", bin.display());
    let out = tmp.path().join("s");
    let o = submit(&spec, &out, &path);
    assert_eq!(
        common::stderr(&o),
        format!(
            "floatsim: error: sbatch failed (exit status: 1): sbatch: error: Batch job submission failed: Invalid partition name specified; nothing was submitted, and nothing is left in {}\n",
            out.display()
        )
    );
    assert_eq!(common::exit_code(&o), 1);
    assert!(!out.exists(), "{:?}", common::file_names(&out));

    // A directory with a run done: the failure leaves it whole, and says how to go on.
    let o = common::floatsim(&[
        "sweep",
        spec.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", common::stderr(&o));
    let before = common::file_names(&out);
    let o = submit(&spec, &out, &path);
    assert_eq!(
        common::stderr(&o),
        format!(
            "floatsim: error: sbatch failed (exit status: 1): sbatch: error: Batch job submission failed: Invalid partition name specified; nothing was submitted: {0} is as it was, and resumable with floatsim sweep {1} --slurm --out {0}\n",
            out.display(),
            spec.display()
        )
    );
    assert_eq!(common::exit_code(&o), 1);
    let mut after = common::file_names(&out);
    // The script and the log directory of the attempt are the only additions.
    // The refused script stays in sbatch/ for a look; nothing else is new.
    after.retain(|f| f != "sweep.sbatch" && f != "slurm" && f != "sbatch");
    assert_eq!(after, before);
    let status = common::floatsim(&["sweep", "status", out.to_str().unwrap()]);
    assert_eq!(
        common::stdout(&status),
        "2 runs: 2 done, 0 failed, 0 missing\n"
    );
}
