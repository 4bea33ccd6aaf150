//! Replay: a run directory read back — its scenario, and the physics state of any logged row, to
//! render that instant from any viewpoint or to re-simulate from it.
//!
//! A row of `timeseries.csv` holds MuJoCo's full state (`qpos`, `qvel`, the solver's warm start)
//! and the servo references applied until its instant (the commanded joints). Restoring a row
//! and stepping under the next rows' references reproduces the physics bit for bit.

use std::path::{Path, PathBuf};

use crate::config::options::{read_config, OptionsError};
use crate::config::scenario::Scenario;
use crate::config::setup::{Setup, SetupError};
use crate::mujoco::Data;
use crate::robot::parts::Hinge;

/// Why a run cannot be replayed.
#[derive(Debug, thiserror::Error)]
pub enum ReplayError {
    /// Its config.
    #[error(transparent)]
    Config(#[from] OptionsError),
    /// Setting it up again.
    #[error(transparent)]
    Setup(#[from] SetupError),
    /// The time series.
    #[error("'{}': {message}", path.display())]
    Series {
        /// `timeseries.csv`.
        path: PathBuf,
        /// What is wrong, with the line.
        message: String,
    },
    /// No row at the time asked for.
    #[error("no row of '{}' at t = {time} s; the nearest are at {before} s and {after} s", path.display())]
    NoRow {
        /// `timeseries.csv`.
        path: PathBuf,
        /// The time asked for [s].
        time: f64,
        /// The nearest logged instant before it (or the first).
        before: f64,
        /// The nearest after it (or the last).
        after: f64,
    },
}

/// One logged instant's physics state.
#[derive(Debug, Clone, PartialEq)]
pub struct LoggedState {
    /// Simulated time [s].
    pub time: f64,
    /// qpos (nq).
    pub qpos: Vec<f64>,
    /// qvel (nv).
    pub qvel: Vec<f64>,
    /// The constraint solver's warm start (nv).
    pub qacc_warmstart: Vec<f64>,
    /// The servo references applied up to this instant, in hinge order [rad].
    pub commanded_joints: Vec<f64>,
}

impl LoggedState {
    /// Puts this state into `data` (a state of the run's physics model) and recomputes what
    /// depends on it.
    pub fn restore(&self, data: &mut Data) {
        data.qpos_mut().copy_from_slice(&self.qpos);
        data.qvel_mut().copy_from_slice(&self.qvel);
        data.set_time(self.time);
        data.forward();
        // After mj_forward, which may move the warm start: the next step starts from the logged one.
        data.qacc_warmstart_mut()
            .copy_from_slice(&self.qacc_warmstart);
    }

    /// Sets `data`'s servo references to this row's commanded joints (`hinges` in the
    /// physics model's order): the command applied until this row's instant.
    pub fn servo(&self, data: &mut Data, hinges: &[Hinge]) {
        let ctrl = data.ctrl_mut();
        for (h, &q) in hinges.iter().zip(&self.commanded_joints) {
            ctrl[h.actuator] = q;
        }
    }
}

/// Where the state's columns are in a row.
#[derive(Debug, Clone)]
struct Columns {
    qpos: Vec<usize>,
    qvel: Vec<usize>,
    warm: Vec<usize>,
    commanded: Vec<usize>,
}

/// A run directory, read back.
pub struct LoggedRun {
    /// The run's directory.
    pub dir: PathBuf,
    /// Its scenario (`config.toml`).
    pub scenario: Scenario,
    series: PathBuf,
    header: Vec<String>,
    columns: Columns,
}

/// One row of `timeseries.csv`, read back.
pub struct LoggedRow<'a> {
    run: &'a LoggedRun,
    record: csv::StringRecord,
}

impl LoggedRow<'_> {
    fn fail(&self, message: String) -> ReplayError {
        ReplayError::Series {
            path: self.run.series.clone(),
            message,
        }
    }

    fn number(&self, i: usize) -> Result<f64, ReplayError> {
        let line = self.record.position().map_or(0, |p| p.line());
        self.record
            .get(i)
            .and_then(|v| v.parse::<f64>().ok())
            .ok_or_else(|| self.fail(format!("line {line}: column {} is not a number", i + 1)))
    }

    /// Simulated time [s] (the first column).
    pub fn time(&self) -> Result<f64, ReplayError> {
        self.number(0)
    }

    /// The row's fields with their column names, as written.
    pub fn fields(&self) -> impl Iterator<Item = (&str, &str)> {
        self.run
            .header
            .iter()
            .map(String::as_str)
            .zip(self.record.iter())
    }

    /// The physics state it holds.
    pub fn state(&self) -> Result<LoggedState, ReplayError> {
        let c = &self.run.columns;
        let numbers = |cols: &[usize]| {
            cols.iter()
                .map(|&i| self.number(i))
                .collect::<Result<Vec<_>, _>>()
        };
        Ok(LoggedState {
            time: self.time()?,
            qpos: numbers(&c.qpos)?,
            qvel: numbers(&c.qvel)?,
            qacc_warmstart: numbers(&c.warm)?,
            commanded_joints: numbers(&c.commanded)?,
        })
    }
}

impl LoggedRun {
    /// Reads `dir/config.toml` and the header of `dir/timeseries.csv`.
    pub fn open(dir: &Path) -> Result<Self, ReplayError> {
        let (scenario, _) = read_config(&dir.join("config.toml"))?;
        let series = dir.join("timeseries.csv");
        let fail = |message: String| ReplayError::Series {
            path: series.clone(),
            message,
        };
        let mut reader = csv::Reader::from_path(&series).map_err(|e| fail(e.to_string()))?;
        let header: Vec<String> = reader
            .headers()
            .map_err(|e| fail(e.to_string()))?
            .iter()
            .map(String::from)
            .collect();
        let indexed = |prefix: &str| -> Vec<usize> {
            (0..)
                .map_while(|i| header.iter().position(|h| *h == format!("{prefix}_{i}")))
                .collect()
        };
        let (qpos, qvel, warm) = (indexed("qpos"), indexed("qvel"), indexed("qacc_warmstart"));
        if qpos.is_empty() || qvel.is_empty() || warm.len() != qvel.len() {
            return Err(fail(
                "has no qpos_*, qvel_* and qacc_warmstart_* columns: it was written before floatsim logged the full state; run it again to replay it".into(),
            ));
        }
        let commanded = header
            .iter()
            .enumerate()
            .filter(|(_, h)| h.starts_with("commanded_") && h.ends_with("_rad"))
            .map(|(i, _)| i)
            .collect();
        Ok(LoggedRun {
            dir: dir.to_path_buf(),
            scenario,
            series,
            header,
            columns: Columns {
                qpos,
                qvel,
                warm,
                commanded,
            },
        })
    }

    /// The run's setup again: its physics model and its initial state, as the run had them.
    pub fn setup(&self) -> Result<Setup, ReplayError> {
        Ok(Setup::new(self.scenario.clone())?)
    }

    /// The column names of `timeseries.csv`.
    pub fn header(&self) -> &[String] {
        &self.header
    }

    /// Every logged row, in order (streamed: the file is never held whole).
    pub fn rows(
        &self,
    ) -> Result<impl Iterator<Item = Result<LoggedRow<'_>, ReplayError>> + '_, ReplayError> {
        let fail = |e: csv::Error| ReplayError::Series {
            path: self.series.clone(),
            message: e.to_string(),
        };
        let reader = csv::Reader::from_path(&self.series).map_err(fail)?;
        Ok(reader.into_records().map(move |r| {
            Ok(LoggedRow {
                run: self,
                record: r.map_err(fail)?,
            })
        }))
    }

    /// Every logged state, in order (streamed).
    pub fn states(
        &self,
    ) -> Result<impl Iterator<Item = Result<LoggedState, ReplayError>> + '_, ReplayError> {
        Ok(self.rows()?.map(|row| row?.state()))
    }

    /// The state logged at `time` (within a microsecond), or an error naming the nearest ones.
    pub fn state_at(&self, time: f64) -> Result<LoggedState, ReplayError> {
        let (mut before, mut after) = (f64::NAN, f64::NAN);
        for state in self.states()? {
            let state = state?;
            if (state.time - time).abs() <= 1e-6 {
                return Ok(state);
            }
            if state.time < time || before.is_nan() {
                before = state.time;
            }
            if state.time > time {
                after = state.time;
                break;
            }
            after = state.time;
        }
        Err(ReplayError::NoRow {
            path: self.series.clone(),
            time,
            before,
            after,
        })
    }
}
