//! The attempts at each run of a sweep, `attempts/<index>.txt`: a `started on …` line when a
//! worker takes the run and an `ended …` line when it lets go. A start with no end before the
//! next start is an attempt that was lost (a node that died, a task killed outright), so
//! `sweep status` can say which runs were lost and redone. Bookkeeping only: the merged
//! table never reads it, so it stays the same whoever ran what.

use std::collections::BTreeMap;
use std::io::Write as _;
use std::path::{Path, PathBuf};

use crate::sweep::engine::SweepError;

fn file(dir: &Path, index: usize) -> PathBuf {
    dir.join("attempts").join(format!("{index}.txt"))
}

/// Where this process runs: the Slurm node and array task, or this machine.
pub fn worker() -> String {
    let var = |k: &str| std::env::var(k).ok().filter(|v| !v.is_empty());
    match (
        var("SLURMD_NODENAME"),
        var("SLURM_ARRAY_JOB_ID"),
        var("SLURM_ARRAY_TASK_ID"),
    ) {
        (Some(node), Some(job), Some(task)) => format!("node {node}, job {job}_{task}"),
        (Some(node), _, _) => format!("node {node}"),
        _ => format!("this machine, process {}", std::process::id()),
    }
}

fn append(dir: &Path, index: usize, line: &str) -> Result<(), SweepError> {
    let path = file(dir, index);
    let fail = |e: std::io::Error| SweepError::Dir {
        path: path.clone(),
        message: e.to_string(),
    };
    std::fs::create_dir_all(dir.join("attempts")).map_err(fail)?;
    // One short line in one append write: lines of two processes never interleave.
    std::fs::OpenOptions::new()
        .create(true)
        .append(true)
        .open(&path)
        .and_then(|mut f| f.write_all(format!("{line}\n").as_bytes()))
        .map_err(fail)
}

/// Records that this process starts run `index`.
pub fn started(dir: &Path, index: usize) -> Result<(), SweepError> {
    append(dir, index, &format!("started on {}", worker()))
}

/// Records that this process let go of run `index`, and how (`done`, `failed`, `interrupted`).
pub fn ended(dir: &Path, index: usize, how: &str) -> Result<(), SweepError> {
    append(dir, index, &format!("ended {how}"))
}

/// The attempts at one run.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct Attempts {
    /// Where each attempt that started and never ended ran (`node n2, job 14_3`), the last one
    /// included.
    pub unfinished: Vec<String>,
    /// Whether the last attempt has ended (or there was none).
    pub last_ended: bool,
    /// Where the last attempt ran, if it ended interrupted (a signal: `scancel`, a node's
    /// shutdown, Ctrl-C).
    pub interrupted: Option<String>,
}

impl Attempts {
    /// The attempts in the text of an attempts file.
    pub fn parse(text: &str) -> Self {
        let mut a = Attempts {
            last_ended: true,
            ..Attempts::default()
        };
        let mut open: Option<String> = None;
        for line in text.lines() {
            if let Some(w) = line.strip_prefix("started on ") {
                a.unfinished.extend(open.replace(w.to_string()));
                a.interrupted = None;
            } else if let Some(how) = line.strip_prefix("ended ") {
                let w = open.take();
                a.interrupted = w.filter(|_| how == "interrupted");
            }
        }
        a.last_ended = open.is_none();
        a.unfinished.extend(open);
        a
    }
}

/// The attempts of every run that has an attempts file, by index (one directory listing,
/// so that a sweep of 100 000 planned runs costs only the runs tried).
pub fn read_all(dir: &Path) -> BTreeMap<usize, Attempts> {
    let mut out = BTreeMap::new();
    let Ok(entries) = std::fs::read_dir(dir.join("attempts")) else {
        return out;
    };
    for e in entries.flatten() {
        let name = e.file_name();
        let Some(index) = name
            .to_str()
            .and_then(|n| n.strip_suffix(".txt"))
            .and_then(|n| n.parse::<usize>().ok())
        else {
            continue;
        };
        if let Ok(text) = std::fs::read_to_string(e.path()) {
            out.insert(index, Attempts::parse(&text));
        }
    }
    out
}

/// The runs of a sweep that lost an attempt.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct Lost {
    /// Complete now, after attempts that never ended: the index and where those ran.
    pub redone: Vec<(usize, Vec<String>)>,
    /// Not complete, their last attempt never ended (lost, or still running): index and where.
    pub unfinished: Vec<(usize, String)>,
    /// Not complete, their last attempt ended by a signal: index and where it ran.
    pub interrupted: Vec<(usize, String)>,
}

/// Which runs of the sweep in `dir` lost attempts; `complete(index)` says whether a run is
/// complete now.
pub fn lost(dir: &Path, complete: impl Fn(usize) -> bool) -> Lost {
    let mut out = Lost::default();
    for (index, mut a) in read_all(dir) {
        if complete(index) {
            if !a.last_ended {
                // Killed after its files were complete: nothing was lost.
                a.unfinished.pop();
            }
            if !a.unfinished.is_empty() {
                out.redone.push((index, a.unfinished));
            }
        } else if !a.last_ended {
            if let Some(w) = a.unfinished.pop() {
                out.unfinished.push((index, w));
            }
        } else if let Some(w) = a.interrupted {
            out.interrupted.push((index, w));
        }
    }
    out
}

/// The first `n` items of a list, and how many more there are.
fn listed<T>(items: &[T], show: impl Fn(&T) -> String) -> String {
    const SHOWN: usize = 20;
    let mut s: Vec<String> = items.iter().take(SHOWN).map(show).collect();
    if items.len() > SHOWN {
        s.push(format!("and {} more", items.len() - SHOWN));
    }
    s.join("; ")
}

impl Lost {
    /// Whether no attempt was lost.
    pub fn is_empty(&self) -> bool {
        self.redone.is_empty() && self.unfinished.is_empty() && self.interrupted.is_empty()
    }
}

impl std::fmt::Display for Lost {
    /// One line for the runs lost and redone and one for those started and not finished;
    /// nothing when no attempt was lost.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if !self.redone.is_empty() {
            write!(
                f,
                "{} lost and redone: {}",
                runs(self.redone.len()),
                listed(&self.redone, |(i, w)| format!(
                    "run {i} (lost on {})",
                    w.join(", then on ")
                ))
            )?;
        }
        if !self.unfinished.is_empty() {
            if !self.redone.is_empty() {
                writeln!(f)?;
            }
            write!(
                f,
                "{} started and not finished (lost, or still running): {}",
                runs(self.unfinished.len()),
                listed(&self.unfinished, |(i, w)| format!("run {i} (on {w})"))
            )?;
        }
        if !self.interrupted.is_empty() {
            if !(self.redone.is_empty() && self.unfinished.is_empty()) {
                writeln!(f)?;
            }
            write!(
                f,
                "{} interrupted by a signal (scancel, a node's shutdown) and not finished: {}",
                runs(self.interrupted.len()),
                listed(&self.interrupted, |(i, w)| format!("run {i} (on {w})"))
            )?;
        }
        Ok(())
    }
}

fn runs(n: usize) -> String {
    if n == 1 {
        "1 run".into()
    } else {
        format!("{n} runs")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_start_without_an_end_before_the_next_start_is_lost() {
        let a = Attempts::parse(
            "started on node n2, job 14_3\nstarted on node n1, job 15_0\nended done\n",
        );
        assert_eq!(a.unfinished, ["node n2, job 14_3"]);
        assert!(a.last_ended);
        let b = Attempts::parse(
            "started on node n1, job 14_0\nended interrupted\nstarted on node n3, job 16_0\n",
        );
        assert_eq!(b.unfinished, ["node n3, job 16_0"]);
        assert!(!b.last_ended, "lost, or still running");
        assert_eq!(
            Attempts::parse(""),
            Attempts {
                unfinished: vec![],
                last_ended: true,
                interrupted: None,
            }
        );
        let c = Attempts::parse("started on node n2, job 14_3\nended interrupted\n");
        assert_eq!(c.interrupted.as_deref(), Some("node n2, job 14_3"));
        assert!(c.last_ended);
        let d = Attempts::parse(
            "started on node n2, job 14_3\nended interrupted\nstarted on node n1, job 15_3\nended done\n",
        );
        assert_eq!(d.interrupted, None, "redone since");
    }
}
