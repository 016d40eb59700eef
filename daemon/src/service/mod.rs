//! The Zenoh adapter: config, world-model ingestion, command handling, publishing.
//!
//! `run` is the whole daemon; `main.rs` only parses flags, loads the config and waits for a
//! signal. The planner sits behind `PlanningBackend` (see `backend`); `default_backend` picks
//! the one the binary runs.

pub mod admission;
pub mod backend;
pub mod categories;
pub mod command;
pub mod config;
pub mod planner_backend;
pub mod demo;
pub mod error;
pub mod first_feasible;
pub mod follow_up;
pub mod hold;
pub mod invalidation;
pub mod json5_value;
pub mod parser;
pub mod payload;
pub mod place_words;
pub mod plan_book;
pub mod request_words;
pub mod resolve;
pub mod server;
#[cfg(test)]
pub(crate) mod test_objects;
pub mod validate;
pub mod world_model;
pub mod zenoh_config;

pub use backend::{PlanRequest, PlanningBackend, StopFlag};
pub use config::{Config, ConfigError, Overrides, ZenohMode};
pub use planner_backend::default_backend;
pub use error::ServiceError;
pub use server::run;
