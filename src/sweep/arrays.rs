//! Job arrays that fit a cluster: the array tasks of a sweep split into arrays whose indices stay
//! below Slurm's `MaxArraySize`, each task running `offset + $SLURM_ARRAY_TASK_ID`, with as many
//! runs per task as keep the whole sweep within `MaxJobCount`.
//!
//! Slurm's limits are on the array *index* (`--array=1001-2000` is refused when `MaxArraySize`
//! is 1001, not only a count of 1001), and `MaxJobCount` counts every array task. So array k
//! holds the tasks `k·M … k·M + M − 1` as indices `0 … M − 1` with offset `k·M`.

use std::fmt;

/// Slurm's limits that shape the arrays (`scontrol show config`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Limits {
    /// `MaxArraySize`: array indices run from 0 to `MaxArraySize − 1`.
    pub max_array_size: usize,
    /// `MaxJobCount`: the most jobs, every array task one, the controller holds at once.
    pub max_job_count: usize,
}

impl Default for Limits {
    /// Slurm's own defaults, for a cluster whose configuration cannot be read.
    fn default() -> Self {
        Limits {
            max_array_size: 1001,
            max_job_count: 10_000,
        }
    }
}

impl Limits {
    /// The limits in the text of `scontrol show config` (`MaxArraySize = 1001` lines); a key it
    /// does not hold keeps Slurm's default.
    pub fn from_show_config(text: &str) -> Result<Self, String> {
        let mut limits = Limits::default();
        for line in text.lines() {
            let Some((key, value)) = line.split_once('=') else {
                continue;
            };
            let slot = match key.trim() {
                "MaxArraySize" => &mut limits.max_array_size,
                "MaxJobCount" => &mut limits.max_job_count,
                _ => continue,
            };
            *slot = value.trim().parse().map_err(|_| {
                format!(
                    "scontrol show config: {} = '{}' is not a whole number",
                    key.trim(),
                    value.trim()
                )
            })?;
        }
        limits.check()?;
        Ok(limits)
    }

    /// Refuses limits no array fits in.
    pub fn check(&self) -> Result<(), String> {
        if self.max_array_size < 2 {
            return Err(format!(
                "MaxArraySize = {}: job arrays need at least 2 (index 0 and 1)",
                self.max_array_size
            ));
        }
        if self.max_job_count < 1 {
            return Err("MaxJobCount = 0: the cluster takes no jobs".into());
        }
        Ok(())
    }

    /// Runs per array task for `runs` runs: `asked` or more, so that the tasks stay within
    /// `MaxJobCount` (`⌈runs / MaxJobCount⌉` at least).
    pub fn chunk(&self, runs: usize, asked: usize) -> usize {
        asked.max(1).max(runs.div_ceil(self.max_job_count))
    }
}

/// A run of consecutive array indices, `first..=last`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct IndexRange {
    /// First index.
    pub first: usize,
    /// Last index (inclusive).
    pub last: usize,
}

/// One job array: the sweep's array tasks `offset + i` for the indices `i` it holds.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct JobArray {
    /// Added to `$SLURM_ARRAY_TASK_ID` to give the sweep's task.
    pub offset: usize,
    /// Its indices, each below `MaxArraySize`.
    pub indices: Vec<IndexRange>,
}

impl JobArray {
    /// The number of array tasks.
    pub fn tasks(&self) -> usize {
        self.indices.iter().map(|r| r.last - r.first + 1).sum()
    }

    /// The sweep's tasks it runs, in order.
    pub fn sweep_tasks(&self) -> impl Iterator<Item = usize> + '_ {
        self.indices
            .iter()
            .flat_map(move |r| (r.first..=r.last).map(move |i| self.offset + i))
    }
}

impl fmt::Display for JobArray {
    /// The value of `--array`: `0-999`, or `1,4-6` for a resubmission.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (i, r) in self.indices.iter().enumerate() {
            if i > 0 {
                f.write_str(",")?;
            }
            if r.first == r.last {
                write!(f, "{}", r.first)?;
            } else {
                write!(f, "{}-{}", r.first, r.last)?;
            }
        }
        Ok(())
    }
}

/// The arrays that run the sweep's `tasks` (sorted, distinct): tasks `k·M … k·M + M − 1` in
/// array k with offset `k·M`, `M` = `MaxArraySize`. Every task is in exactly one array and
/// every index is below `MaxArraySize`.
pub fn split(tasks: &[usize], limits: &Limits) -> Vec<JobArray> {
    let m = limits.max_array_size;
    let mut arrays: Vec<JobArray> = Vec::new();
    for &t in tasks {
        let offset = t / m * m;
        let i = t - offset;
        match arrays.last_mut() {
            Some(a) if a.offset == offset => match a.indices.last_mut() {
                Some(r) if r.last + 1 == i => r.last = i,
                _ => a.indices.push(IndexRange { first: i, last: i }),
            },
            _ => arrays.push(JobArray {
                offset,
                indices: vec![IndexRange { first: i, last: i }],
            }),
        }
    }
    arrays
}

#[cfg(test)]
mod tests {
    use super::*;

    fn limits(max_array_size: usize, max_job_count: usize) -> Limits {
        Limits {
            max_array_size,
            max_job_count,
        }
    }

    #[test]
    fn five_thousand_tasks_split_into_arrays_whose_indices_stay_below_the_limit() {
        let tasks: Vec<usize> = (0..5000).collect();
        let arrays = split(&tasks, &limits(1001, 10_000));
        let shown: Vec<String> = arrays.iter().map(|a| a.to_string()).collect();
        assert_eq!(shown, ["0-1000", "0-1000", "0-1000", "0-1000", "0-995"]);
        let offsets: Vec<usize> = arrays.iter().map(|a| a.offset).collect();
        assert_eq!(offsets, [0, 1001, 2002, 3003, 4004]);
        let all: Vec<usize> = arrays.iter().flat_map(|a| a.sweep_tasks()).collect();
        assert_eq!(all, tasks, "every task once, in order");
    }

    #[test]
    fn a_resubmission_holds_only_the_tasks_asked_for() {
        let arrays = split(&[1, 4, 5, 6, 9, 12], &limits(5, 100));
        let shown: Vec<(usize, String)> =
            arrays.iter().map(|a| (a.offset, a.to_string())).collect();
        assert_eq!(
            shown,
            [(0, "1,4".into()), (5, "0-1,4".into()), (10, "2".into())]
        );
        assert_eq!(arrays.iter().map(JobArray::tasks).sum::<usize>(), 6);
    }

    #[test]
    fn runs_are_chunked_when_their_tasks_would_pass_max_job_count() {
        let l = limits(1001, 10_000);
        assert_eq!(l.chunk(5000, 1), 1);
        assert_eq!(l.chunk(10_000, 1), 1);
        assert_eq!(l.chunk(10_001, 1), 2);
        assert_eq!(l.chunk(100_000, 1), 10);
        assert_eq!(l.chunk(100_000, 25), 25, "a larger chunk asked for is kept");
    }

    #[test]
    fn limits_are_read_from_scontrol_show_config() {
        let text = "Configuration data as of 2026-12-17T12:00:00\nMaxArraySize            = 5\nMaxJobCount             = 40\nMaxStepCount            = 40000\n";
        assert_eq!(Limits::from_show_config(text), Ok(limits(5, 40)));
        assert_eq!(
            Limits::from_show_config("MaxJobCount = 7\n"),
            Ok(limits(1001, 7))
        );
        let e = Limits::from_show_config("MaxArraySize = lots\n").unwrap_err();
        assert_eq!(
            e,
            "scontrol show config: MaxArraySize = 'lots' is not a whole number"
        );
        let e = Limits::from_show_config("MaxArraySize = 1\n").unwrap_err();
        assert!(e.starts_with("MaxArraySize = 1: job arrays need"), "{e}");
    }
}
