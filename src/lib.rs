//! floatsim: MuJoCo co-simulation of the COMAN humanoid floating in a space cabin.
//!
//! MuJoCo ([`mujoco`]) simulates the robot and renders its on-board camera; the controller
//! ([`control`]) sees only what the camera sees ([`vision`]) and its own kinematic copy of the
//! robot ([`robot`]), and solves the paper's prioritized velocity QP with centroidal momentum
//! conservation. [`config`] builds a run from its parameters, [`engine`] runs the loop, [`report`]
//! compares what was commanded with what MuJoCo says happened, and [`runs`] holds the workflows
//! on run directories ([`sweep`] for many). A user's controller can take the stack's place
//! ([`lockstep`] for a process in any language).
#![warn(missing_docs)]

pub mod config;
pub mod control;
pub mod cores;
pub mod engine;
pub mod input;
pub mod lockstep;
pub mod mujoco;
pub mod reorient;
pub mod report;
pub mod robot;
pub mod runs;
pub mod scene;
pub mod sweep;
pub mod timing;
pub mod vision;
