//! The whole-body velocity controller: tasks, constraints, stacks and the cascade of QPs.

pub mod constraint;
pub mod constraints;
pub mod controller;
pub mod ihqp;
pub mod qp;
pub mod stack;
pub mod task;
pub mod tasks;
