//! Every value floatsim writes into `sweep.sbatch` reaches sbatch and bash exactly as given, or is
//! refused before anything is written: a sweep directory whose name holds quotes, `$(...)`,
//! backticks, `;`, `#`, `%` and spaces is the directory Slurm logs into and the task runs, and no
//! command in the name runs; a newline, a carriage return or a tab is refused by position.

mod common;

use std::path::Path;
use std::process::Command;

const SPEC: &str = "[base]\nstack = \"VS << (CMC + JOINTS)\"\nduration = 0.02\nimages = false\n[axes]\nyaw_target = [0.6, 0.8]\n";

fn dry_run(spec: &Path, out: &Path) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_floatsim"))
        .args(["sweep", spec.to_str().unwrap(), "--slurm", "--dry-run"])
        // The cluster's limits given: without scontrol floatsim would say it assumes defaults.
        .args(["--max-array-size", "1001", "--max-job-count", "10000"])
        .arg("--out")
        .arg(out)
        .output()
        .unwrap()
}

#[test]
fn a_hostile_directory_name_is_the_one_sbatch_logs_into_and_the_one_the_task_runs() {
    let tmp = common::tempdir();
    let spec = tmp.path().join("spec.toml");
    std::fs::write(&spec, SPEC).unwrap();
    let marker = tmp.path().join("PWNED");
    // Run where the marker is: each command here would make it. (A backslash is refused in
    // the log directory, see below.)
    let name = "h a'b\"c$(touch PWNED)`touch PWNED`;touch PWNED #d%Ae|&*?$HOME";
    let out = tmp.path().join(name);
    let o = dry_run(&spec, &out);
    assert_eq!(common::exit_code(&o), 0, "{}", common::stderr(&o));
    // The one array's script, after the dry run's `# array 1 of 1` line.
    let printed = common::stdout(&o);
    let script = printed
        .split_once('\n')
        .filter(|(head, _)| head.starts_with("# array"))
        .map_or(printed.clone(), |(_, rest)| rest.to_string());
    let path = tmp.path().join("s.sbatch");
    std::fs::write(&path, &script).unwrap();

    // sbatch's own parser: with a cluster that does not answer, it still reads the #SBATCH
    // lines and prints the options it found before it gives up.
    let conf = tmp.path().join("slurm.conf");
    std::fs::write(
        &conf,
        "ClusterName=t\nSlurmctldHost=localhost\nSlurmctldPort=1\nNodeName=localhost CPUs=1\nPartitionName=p Nodes=localhost\n",
    )
    .unwrap();
    let parsed = Command::new("sbatch")
        .current_dir(tmp.path())
        .env("SLURM_CONF", &conf)
        .args(["-vv", "--partition=p"])
        .arg(&path)
        .output()
        .expect("sbatch runs (slurm-client: .ci/run installs it)");
    let parsed = String::from_utf8_lossy(&parsed.stderr).to_string();
    // %% is sbatch's own escape of a %, expanded to one when the task's log is named.
    let expected = format!(
        "output              : {}/slurm/%A_%a.out\n",
        out.display().to_string().replace('%', "%%")
    );
    assert!(
        parsed.contains(&expected),
        "expected {expected:?} in:\n{parsed}\nscript:\n{script}"
    );
    assert!(
        parsed.contains("job-name            : floatsim-sweep"),
        "{parsed}"
    );
    assert!(parsed.contains("array               : 0-1"), "{parsed}");
    assert!(!marker.exists());

    // bash: the task runs exactly that directory's run, and nothing else.
    let task = Command::new("bash")
        .current_dir(tmp.path())
        .arg(&path)
        .env("SLURM_ARRAY_TASK_ID", "1")
        .output()
        .unwrap();
    assert_eq!(
        common::stdout(&task),
        "run 1: done\n",
        "{}",
        common::stderr(&task)
    );
    assert!(
        out.join("runs/0001-yaw_target=0.8/summary.json").is_file(),
        "{:?}",
        common::file_names(&out)
    );
    assert!(!marker.exists(), "a command in the directory's name ran");
}

#[test]
fn line_breaks_and_control_characters_are_refused_by_position_before_anything_is_written() {
    let tmp = common::tempdir();
    let spec = tmp.path().join("spec.toml");
    std::fs::write(&spec, SPEC).unwrap();
    for (name, what) in [
        ("a\nb", "a newline at byte"),
        ("a\rb", "a carriage return at byte"),
        ("a\tb", "a tab at byte"),
        ("a\u{1b}b", "the control character U+001B at byte"),
    ] {
        let out = tmp.path().join(name);
        let o = dry_run(&spec, &out);
        let at = out.to_str().unwrap().len() - 2;
        assert_eq!(
            common::stderr(&o),
            format!(
                "floatsim: error: --out '{}' has {what} {at}: no quoting carries it through sweep.sbatch's lines; choose a value without control characters\n",
                out.to_str().unwrap().escape_debug()
            )
        );
        assert_eq!(common::exit_code(&o), 1);
        assert_eq!(common::stdout(&o), "");
        assert!(!out.exists(), "{name:?}: a directory was made");
    }
    let out = tmp.path().join("back\\slash");
    let o = dry_run(&spec, &out);
    assert_eq!(
        common::stderr(&o),
        format!(
            "floatsim: error: --out '{}' has a backslash at byte {}: sbatch would then not expand %A and %a in the tasks' log names; choose a directory without one\n",
            out.display(),
            out.to_str().unwrap().len() - 6
        )
    );
    assert_eq!(common::exit_code(&o), 1);
    assert!(!out.exists());
}

#[test]
fn partition_and_time_are_checked_before_they_reach_the_script() {
    let tmp = common::tempdir();
    let spec = tmp.path().join("spec.toml");
    std::fs::write(&spec, SPEC).unwrap();
    let out = tmp.path().join("s");
    for (flag, value, message) in [
        (
            "--partition",
            "p\n#SBATCH --wrap=x",
            "floatsim: error: --partition 'p\n#SBATCH --wrap=x': letters, digits, '_', '-' and '.' only\n",
        ),
        (
            "--time",
            "1;touch x",
            "floatsim: error: --time '1;touch x': Slurm's time format, e.g. 30, 00:30:00 or 1-00:00:00\n",
        ),
    ] {
        let o = Command::new(env!("CARGO_BIN_EXE_floatsim"))
            .args(["sweep", spec.to_str().unwrap(), "--slurm", "--dry-run", flag, value])
            .args(["--max-array-size", "1001", "--max-job-count", "10000"])
            .arg("--out")
            .arg(&out)
            .output()
            .unwrap();
        assert_eq!(common::stderr(&o), message);
        assert_eq!(common::exit_code(&o), 1);
        assert!(!out.exists());
    }
}
