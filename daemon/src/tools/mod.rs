//! Offline entry points of the `clearwayd` binary: kinematics, collision and planning from
//! the shell, reading JSON and writing JSON, for users and for cross-checks in tests.

pub mod collision_cli;
pub mod kinematics_cli;
pub mod plan_cli;
