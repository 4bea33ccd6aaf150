//! What a run writes: atomic files, per-tick records, summaries, plots and the report.

pub mod animation;
pub mod atomic;
pub mod image_io;
pub mod page;
pub mod plots;
pub mod record;
pub mod run_dir;
pub mod summary;
pub mod trace;
