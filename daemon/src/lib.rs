//! clearway: a task planner for manipulation in clutter, served over Zenoh.
//!
//! `planner` is the pure core; `service` is the Zenoh adapter; `convert` maps wire messages
//! to domain types at that one boundary; `tools` are the offline entry points of the
//! `clearwayd` binary (kinematics, collision and planning from the shell).

pub mod convert;
pub mod defaults;
pub mod planner;
pub mod service;
pub mod tools;
