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
    /// Wraps a Zenoh error with what was being done, without the Rust source locations Zenoh
    /// appends to its messages (" at /path/to/file.rs:42."), which tell a user nothing. An
    /// endpoint of a transport that is not compiled in is named as such.
    pub fn zenoh(operation: &str, error: impl std::fmt::Display) -> Self {
        let mut message = without_source_locations(&error.to_string());
        if message.contains("Unicast not supported for") {
            message.push_str(" (clearwayd is built with the tcp and tls transports only)");
        }
        ServiceError::Zenoh { operation: operation.to_owned(), message }
    }
}

/// `text` without its " at FILE.rs:LINE" references, each with the period after it. A scan
/// by hand: the daemon has no regex engine, and one pattern does not call for one.
fn without_source_locations(text: &str) -> String {
    let mut kept = Vec::new();
    let mut rest = text;
    while let Some(at) = rest.find(" at ") {
        let after = &rest[at + 4..];
        let word_end = after.find(char::is_whitespace).unwrap_or(after.len());
        let word = after[..word_end].trim_end_matches('.');
        let is_location = word.rsplit_once(".rs:").is_some_and(|(_, line)| !line.is_empty() && line.bytes().all(|b| b.is_ascii_digit()));
        if is_location {
            kept.push(&rest[..at]);
            rest = &after[word_end..];
        } else {
            kept.push(&rest[..at + 4]);
            rest = after;
        }
    }
    kept.push(rest);
    kept.concat().trim().to_owned()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn zenoh_messages_lose_their_source_locations_and_keep_their_words() {
        let raw = "Cannot create a new TLS listener on 127.0.0.1:17999. Missing TLS private key. at /root/.cargo/registry/src/index.crates.io-1949cf8c6b5b557f/zenoh-link-tls-1.10.2/src/utils.rs:532. at /root/.cargo/registry/src/x/zenoh-link-tls-1.10.2/src/unicast.rs:426.";
        let err = ServiceError::zenoh("open the session", raw);
        assert_eq!(err.to_string(), "zenoh open the session failed: Cannot create a new TLS listener on 127.0.0.1:17999. Missing TLS private key.");
        let words = ServiceError::zenoh("declare x", "look at the robot at noon");
        assert_eq!(words.to_string(), "zenoh declare x failed: look at the robot at noon");
    }

    #[test]
    fn an_endpoint_of_a_transport_not_built_in_says_which_are() {
        let err = ServiceError::zenoh("open the session", "Unicast not supported for udp protocol at /r/zenoh-link-1.10.2/src/lib.rs:183.");
        assert_eq!(
            err.to_string(),
            "zenoh open the session failed: Unicast not supported for udp protocol (clearwayd is built with the tcp and tls transports only)"
        );
    }
}
