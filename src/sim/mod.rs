//! Running experiments: the scenario, the clock, the setup and the co-simulation loop.

pub mod clock;
pub mod contact_probe;
pub mod cosim;
pub mod experiment;
pub mod reproduce;
pub mod scenario;
pub mod setup;
