//! Sweeps: many runs from one spec, on this machine (a pool of workers) or on a Slurm cluster
//! (a job array), resumable, merged into one tidy table with plots.

pub mod arrays;
pub mod attempts;
pub mod bookkeeping;
pub mod engine;
pub mod figures;
pub mod local_pool;
pub mod merge;
pub mod page;
pub mod preflight;
pub mod queue;
pub mod run_claim;
pub mod run_name;
pub mod sbatch_value;
pub mod slurm;
pub mod spec;
pub mod throughput;
pub mod worker_process;
