//! `floatsim bench`: timings of every piece of a run and of whole experiments.

use std::path::PathBuf;

use anyhow::{bail, Result};

use floatsim::runs::bench::ratios::{self, SweepScaling};
use floatsim::runs::bench::robot::RobotTick;
use floatsim::runs::bench::{run_suite, BenchReport};

#[derive(Debug, clap::Args)]
pub struct Args {
    /// Print JSON instead of a table.
    #[arg(long)]
    json: bool,
    /// Skip the timing of a whole `reproduce` (about a minute).
    #[arg(long)]
    quick: bool,
    /// Samples per workload (the render and features workloads take a tenth).
    #[arg(long, default_value_t = 2000)]
    samples: usize,
    /// Time a sweep's bookkeeping instead: plan, status and merge of 100 000 planned runs,
    /// merge of 1 000 and 10 000 complete ones, each with its peak memory (a few minutes).
    #[arg(long, conflicts_with_all = ["json", "quick"])]
    sweep_bookkeeping: bool,
    /// Time only the control tick with SCA of this robot profile (TOML) against COMAN's, and
    /// print their ratio.
    #[arg(long, value_name = "PROFILE", conflicts_with_all = ["quick", "sweep_bookkeeping"])]
    robot: Option<PathBuf>,
    /// Time only a sweep's throughput with one worker, two worker processes and two worker
    /// threads (`ratios.sweep` of `--json`; about a minute).
    #[arg(long, conflicts_with_all = ["quick", "sweep_bookkeeping", "robot"])]
    sweep_scaling: bool,
}

pub fn run(a: Args) -> Result<()> {
    if a.samples < 10 {
        bail!(
            "--samples {}: at least 10 are needed for percentiles",
            a.samples
        );
    }
    if let Some(profile) = &a.robot {
        return print_robot(
            &floatsim::runs::bench::robot::measure(profile, a.samples)?,
            a.json,
        );
    }
    let exe = std::env::current_exe()?;
    if a.sweep_scaling {
        let w = sweep_scaling(&floatsim::sweep::worker_process::this_binary()?)?;
        if a.json {
            super::outln!("{}", serde_json::to_string_pretty(&w)?);
        } else {
            print_sweep_scaling(&w)?;
        }
        return Ok(());
    }
    if a.sweep_bookkeeping {
        return super::sweep::print_bookkeeping(&exe);
    }
    let mut report = run_suite(a.samples, (!a.quick).then_some(exe.as_path()))?;
    // The lockstep protocol's own cost: one tick's message to a client process and back.
    let setup = floatsim::config::setup::Setup::new(Default::default())?;
    let trip = floatsim::runs::bench::lockstep::round_trip(&exe, &setup, a.samples)?;
    report.workloads.push(("lockstep_round_trip", trip));
    report.ratios.sweep = Some(sweep_scaling(
        &floatsim::sweep::worker_process::this_binary()?,
    )?);
    let python = super::python_bench::measure();
    if a.json {
        return print_json(&report, &python);
    }
    print_table(&report, &python)
}

/// A sweep of short runs with one worker in this process, two in worker processes and two
/// worker threads of this process, alternating, the faster of each; after an untimed sweep of
/// each, which
/// leaves each worker its GL context (its shaders compiled) and its libraries loaded: what a
/// sweep's workers have after their first runs.
fn sweep_scaling(exe: &std::path::Path) -> Result<SweepScaling> {
    use floatsim::sweep::engine::Workers;
    let tmp = tempfile::tempdir()?;
    let sweep = |name: String, jobs, workers| {
        floatsim::sweep::throughput::runs_per_s(
            &tmp.path().join(name),
            ratios::SWEEP_RUNS,
            ratios::SWEEP_RUN_S,
            jobs,
            workers,
        )
        .map_err(anyhow::Error::msg)
    };
    let ways = [
        (1, Workers::Threads),
        (2, Workers::Processes(exe)),
        (2, Workers::Threads),
    ];
    for (k, &(jobs, workers)) in ways.iter().enumerate() {
        sweep(format!("warm-up-{k}"), jobs, workers)?;
    }
    let mut best = [0.0f64; 3];
    for round in 0..ratios::SWEEP_REPEATS {
        for (k, &(jobs, workers)) in ways.iter().enumerate() {
            best[k] = best[k].max(sweep(format!("sweep{k}-{round}"), jobs, workers)?);
        }
    }
    floatsim::sweep::worker_process::WorkerProcess::end_idle();
    let [one, two, two_threads] = best;
    Ok(SweepScaling {
        jobs1_runs_per_s: one,
        jobs2_runs_per_s: two,
        jobs2_over_jobs1: two / one,
        jobs2_threads_runs_per_s: two_threads,
        jobs2_threads_over_jobs1: two_threads / one,
        compute_loop_jobs2_over_jobs1: ratios::compute_loop_scaling(),
        memory_loop_jobs2_over_jobs1: ratios::memory_loop_scaling(),
    })
}

/// The sweep scaling's sentence.
fn print_sweep_scaling(w: &SweepScaling) -> Result<()> {
    super::outln!(
        "sweep of {} runs of {} s: {:.2} runs/s with --jobs 1 (in this process), {:.2} with --jobs 2 (two worker processes; {:.2}×), {:.2} with two worker threads instead ({:.2}×); each the best of {} alternating, after a first sweep that made its workers' GL contexts (on this machine two threads of arithmetic alone give {:.2}×, of 2 MB copies {:.2}×)",
        ratios::SWEEP_RUNS,
        ratios::SWEEP_RUN_S,
        w.jobs1_runs_per_s,
        w.jobs2_runs_per_s,
        w.jobs2_over_jobs1,
        w.jobs2_threads_runs_per_s,
        w.jobs2_threads_over_jobs1,
        ratios::SWEEP_REPEATS,
        w.compute_loop_jobs2_over_jobs1,
        w.memory_loop_jobs2_over_jobs1
    );
    Ok(())
}

/// The report as one JSON object, the Python peers' timings under `python`.
fn print_json(
    report: &BenchReport,
    python: &std::result::Result<serde_json::Value, String>,
) -> Result<()> {
    let mut map = serde_json::Map::new();
    if let Ok(p) = python {
        map.insert("python".into(), p.clone());
    }
    for (name, s) in &report.workloads {
        map.insert(name.to_string(), serde_json::to_value(s)?);
    }
    map.insert(
        "experiment".into(),
        serde_json::json!({
            "median_us": report.experiment_us_per_sim_s,
            "samples": 1,
            "realtime_factor": report.realtime_factor,
            "reproduce_wall_s": report.reproduce_wall_s,
            "reproduce_overhead_ratio": report.reproduce_overhead_ratio,
            "control_tick_in_run_us": report.control_tick_in_run_us,
            "max_control_tick_after_1s_us": report.max_control_tick_after_1s_us,
            "stages": report.breakdown.stages,
            "floor_ratio": report.breakdown.floor_ratio,
        }),
    );
    map.insert("ratios".into(), serde_json::to_value(&report.ratios)?);
    super::outln!("{}", serde_json::to_string_pretty(&map)?);
    Ok(())
}

/// The report as a table of workloads, then a sentence per figure.
fn print_table(
    report: &BenchReport,
    python: &std::result::Result<serde_json::Value, String>,
) -> Result<()> {
    super::outln!(
        "{:<18} {:>12} {:>12} {:>12}",
        "workload",
        "median [µs]",
        "p90 [µs]",
        "p99 [µs]"
    );
    for (name, s) in &report.workloads {
        super::outln!(
            "{:<18} {:>12.1} {:>12.1} {:>12.1}",
            name,
            s.median_us,
            s.p90_us,
            s.p99_us
        );
    }
    let median = |name: &str| {
        report
            .workloads
            .iter()
            .find(|(n, _)| *n == name)
            .map_or(f64::NAN, |(_, s)| s.median_us)
    };
    super::outln!(
        "lockstep protocol: a tick's round trip is {:.0} % of a physics step (medians)",
        100.0 * median("lockstep_round_trip") / median("physics_step")
    );
    super::python_bench::print(python)?;
    let realtime = report.realtime_factor;
    super::outln!(
        "experiment: default S_VS-P-CMC at {realtime:.1}× real time (wall per simulated second {:.0} ms)",
        1000.0 / realtime
    );
    let t = &report.control_tick_in_run_us;
    super::outln!(
        "control ticks in that run: median {:.1} µs, p90 {:.1}, p99 {:.1}, max {:.1} (after the first second {:.1})",
        t.median, t.p90, t.p99, t.max, report.max_control_tick_after_1s_us
    );
    super::outln!(
        "where that run's time went (floor ratio {:.2}: wall / (physics + render)):",
        report.breakdown.floor_ratio
    );
    let mut stages: Vec<_> = report.breakdown.stages.iter().collect();
    stages.sort_by(|a, b| b.1.ms_per_sim_s.total_cmp(&a.1.ms_per_sim_s));
    for (name, s) in stages {
        super::outln!(
            "  {name:<14} {:>7.1} ms per simulated second  {:>5.1} %",
            s.ms_per_sim_s,
            100.0 * s.share
        );
    }
    let r = &report.ratios;
    super::outln!(
        "disturbed run (noise σ 10, salt-and-pepper 1 %, blur 1 px) over the same run without: {:.3}",
        r.disturbed_over_clean
    );
    super::outln!(
        "physical self-collisions over detect, links never touching (SCA): {:.3} ({:.1} % of the steps without MuJoCo's collision pass)",
        r.physical_over_detect_no_touch,
        100.0 * r.collision_pass_skipped_share
    );
    let f = &r.fixed_cost;
    super::outln!(
        "a run's fixed cost (a {} s run, images off): {:.0} ms = setup {:.0} + loop {:.0} + report {:.0}",
        ratios::SHORT_RUN_S,
        f.total_ms,
        f.setup_ms,
        f.loop_ms,
        f.report_ms
    );
    if let Some(w) = &r.sweep {
        print_sweep_scaling(w)?;
    }
    match report.reproduce_wall_s {
        Some(t) => super::outln!(
            "reproduce: {t:.1} s wall for its six 60 s stacks, {:.2}× the sum of their wall times over the threads",
            report.reproduce_overhead_ratio.unwrap_or(f64::NAN)
        ),
        None => super::outln!("reproduce: not timed (--quick)"),
    }
    Ok(())
}

/// A robot's control tick against COMAN's.
fn print_robot(r: &RobotTick, json: bool) -> Result<()> {
    if json {
        super::outln!("{}", serde_json::to_string_pretty(r)?);
        return Ok(());
    }
    super::outln!(
        "control tick with SCA, (VS / P) << (CMC + JOINTS + SCA), at t = 0 (the best of {} rounds of {} ticks):",
        floatsim::runs::bench::robot::ROUNDS,
        r.robot.samples
    );
    super::outln!(
        "  {} (nv {}): median {:.1} µs, p90 {:.1}, p99 {:.1}",
        r.profile.display(),
        r.nv,
        r.robot.median_us,
        r.robot.p90_us,
        r.robot.p99_us
    );
    super::outln!(
        "  COMAN: median {:.1} µs, p90 {:.1}, p99 {:.1}",
        r.coman.median_us,
        r.coman.p90_us,
        r.coman.p99_us
    );
    super::outln!("robot over COMAN: {:.3}", r.robot_over_coman);
    Ok(())
}
