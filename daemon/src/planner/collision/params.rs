//! The `collision` section of the configuration.

use serde::{Deserialize, Serialize};

use super::error::CollisionError;

/// Default safety margin, metres (method.md: every configuration is free with a margin of
/// 0.01 m).
pub const DEFAULT_MARGIN: f64 = 0.01;
/// Default number of random configurations sampled to find never- and always-colliding link
/// pairs.
pub const DEFAULT_MATRIX_SAMPLES: usize = 2000;
/// Default seed of the sampling RNG.
pub const DEFAULT_SEED: u64 = 0;

/// Parameters of collision checking (config section `collision`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CollisionParams {
    /// A pair of bodies collides when its distance is below this, metres (default 0.01).
    pub margin: f64,
    /// Random in-limit configurations sampled when the allowed-pairs matrix is built
    /// (default 2000; 0 disables the never/always analysis and keeps only adjacency).
    pub matrix_samples: usize,
    /// Seed of the `ChaCha8Rng` that draws those configurations (default 0).
    pub seed: u64,
    /// Extra link pairs, by link name, that are never checked against each other
    /// (default none).
    pub allowed_pairs: Vec<[String; 2]>,
}

impl Default for CollisionParams {
    fn default() -> Self {
        Self {
            margin: DEFAULT_MARGIN,
            matrix_samples: DEFAULT_MATRIX_SAMPLES,
            seed: DEFAULT_SEED,
            allowed_pairs: Vec::new(),
        }
    }
}

impl CollisionParams {
    /// Checks the numbers: the margin must be finite and not negative.
    pub fn validate(&self) -> Result<(), CollisionError> {
        check_margin(self.margin)
    }
}

/// A margin must be a finite, non-negative distance.
pub fn check_margin(margin: f64) -> Result<(), CollisionError> {
    if margin.is_finite() && margin >= 0.0 {
        Ok(())
    } else {
        Err(CollisionError::BadNumber { what: "margin".to_owned(), requirement: "finite and >= 0", value: margin })
    }
}
