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

/// Wall-clock figures of a run (`timing.json`; kept out of summary.json so that it is repeatable).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Timing {
    /// Wall time of the simulation loop [s].
    pub wall_time_s: f64,
    /// Simulated seconds per wall second.
    pub realtime_factor: f64,
    /// Wall time of the controller's ticks in this run [µs]: median, p90, p99, max.
    pub control_tick_us: TickStats,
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
