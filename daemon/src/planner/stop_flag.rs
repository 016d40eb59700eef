//! A request to stop a search before it finishes, set from another thread: a cancelled
//! command should free the planner at once, not after a search that may take seconds.
//!
//! An atomic flag, read between the removal search's candidate evaluations: it changes no
//! answer the search gives, only whether it gives one.

use std::sync::atomic::{AtomicBool, Ordering};

/// Set once to stop the searches that watch it.
#[derive(Debug, Default)]
pub struct StopFlag(AtomicBool);

impl StopFlag {
    /// Asks every search watching this flag to stop.
    pub fn stop(&self) {
        self.0.store(true, Ordering::Relaxed);
    }

    /// Whether a stop was asked.
    pub fn is_set(&self) -> bool {
        self.0.load(Ordering::Relaxed)
    }
}
