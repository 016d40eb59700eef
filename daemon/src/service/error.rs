//! Why the service could not start or run.

use std::path::PathBuf;

use thiserror::Error;

use super::config::ConfigError;

/// Failures of the service as a whole (bad messages are not errors here: they are answered).
#[derive(Debug, Error)]
pub enum ServiceError {
    /// The configuration is unusable.
    #[error(transparent)]
    Config(#[from] ConfigError),
    /// The robot name cannot form keys.
    #[error(transparent)]
    Key(#[from] clearway_proto::KeyError),
    /// Zenoh refused the config, or a session operation failed.
    #[error("zenoh {operation} failed: {message}")]
    Zenoh {
        /// What was being done ("open the session", "declare the command queryable").
        operation: String,
        /// Zenoh's message.
        message: String,
    },
    /// A scene file could not be read or is invalid.
    #[error("scene file {path}: {message}")]
    SceneFile {
        /// The file.
        path: PathBuf,
        /// What was wrong.
        message: String,
    },
    /// Another daemon already serves this robot on the network.
    #[error("another clearwayd already serves robot {robot:?} on this Zenoh network (its liveliness token {token} is visible): stop it, or start this one with another --robot")]
    AlreadyServed {
        /// The robot's name.
        robot: String,
        /// The liveliness key seen.
        token: String,
    },
    /// The start-up scene (file or demo) was refused by the world model.
    #[error("the start-up scene was refused: {0}")]
    StartupScene(String),
}

impl ServiceError {
    /// Wraps a Zenoh error with what was being done.
    pub fn zenoh(operation: &str, error: impl std::fmt::Display) -> Self {
        ServiceError::Zenoh { operation: operation.to_owned(), message: error.to_string() }
    }
}
