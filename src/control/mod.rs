//! The whole-body velocity controller: tasks, constraints, stacks and the cascade of QPs.

pub mod cascade;
pub mod command_source;
pub mod constraint;
pub mod constraints;
pub mod context;
pub mod controller;
pub mod error;
pub mod observation;
pub mod parameter;
pub mod qp;
pub mod settings;
pub mod stack;
pub mod supervisor;
pub mod task;
pub mod tasks;
pub mod user;
