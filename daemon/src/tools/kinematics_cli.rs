//! `clearwayd kinematics`: placeholder, replaced by its owner.

/// Arguments of `clearwayd kinematics`.
#[derive(Debug, clap::Args)]
pub struct KinematicsArgs {}

/// Why `clearwayd kinematics` failed.
#[derive(Debug, thiserror::Error)]
pub enum KinematicsCliError {
    /// Not built yet.
    #[error("clearwayd kinematics is not built yet")]
    NotBuilt,
}

/// Runs `clearwayd kinematics`.
pub fn run(_args: &KinematicsArgs) -> Result<(), KinematicsCliError> {
    Err(KinematicsCliError::NotBuilt)
}
