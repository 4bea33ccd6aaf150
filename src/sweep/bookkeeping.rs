//! What a sweep's bookkeeping costs at scale: planning (`plan.json`), `status` and `merge` of
//! sweeps of up to 100 000 planned runs, each timed with its peak memory in its own process
//! (`/usr/bin/time`), the complete runs made from one real run's files so that only the
//! bookkeeping is measured. `floatsim bench --sweep-bookkeeping` prints them.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

/// One measured step.
#[derive(Debug, Clone, PartialEq)]
pub struct Step {
    /// What was done: "plan 100000 runs", "merge 10000 complete of 100000".
    pub what: String,
    /// Wall time [s].
    pub wall_s: f64,
    /// CPU time, user + system [s]: what the step costs whatever else the machine runs.
    pub cpu_s: f64,
    /// Peak resident memory [MiB].
    pub peak_mib: f64,
}

fn fail(what: &str, e: impl std::fmt::Display) -> String {
    format!("sweep bookkeeping bench, {what}: {e}")
}

/// Runs `exe ARGS` under `/usr/bin/time`: its wall time and peak memory.
fn timed(exe: &Path, args: &[&str], what: String) -> Result<Step, String> {
    let o = Command::new("/usr/bin/time")
        .args(["-f", "@@ %e %U %S %M"])
        .arg(exe)
        .args(args)
        .stdout(Stdio::null())
        .output()
        .map_err(|e| fail(&what, format!("/usr/bin/time (Debian's `time`): {e}")))?;
    let err = String::from_utf8_lossy(&o.stderr);
    let line = err
        .lines()
        .rev()
        .find_map(|l| l.strip_prefix("@@ "))
        .ok_or_else(|| fail(&what, format!("no figures from /usr/bin/time: {err}")))?;
    let mut f = line.split_whitespace().map(|x| x.parse::<f64>());
    let (Some(Ok(wall_s)), Some(Ok(user)), Some(Ok(system)), Some(Ok(kib))) =
        (f.next(), f.next(), f.next(), f.next())
    else {
        return Err(fail(&what, format!("unreadable: {line}")));
    };
    // A failed step would time only its error.
    if !o.status.success() {
        return Err(fail(&what, err.trim()));
    }
    Ok(Step {
        what,
        wall_s,
        cpu_s: user + system,
        peak_mib: kib / 1024.0,
    })
}

/// A grid spec of `runs` runs (`yaw_target` × `vs_gain`, 100 or 1000 levels of yaw, every one
/// with the pattern in view at its goal: a sweep of runs that cannot start is refused).
fn write_spec(dir: &Path, runs: usize) -> Result<PathBuf, String> {
    let yaws = if runs >= 100_000 { 1000 } else { 100 };
    let gains = (runs / yaws).max(2);
    let path = dir.join(format!("spec-{runs}.toml"));
    std::fs::write(
        &path,
        format!(
            "[base]\nstack = \"VS << (CMC + JOINTS)\"\nduration = 0.3\nimages = false\n[axes]\nyaw_target = {{ from = 0.1, to = 0.8, steps = {yaws} }}\nvs_gain = {{ from = 0.1, to = 0.5, steps = {gains} }}\n"
        ),
    )
    .map_err(|e| fail("spec", e))?;
    Ok(path)
}

/// Makes the first `complete` runs of the sweep in `dir` complete with the files of `real` (a
/// run directory) and each run's planned config.
fn fill(dir: &Path, real: &Path, complete: usize) -> Result<(), String> {
    let plan = crate::sweep::engine::Plan::read(dir).map_err(|e| fail("plan", e))?;
    let summary = std::fs::read(real.join("summary.json")).map_err(|e| fail("summary", e))?;
    let timing = std::fs::read(real.join("timing.json")).map_err(|e| fail("timing", e))?;
    for e in plan.runs.iter().take(complete) {
        let run = dir.join("runs").join(&e.name);
        std::fs::create_dir_all(&run).map_err(|err| fail("run dir", err))?;
        std::fs::write(run.join("config.toml"), &e.config).map_err(|err| fail("config", err))?;
        std::fs::write(run.join("summary.json"), &summary).map_err(|err| fail("summary", err))?;
        std::fs::write(run.join("timing.json"), &timing).map_err(|err| fail("timing", err))?;
    }
    Ok(())
}

/// Plans a sweep of `runs` runs into `dir/sweep-<runs>`, as `sweep --slurm --dry-run` does.
fn plan(exe: &Path, dir: &Path, runs: usize) -> Result<(PathBuf, Step), String> {
    let spec = write_spec(dir, runs)?;
    let out = dir.join(format!("sweep-{runs}"));
    let step = timed(
        exe,
        &[
            "sweep",
            spec.to_str().ok_or("a UTF-8 temp dir")?,
            "--slurm",
            "--dry-run",
            "--max-array-size",
            "1001",
            "--max-job-count",
            "10000",
            "--out",
            out.to_str().ok_or("a UTF-8 temp dir")?,
        ],
        format!("plan {runs} runs (plan.json, --dry-run)"),
    )?;
    Ok((out, step))
}

fn on(exe: &Path, verb: &str, dir: &Path, what: String) -> Result<Step, String> {
    timed(
        exe,
        &["sweep", verb, dir.to_str().ok_or("a UTF-8 temp dir")?],
        what,
    )
}

/// The bookkeeping figures, `exe` being this floatsim: planning, status and merge of 100 000
/// planned runs (10 000 of them complete), what an array task pays to read that plan, and merge of sweeps of 1 000 and 10 000 runs, all
/// complete (their ratio shows whether merge stays linear).
pub fn measure(exe: &Path) -> Result<Vec<Step>, String> {
    let tmp = tempfile::tempdir().map_err(|e| fail("temp dir", e))?;
    let dir = tmp.path();
    // One real run whose files every complete run copies.
    let one = dir.join("one.toml");
    std::fs::write(
        &one,
        "[base]\nstack = \"VS << (CMC + JOINTS)\"\nduration = 0.3\nimages = false\n[axes]\nyaw_target = [0.6]\n",
    )
    .map_err(|e| fail("spec", e))?;
    let real = dir.join("real");
    let o = Command::new(exe)
        .args([
            "sweep",
            one.to_str().ok_or("a UTF-8 temp dir")?,
            "--jobs",
            "1",
            "--out",
        ])
        .arg(&real)
        .output()
        .map_err(|e| fail("a real run", e))?;
    if !o.status.success() {
        return Err(fail("a real run", String::from_utf8_lossy(&o.stderr)));
    }
    let first = std::fs::read_dir(real.join("runs"))
        .map_err(|e| fail("a real run", e))?
        .flatten()
        .map(|e| e.path())
        .min()
        .ok_or_else(|| fail("a real run", "no run directory"))?;
    let mut steps = Vec::new();
    let (big, step) = plan(exe, dir, 100_000)?;
    steps.push(step);
    steps.push(on(
        exe,
        "status",
        &big,
        "status of 100000 planned, none run".into(),
    )?);
    fill(&big, &first, 10_000)?;
    steps.push(on(
        exe,
        "status",
        &big,
        "status of 100000 planned, 10000 complete".into(),
    )?);
    steps.push(on(
        exe,
        "merge",
        &big,
        "merge of 100000 planned, 10000 complete".into(),
    )?);
    // What every array task pays before its runs: reading the plan (run 0 is complete: skipped).
    steps.push(timed(
        exe,
        &[
            "sweep",
            "run-one",
            big.to_str().ok_or("a UTF-8 temp dir")?,
            "--index",
            "0",
        ],
        "run-one's plan.json read, 100000 planned".into(),
    )?);
    for runs in [1000, 10_000] {
        let (d, _) = plan(exe, dir, runs)?;
        fill(&d, &first, runs)?;
        steps.push(on(
            exe,
            "merge",
            &d,
            format!("merge of {runs} complete runs"),
        )?);
    }
    Ok(steps)
}
