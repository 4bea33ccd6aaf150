//! floatsim: MuJoCo co-simulation of the COMAN humanoid floating in a space cabin.
//!
//! MuJoCo ([`mujoco`]) simulates the robot and renders its on-board camera; the controller
//! ([`control`]) sees only what the camera sees ([`vision`]) and its own kinematic copy of the
//! robot ([`robot`]), and solves the paper's prioritized velocity QP with centroidal momentum
//! conservation; [`sim`] runs the loop and [`report`] compares what was commanded with what
//! MuJoCo says happened. A user's controller can take the stack's place ([`lockstep`] for a
//! process in any language).
#![warn(missing_docs)]

pub mod bench;
pub mod control;
pub mod input;
pub mod lockstep;
pub mod mujoco;
pub mod reorient;
pub mod report;
pub mod robot;
pub mod scene;
pub mod sim;
pub mod sweep;
pub mod vision;
