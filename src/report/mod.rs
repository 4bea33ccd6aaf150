//! What a run writes: atomic files, per-tick records, summaries, plots and the report.

pub mod atomic;
pub mod image_io;
pub mod record;
pub mod summary;
pub mod plots;
pub mod table;
pub mod run_dir;
pub mod animation;
pub mod page;
