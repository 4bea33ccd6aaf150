//! Throughput of a small sweep on a local pool of workers, for `floatsim bench`.

use std::path::Path;
use std::sync::atomic::AtomicBool;
use std::time::Instant;

/// Runs per wall second of a sweep of `runs` default runs of `duration` simulated seconds
/// (images off, seeds 0 to runs − 1) on `jobs` workers, into the new directory `out`.
pub fn runs_per_s(
    out: &Path,
    runs: usize,
    duration: f64,
    jobs: usize,
    workers: super::engine::Workers,
) -> Result<f64, String> {
    let spec = format!(
        "repeats = {runs}\n[base]\nduration = {duration}\nimages = false\n[axes]\nyaw_target = [0.8]\n"
    );
    let sweep =
        super::spec::Sweep::parse(&spec, &out.with_extension("toml")).map_err(|e| e.to_string())?;
    let plan = super::engine::prepare(&sweep, &spec, out, 1).map_err(|e| e.to_string())?;
    let never = AtomicBool::new(false);
    let started = Instant::now();
    super::engine::run_local(out, &plan, jobs, workers, &never, &|_, _| {})
        .map_err(|e| e.to_string())?;
    Ok(plan.runs.len() as f64 / started.elapsed().as_secs_f64())
}
