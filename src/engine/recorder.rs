//! Recorder: streams the logged rows to `timeseries.csv` through the `csv` crate and keeps
//! them as typed columns ([`Trace`]) for the plots.
//!
//! Rows are written to the file in whole rows only: they collect in memory and go to disk at
//! each checkpoint (or when a megabyte has collected), so a run killed at any moment leaves a
//! file that ends with a complete row. Memory stays bounded whatever the duration.

use std::fs::File;
use std::io::Write;
use std::path::{Path, PathBuf};

use crate::report::atomic::WriteError;
use crate::report::record::{Layout, Row};
use crate::report::trace::Trace;

/// Rows collected in memory before they go to disk anyway [bytes].
const FLUSH_BYTES: usize = 1 << 20;

/// A CSV writer into memory, rows only (the header is written as a record of its own).
fn memory_writer() -> csv::Writer<Vec<u8>> {
    csv::WriterBuilder::new()
        .has_headers(false)
        .from_writer(Vec::new())
}

/// Where the rows go.
enum Sink {
    /// A file being written, with its path for messages.
    File(File, PathBuf),
    /// Nowhere (benchmarks, tests of the loop).
    Discard,
}

/// The recorder stage of the loop.
pub struct Recorder {
    csv: csv::Writer<Vec<u8>>,
    sink: Sink,
    trace: Trace,
}

impl Recorder {
    /// Creates `path` (it must not exist) and writes the header of `layout`.
    pub fn to_file(path: &Path, layout: &Layout) -> Result<Self, WriteError> {
        let file = std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(path)
            .map_err(|source| WriteError {
                path: path.to_path_buf(),
                source,
            })?;
        Self::new(Sink::File(file, path.to_path_buf()), layout)
    }

    /// A recorder that keeps only the trace.
    pub fn discard(layout: &Layout) -> Self {
        Self::new(Sink::Discard, layout).expect("nothing is written")
    }

    fn new(sink: Sink, layout: &Layout) -> Result<Self, WriteError> {
        let mut csv = memory_writer();
        csv.write_record(layout.header())
            .expect("writing to memory cannot fail");
        let mut recorder = Recorder {
            trace: Trace::new(layout.hinges.clone()),
            sink,
            csv,
        };
        recorder.flush()?;
        Ok(recorder)
    }

    /// Logs one row (to disk at the next flush).
    pub fn record(&mut self, row: &Row) -> Result<(), WriteError> {
        self.trace.push(row);
        if matches!(self.sink, Sink::Discard) {
            return Ok(());
        }
        self.csv
            .serialize(row)
            .expect("a Row always serializes to memory");
        if self.csv.get_ref().len() >= FLUSH_BYTES {
            self.flush()?;
        }
        Ok(())
    }

    /// Writes the collected rows to disk (whole rows) and syncs the file (now, or at the end of
    /// the run's [`deferred`](crate::report::atomic::deferred) scope).
    pub fn flush(&mut self) -> Result<(), WriteError> {
        let full = std::mem::replace(&mut self.csv, memory_writer());
        let bytes = full.into_inner().expect("flushing to memory cannot fail");
        let Sink::File(file, path) = &mut self.sink else {
            return Ok(());
        };
        file.write_all(&bytes)
            .and_then(|_| {
                if crate::report::atomic::defer_sync(path, file) {
                    Ok(())
                } else {
                    file.sync_data()
                }
            })
            .map_err(|source| WriteError {
                path: path.clone(),
                source,
            })
    }

    /// The typed columns so far.
    pub fn trace(&self) -> &Trace {
        &self.trace
    }

    /// Flushes and hands over the trace.
    pub fn finish(mut self) -> Result<Trace, WriteError> {
        self.flush()?;
        Ok(self.trace)
    }
}
