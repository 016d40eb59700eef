//! `clearwayd collision`: placeholder, replaced by its owner.

/// Arguments of `clearwayd collision`.
#[derive(Debug, clap::Args)]
pub struct CollisionArgs {}

/// Why `clearwayd collision` failed.
#[derive(Debug, thiserror::Error)]
pub enum CollisionCliError {
    /// Not built yet.
    #[error("clearwayd collision is not built yet")]
    NotBuilt,
}

/// Runs `clearwayd collision`.
pub fn run(_args: &CollisionArgs) -> Result<(), CollisionCliError> {
    Err(CollisionCliError::NotBuilt)
}
