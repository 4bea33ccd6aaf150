//! Timing: wall-clock figures of a run (`timing.json`), kept out of the repeatable outputs, and
//! a histogram that gives their percentiles in constant memory.

use serde::{Deserialize, Serialize};

/// Percentiles of a set of durations [µs].
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct TickStats {
    /// Median.
    pub median: f64,
    /// 90th percentile.
    pub p90: f64,
    /// 99th percentile.
    pub p99: f64,
    /// The slowest.
    pub max: f64,
}

impl TickStats {
    /// Exact percentiles of `t` (nearest rank).
    pub fn new(mut t: Vec<f64>) -> Self {
        if t.is_empty() {
            return TickStats::default();
        }
        t.sort_by(f64::total_cmp);
        let q = |p: f64| t[((t.len() as f64 - 1.0) * p).round() as usize];
        TickStats {
            median: q(0.5),
            p90: q(0.9),
            p99: q(0.99),
            max: t[t.len() - 1],
        }
    }
}

/// Bins per decade of [`DurationHistogram`]: percentiles to within 1.2 %.
const BINS_PER_DECADE: f64 = 200.0;
/// Decades from 0.01 µs to 10⁸ µs (100 s).
const DECADES: usize = 10;
const SMALLEST_US: f64 = 0.01;

/// Durations counted in logarithmic bins: percentiles of any number of samples in 16 kB.
#[derive(Debug, Clone)]
pub struct DurationHistogram {
    counts: Vec<u64>,
    total: u64,
    max: f64,
}

impl Default for DurationHistogram {
    fn default() -> Self {
        DurationHistogram {
            counts: vec![0; DECADES * BINS_PER_DECADE as usize],
            total: 0,
            max: 0.0,
        }
    }
}

impl DurationHistogram {
    /// Counts one duration [µs].
    pub fn add(&mut self, us: f64) {
        let bin = ((us.max(SMALLEST_US) / SMALLEST_US).log10() * BINS_PER_DECADE) as usize;
        let last = self.counts.len() - 1;
        self.counts[bin.min(last)] += 1;
        self.total += 1;
        self.max = self.max.max(us);
    }

    /// Number of durations counted.
    pub fn count(&self) -> u64 {
        self.total
    }

    /// The duration below which a fraction `p` of the samples lie [µs] (the bin's centre).
    fn quantile(&self, p: f64) -> f64 {
        let rank = ((self.total as f64 - 1.0) * p).round() as u64;
        let mut seen = 0;
        for (bin, &c) in self.counts.iter().enumerate() {
            seen += c;
            if seen > rank {
                return SMALLEST_US * 10f64.powf((bin as f64 + 0.5) / BINS_PER_DECADE);
            }
        }
        self.max
    }

    /// Median, p90, p99 (to within a bin, 1.2 %) and the exact maximum.
    pub fn stats(&self) -> TickStats {
        if self.total == 0 {
            return TickStats::default();
        }
        TickStats {
            median: self.quantile(0.5),
            p90: self.quantile(0.9),
            p99: self.quantile(0.99),
            max: self.max,
        }
    }
}

/// The parts of the loop whose wall time a run accounts for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stage {
    /// `mj_step`.
    Physics,
    /// Offscreen frames: the on-board camera and the external views.
    Render,
    /// The four dots in the camera frames.
    Features,
    /// The controller's ticks and the servo references.
    Control,
    /// MuJoCo's measurements and their comparison with the commands (the summary's figures).
    GroundTruth,
    /// Which links touch.
    ContactProbe,
    /// The time series: rows, CSV, flushes.
    Recording,
}

impl Stage {
    /// Every stage, in report order.
    pub const ALL: [Stage; 7] = [
        Stage::Physics,
        Stage::Render,
        Stage::Features,
        Stage::Control,
        Stage::GroundTruth,
        Stage::ContactProbe,
        Stage::Recording,
    ];

    /// The name in timing.json and `floatsim bench`.
    pub fn name(self) -> &'static str {
        match self {
            Stage::Physics => "physics",
            Stage::Render => "render",
            Stage::Features => "features",
            Stage::Control => "control",
            Stage::GroundTruth => "ground_truth",
            Stage::ContactProbe => "contact_probe",
            Stage::Recording => "recording",
        }
    }
}

/// Wall time spent per stage [s], accumulated over a run.
#[derive(Debug, Clone, Default)]
pub struct StageTimes {
    seconds: [f64; 7],
}

impl StageTimes {
    /// Adds the time since `since` to `stage`, and returns now (the start of the next stage).
    pub fn add(&mut self, stage: Stage, since: std::time::Instant) -> std::time::Instant {
        let now = std::time::Instant::now();
        self.seconds[stage as usize] += (now - since).as_secs_f64();
        now
    }

    /// Adds `other`'s times.
    pub fn merge(&mut self, other: &StageTimes) {
        for (a, b) in self.seconds.iter_mut().zip(other.seconds) {
            *a += b;
        }
    }

    /// Seconds spent in `stage`.
    pub fn seconds(&self, stage: Stage) -> f64 {
        self.seconds[stage as usize]
    }

    /// The breakdown of a run of `wall` seconds that simulated `sim` seconds: each stage and
    /// the rest ("other") as ms per simulated second and share of the wall time.
    pub fn breakdown(&self, wall: f64, sim: f64) -> Breakdown {
        let per = |s: f64| StageShare {
            ms_per_sim_s: 1000.0 * s / sim.max(1e-12),
            share: s / wall.max(1e-12),
        };
        let accounted: f64 = self.seconds.iter().sum();
        let mut stages: std::collections::BTreeMap<String, StageShare> = Stage::ALL
            .iter()
            .map(|&s| (s.name().to_string(), per(self.seconds(s))))
            .collect();
        stages.insert("other".into(), per((wall - accounted).max(0.0)));
        let floor = self.seconds(Stage::Physics) + self.seconds(Stage::Render);
        Breakdown {
            stages,
            floor_ratio: wall / floor.max(1e-12),
        }
    }
}

/// A stage's cost.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct StageShare {
    /// Wall milliseconds per simulated second.
    pub ms_per_sim_s: f64,
    /// Fraction of the run's wall time.
    pub share: f64,
}

/// Where a run's wall time went.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Breakdown {
    /// Per stage (and "other": everything else), by name.
    pub stages: std::collections::BTreeMap<String, StageShare>,
    /// The run's wall time over what its physics and its camera cost in it: how close the run
    /// is to the floor that nobody can avoid.
    pub floor_ratio: f64,
}

/// Wall-clock figures of a run (`timing.json`; kept out of summary.json so that it is repeatable).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Timing {
    /// Wall time of the simulation loop [s].
    pub wall_time_s: f64,
    /// Simulated seconds per wall second.
    pub realtime_factor: f64,
    /// Wall time of the controller's ticks in this run [µs]: median, p90, p99, max.
    pub control_tick_us: TickStats,
    /// The slowest control tick after the first simulated second [µs] (the first carries the
    /// one-off sizing of every buffer).
    pub max_control_tick_after_1s_us: f64,
    /// Where the wall time went.
    pub breakdown: Breakdown,
    /// With an external controller (`--controller-exec`): the round trip of each control
    /// tick's message, observation out to command in [µs].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub controller_round_trip_us: Option<TickStats>,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_histogram_gives_percentiles_within_its_bin_width() {
        let samples: Vec<f64> = (1..=10_000).map(|i| i as f64 * 0.37).collect();
        let mut h = DurationHistogram::default();
        samples.iter().for_each(|&s| h.add(s));
        let exact = TickStats::new(samples);
        let approx = h.stats();
        for (a, e) in [
            (approx.median, exact.median),
            (approx.p90, exact.p90),
            (approx.p99, exact.p99),
        ] {
            assert!((a / e - 1.0).abs() < 0.012, "{a} vs {e}");
        }
        assert_eq!(approx.max, exact.max);
        assert_eq!(h.count(), 10_000);
    }
}
