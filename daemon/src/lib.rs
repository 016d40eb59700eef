//! clearway: a task planner for manipulation in clutter, served over Zenoh.
//!
//! `planner` is the pure core; `service` is the Zenoh adapter; `tools` are the offline entry
//! points of the `clearwayd` binary (kinematics, collision and planning from the shell).

pub mod planner;
