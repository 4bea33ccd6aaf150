//! The workflows on run directories: an experiment (one run and its report), the paper's
//! reproduction, replay, views and export of logged runs, and the benchmarks.

pub mod bench;
pub mod caller;
pub mod controller_model;
pub mod experiment;
pub mod export;
pub mod replay;
pub mod reproduce;
pub mod stepped;
pub mod view;
