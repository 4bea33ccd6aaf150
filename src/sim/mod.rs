//! Running experiments: the scenario, the clock, the setup and the co-simulation loop with its
//! stages (ground truth, camera, control, recorder).

pub mod camera;
pub mod clock;
pub mod contact_probe;
pub mod control;
pub mod cosim;
pub mod experiment;
pub mod export;
pub mod goal;
pub mod ground_truth;
pub mod options;
pub mod recorder;
pub mod replay;
pub mod reproduce;
pub mod scenario;
pub mod setup;
pub mod stepped;
pub mod timing;
pub mod view;
