//! What a run writes: atomic files, per-tick records, summaries, plots and the report.

pub mod angles;
pub mod animation;
pub mod atomic;
pub mod axis_ticks;
pub mod caption;
pub mod figures;
pub mod html;
pub mod image_io;
pub mod metrics;
pub mod outcome;
pub mod page;
pub mod plots;
pub mod provenance;
pub mod record;
pub mod run_dir;
pub mod summary;
pub mod trace;
pub mod verdict;
