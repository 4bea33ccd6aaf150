//! The configuration of a run: its parameters (scenario, the CLI's options), the clock its rates
//! give, the task geometry (goal) and everything built and checked from them (setup).

pub mod clock;
pub mod goal;
pub mod model_choice;
pub mod options;
pub mod scenario;
pub mod setup;
pub mod validation;
