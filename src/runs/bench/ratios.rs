//! Run ratios of `floatsim bench`: what disturbances, physical self-collisions, a run's fixed
//! cost and a second sweep worker cost, each measured side by side in one process.
//!
//! The two runs of a ratio alternate ([`REPEATS`] times each) and each keeps its fastest wall
//! time, so that a load that comes and goes on a shared machine weighs on both alike.

use std::sync::atomic::AtomicBool;
use std::time::Instant;

use serde::Serialize;

use crate::config::scenario::Scenario;
use crate::config::setup::Setup;
use crate::engine::cosim::{Cosim, Observer};
use crate::engine::recorder::Recorder;
use crate::report::record::Layout;
use crate::report::run_dir::RunDir;
use crate::runs::experiment::run_experiment;
use crate::scene::SelfCollision;

use super::BenchError;

/// Each run of a ratio is timed this many times, alternating with the other.
pub const REPEATS: usize = 2;

/// Simulated seconds of each run of a ratio.
pub const RATIO_RUN_S: f64 = 5.0;

/// Each sweep of the scaling is timed this many times, alternating (a sweep is shorter than a
/// ratio's runs, and shorter spells of load weigh on it more).
pub const SWEEP_REPEATS: usize = 5;

/// Runs in the sweep whose throughput is timed with one and with two workers.
pub const SWEEP_RUNS: usize = 8;

/// Simulated seconds of each run of that sweep.
pub const SWEEP_RUN_S: f64 = 1.0;

/// Simulated seconds of the run whose fixed cost is measured.
pub const SHORT_RUN_S: f64 = 0.1;

/// The ratios, and the fixed cost of a run.
#[derive(Debug, Clone, Serialize)]
pub struct RunRatios {
    /// A default run with `camera_noise_sigma = 10`, `camera_salt_pepper = 0.01`,
    /// `camera_blur = 1` over the same run without disturbances (loop wall times).
    pub disturbed_over_clean: f64,
    /// `(VS / P) << (CMC + JOINTS + SCA)` (its links never touch) with physical
    /// self-collisions over the same run in detect mode (loop wall times).
    pub physical_over_detect_no_touch: f64,
    /// The share of that physical run's steps that left MuJoCo's collision pass out.
    pub collision_pass_skipped_share: f64,
    /// What a run costs besides its simulated seconds.
    pub fixed_cost: FixedCost,
    /// A sweep's throughput with one and two workers (measured by the caller: sweeps run
    /// runs, so this layer cannot run a sweep).
    pub sweep: Option<SweepScaling>,
}

/// A run's cost besides its loop, for a [`SHORT_RUN_S`] run as a sweep makes it (images off).
#[derive(Debug, Clone, Serialize)]
pub struct FixedCost {
    /// Composing the scene, compiling the models, building the controller (`Setup::new`) [ms].
    pub setup_ms: f64,
    /// The loop, its camera's GL context and first frame included [ms].
    pub loop_ms: f64,
    /// Everything else: the run directory, the report, plots and summary [ms].
    pub report_ms: f64,
    /// The whole run (`run_experiment`) [ms].
    pub total_ms: f64,
}

/// Throughput of a sweep of [`SWEEP_RUNS`] runs of [`SWEEP_RUN_S`] s ([`crate::sweep::throughput`]),
/// the best of [`SWEEP_REPEATS`], after an untimed one that made each worker's GL context: with
/// one worker, with two worker processes and with two worker threads.
#[derive(Debug, Clone, Serialize)]
pub struct SweepScaling {
    /// Runs per wall second with `--jobs 1`.
    pub jobs1_runs_per_s: f64,
    /// Runs per wall second with `--jobs 2` (two worker processes, as `floatsim sweep` runs them).
    pub jobs2_runs_per_s: f64,
    /// The second over the first.
    pub jobs2_over_jobs1: f64,
    /// Runs per wall second with two worker threads of this process instead, timed alongside
    /// (how a sweep from the Python API runs, and how `floatsim sweep` ran before its workers
    /// were processes).
    pub jobs2_threads_runs_per_s: f64,
    /// That over `--jobs 1`.
    pub jobs2_threads_over_jobs1: f64,
    /// The same ratio for a loop of arithmetic that reads no memory ([`compute_loop_scaling`]),
    /// measured alongside: what this machine's two cores give work that shares nothing.
    pub compute_loop_jobs2_over_jobs1: f64,
    /// The same ratio for copies of 2 MB buffers, one pair per thread ([`memory_loop_scaling`]):
    /// what the two cores give work that streams through the shared cache past their own, as
    /// rendering a frame (a 2.4 MB framebuffer), reading it back and flipping it do.
    pub memory_loop_jobs2_over_jobs1: f64,
}

/// Throughput of two threads running `work` at once over one thread's, the best of [`REPEATS`]
/// alternating.
fn two_threads_over_one(work: fn() -> f64) -> f64 {
    let (mut one, mut two) = (f64::INFINITY, f64::INFINITY);
    for _ in 0..REPEATS {
        let started = Instant::now();
        std::hint::black_box(work());
        one = one.min(started.elapsed().as_secs_f64());
        let started = Instant::now();
        std::thread::scope(|s| {
            let other = s.spawn(work);
            std::hint::black_box(work());
            std::hint::black_box(other.join().ok());
        });
        two = two.min(started.elapsed().as_secs_f64());
    }
    // Two calls' work in `two` against one call's in `one`.
    2.0 * one / two
}

/// [`two_threads_over_one`] of a loop of integer and floating-point arithmetic on registers (no
/// memory traffic, nothing shared). On a virtual machine whose two cores are threads of one
/// physical core, or whose host is busy, this is well below 2, and a sweep cannot scale better.
pub fn compute_loop_scaling() -> f64 {
    // Sixteen independent chains, so that the loop is bound by the core's arithmetic, not by
    // one chain's latency (about 0.1 s a call).
    fn work() -> f64 {
        let mut x: [f64; 8] = std::array::from_fn(|k| k as f64);
        let mut n: [u64; 8] = std::array::from_fn(|k| k as u64 + 1);
        for _ in 0..20_000_000u32 {
            for k in 0..8 {
                x[k] = x[k] * 0.999_999 + 1.0;
                n[k] = n[k].wrapping_mul(0x9e37_79b9_7f4a_7c15) ^ (n[k] >> 29);
            }
            std::hint::black_box(&mut n);
        }
        x.iter().sum::<f64>() + n.iter().fold(0, |a, &b| a ^ b) as f64
    }
    two_threads_over_one(work)
}

/// [`two_threads_over_one`] of 200 copies of a 2 MB buffer into another (each thread its own
/// buffers, so nothing is shared but the cache they stream through).
pub fn memory_loop_scaling() -> f64 {
    fn work() -> f64 {
        let from = vec![1u8; 2 << 20];
        let mut to = vec![0u8; 2 << 20];
        for k in 0..200 {
            to.copy_from_slice(std::hint::black_box(&from));
            to[k] = to[k + 1].wrapping_add(1);
        }
        f64::from(std::hint::black_box(&to)[5])
    }
    two_threads_over_one(work)
}

struct Quiet;
impl Observer for Quiet {}

/// The wall time of `scenario`'s loop [s] (nothing written) and the share of its steps without
/// the collision pass.
fn loop_wall(scenario: &Scenario) -> Result<(f64, f64), BenchError> {
    let setup = Setup::new(scenario.clone())?;
    let layout = Layout::of(&setup);
    let started = Instant::now();
    let mut cosim = Cosim::new(setup, Recorder::discard(&layout))
        .map_err(|e| BenchError::Reproduce(e.to_string()))?;
    while cosim
        .advance(false, &mut Quiet)
        .map_err(|e| BenchError::Reproduce(e.to_string()))?
    {}
    let steps = cosim.collision_steps();
    cosim
        .finish()
        .map_err(|e| BenchError::Reproduce(e.to_string()))?;
    let skipped = steps.skipped as f64 / (steps.skipped + steps.full).max(1) as f64;
    Ok((started.elapsed().as_secs_f64(), skipped))
}

/// `a`'s loop over `b`'s, the fastest of [`REPEATS`] alternating runs each; and `a`'s skipped share.
fn ratio(a: &Scenario, b: &Scenario) -> Result<(f64, f64), BenchError> {
    let (mut best_a, mut best_b, mut skipped) = (f64::INFINITY, f64::INFINITY, 0.0);
    for _ in 0..REPEATS {
        let (wall, share) = loop_wall(a)?;
        best_a = best_a.min(wall);
        skipped = share;
        best_b = best_b.min(loop_wall(b)?.0);
    }
    Ok((best_a / best_b, skipped))
}

fn io(e: impl std::fmt::Display) -> BenchError {
    BenchError::Reproduce(e.to_string())
}

/// A short run's pieces.
fn fixed_cost(tmp: &std::path::Path) -> Result<FixedCost, BenchError> {
    let scenario = Scenario {
        duration: SHORT_RUN_S,
        images: false,
        ..Scenario::default()
    };
    let mut best: Option<FixedCost> = None;
    for k in 0..REPEATS {
        let started = Instant::now();
        drop(Setup::new(scenario.clone())?);
        let setup_ms = started.elapsed().as_secs_f64() * 1e3;
        let dir = RunDir::create(&tmp.join(format!("short-{k}"))).map_err(io)?;
        let never = AtomicBool::new(false);
        let started = Instant::now();
        let outcome = run_experiment(scenario.clone(), &dir, &never, |_| {}).map_err(io)?;
        let total_ms = started.elapsed().as_secs_f64() * 1e3;
        let loop_ms = outcome.timing.wall_time_s * 1e3;
        let cost = FixedCost {
            setup_ms,
            loop_ms,
            report_ms: (total_ms - setup_ms - loop_ms).max(0.0),
            total_ms,
        };
        if best.as_ref().is_none_or(|b| cost.total_ms < b.total_ms) {
            best = Some(cost);
        }
    }
    Ok(best.expect("REPEATS > 0"))
}

/// `clean` with the disturbances whose cost is measured: `camera_noise_sigma = 10`,
/// `camera_salt_pepper = 0.01`, `camera_blur = 1`.
pub fn disturbed(clean: Scenario) -> Scenario {
    Scenario {
        camera_noise_sigma: 10.0,
        camera_salt_pepper: 0.01,
        camera_blur: 1.0,
        ..clean
    }
}

/// Every ratio, with scratch files under `tmp`.
pub fn measure(tmp: &std::path::Path) -> Result<RunRatios, BenchError> {
    let clean = Scenario {
        duration: RATIO_RUN_S,
        images: false,
        ..Scenario::default()
    };
    let disturbed = disturbed(clean.clone());
    let (disturbed_over_clean, _) = ratio(&disturbed, &clean)?;
    let physical = Scenario {
        stack: super::SCA_STACK.into(),
        self_collision: Some(SelfCollision::Physical),
        ..clean.clone()
    };
    let detect = Scenario {
        self_collision: Some(SelfCollision::Detect),
        ..physical.clone()
    };
    let (physical_over_detect_no_touch, collision_pass_skipped_share) = ratio(&physical, &detect)?;
    let fixed_cost = fixed_cost(tmp)?;
    Ok(RunRatios {
        disturbed_over_clean,
        physical_over_detect_no_touch,
        collision_pass_skipped_share,
        fixed_cost,
        sweep: None,
    })
}
