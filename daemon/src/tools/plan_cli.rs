//! `clearwayd plan`: placeholder, replaced by its owner.

/// Arguments of `clearwayd plan`.
#[derive(Debug, clap::Args)]
pub struct PlanArgs {}

/// Why `clearwayd plan` failed.
#[derive(Debug, thiserror::Error)]
pub enum PlanCliError {
    /// Not built yet.
    #[error("clearwayd plan is not built yet")]
    NotBuilt,
}

/// Runs `clearwayd plan`.
pub fn run(_args: &PlanArgs) -> Result<(), PlanCliError> {
    Err(PlanCliError::NotBuilt)
}
