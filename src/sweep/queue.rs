//! The Slurm queue of a sweep: its arrays submitted with `sbatch` (each script kept in
//! `sbatch/`, each job id in `sbatch/jobs.txt`), and which of them `squeue` still holds.

use std::io::Write as _;
use std::path::Path;
use std::process::Command;

use crate::sweep::arrays::JobArray;

/// Submits `script` (the sbatch script of `array`) from the sweep in `dir`: its job id.
pub fn sbatch(dir: &Path, array: &JobArray, script: &str) -> Result<String, String> {
    let scripts = dir.join("sbatch");
    std::fs::create_dir_all(&scripts).map_err(|e| format!("'{}': {e}", scripts.display()))?;
    // A new file per submission: a resubmission keeps the scripts that ran before.
    let path = (1..)
        .map(|n| scripts.join(format!("{n:03}-offset-{}.sbatch", array.offset)))
        .find(|p| !p.exists())
        .expect("a free name");
    crate::report::atomic::write_atomic(&path, script.as_bytes()).map_err(|e| e.to_string())?;
    let o = Command::new("sbatch")
        .arg("--parsable")
        .arg(&path)
        .output()
        .map_err(|e| {
            if e.kind() == std::io::ErrorKind::NotFound {
                "sbatch is not on PATH: is Slurm installed and this a submit host?".to_string()
            } else {
                format!("cannot run sbatch: {e}")
            }
        })?;
    if !o.status.success() {
        return Err(format!(
            "sbatch failed ({}): {}",
            o.status,
            String::from_utf8_lossy(&o.stderr).trim()
        ));
    }
    // `--parsable` prints `id` or `id;cluster`.
    let out = String::from_utf8_lossy(&o.stdout);
    let job = out.trim().split(';').next().unwrap_or_default().to_string();
    if job.is_empty() || !job.chars().all(|c| c.is_ascii_digit()) {
        return Err(format!(
            "sbatch {}: no job id in its output '{}'",
            path.display(),
            out.trim()
        ));
    }
    let jobs = scripts.join("jobs.txt");
    std::fs::OpenOptions::new()
        .create(true)
        .append(true)
        .open(&jobs)
        .and_then(|mut f| f.write_all(format!("{job}\n").as_bytes()))
        .map_err(|e| format!("'{}': {e}", jobs.display()))?;
    Ok(job)
}

/// The job ids of every array submitted from the sweep in `dir`.
pub fn submitted(dir: &Path) -> Vec<String> {
    std::fs::read_to_string(dir.join("sbatch").join("jobs.txt"))
        .map(|t| t.lines().map(str::to_string).collect())
        .unwrap_or_default()
}

/// Those of `jobs` (array job ids) with a task still pending, running or completing.
pub fn queued(jobs: &[String]) -> Result<Vec<String>, String> {
    if jobs.is_empty() {
        return Ok(Vec::new());
    }
    let squeue = |ids: &str| -> Result<Option<String>, String> {
        let o = Command::new("squeue")
            .args(["-h", "-o", "%F", "-j", ids])
            .output()
            .map_err(|e| format!("running squeue: {e}"))?;
        let err = String::from_utf8_lossy(&o.stderr);
        if o.status.success() {
            Ok(Some(String::from_utf8_lossy(&o.stdout).into_owned()))
        } else if err.contains("Invalid job id") {
            // Ended so long ago that the controller forgot it.
            Ok(None)
        } else {
            Err(format!("squeue -j {ids}: {}", err.trim()))
        }
    };
    let listed = match squeue(&jobs.join(","))? {
        Some(out) => out,
        // One forgotten id fails the whole query: ask for each.
        None => {
            let mut out = String::new();
            for j in jobs {
                out.push_str(&squeue(j)?.unwrap_or_default());
            }
            out
        }
    };
    Ok(jobs
        .iter()
        .filter(|j| listed.lines().any(|l| l.trim() == j.as_str()))
        .cloned()
        .collect())
}

/// Waits until `squeue` holds no task of `jobs`.
pub fn wait(jobs: &[String]) -> Result<(), String> {
    while !queued(jobs)?.is_empty() {
        std::thread::sleep(std::time::Duration::from_secs(1));
    }
    Ok(())
}
