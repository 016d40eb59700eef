//! Parameters of the inverse-kinematics solver: the `ik` section of the config.

use serde::{Deserialize, Serialize};

use super::KinematicsError;

/// Tolerances and budget of [`IkSolver`](super::IkSolver). Every field may be omitted from
/// the config; the defaults are the values below.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct IkParams {
    /// A solution's position residual must be below this, metres (default 1e-4 = 0.1 mm).
    pub position_tolerance: f64,
    /// A solution's orientation residual must be below this, radians (default 1e-3 = 1 mrad).
    pub orientation_tolerance: f64,
    /// Damped-least-squares iterations per attempt (default 20: a descent that will converge
    /// does so in about ten steps; a stuck one is better restarted).
    pub max_iterations: usize,
    /// Attempts from random configurations after the one from the seed (default 150), for
    /// chains without a closed-form sweep.
    pub max_restarts: usize,
    /// Metres per radian weighing orientation against position in the step and in the
    /// residual that steps must decrease (default 0.3).
    pub orientation_weight: f64,
    /// Starting damping lambda of the Levenberg-Marquardt step, metres (default 1e-3).
    pub initial_damping: f64,
    /// An attempt gives up when the damping exceeds this (default 1): no step decreases
    /// the residual any more, a local minimum or a joint limit.
    pub max_damping: f64,
    /// Largest change of one joint in one step, radians or metres (default 1.0).
    pub max_step: f64,
    /// Gain of the pull towards the preferred posture in the Jacobian's null space, per
    /// step (default 0.2; 0 disables it).
    pub null_space_gain: f64,
    /// Samples of joint 3 over its limits in the closed-form sweep of S-R-S arms (default
    /// 171: every 2 degrees over +-170); 0 turns the sweep off. For such arms attempts after
    /// the seed's start from the sweep's solutions instead of random configurations, and a
    /// pose the sweep does not reach is reported unreachable.
    pub free_joint_samples: usize,
}

impl Default for IkParams {
    fn default() -> Self {
        Self {
            position_tolerance: 1e-4,
            orientation_tolerance: 1e-3,
            max_iterations: 20,
            max_restarts: 150,
            orientation_weight: 0.3,
            initial_damping: 1e-3,
            max_damping: 1.0,
            max_step: 1.0,
            null_space_gain: 0.2,
            free_joint_samples: 171,
        }
    }
}

/// The largest step budget of one attempt, and of the random restarts and the sweep's
/// samples: far above any useful value, low enough that a solve always ends.
const MAX_BUDGET: usize = 100_000;

impl IkParams {
    /// Checks that a solver with these parameters can converge and always ends: tolerances,
    /// weight, damping and step positive and finite, the budgets bounded. A bad value would
    /// otherwise show up much later as every target "unreachable".
    pub fn validate(&self) -> Result<(), KinematicsError> {
        let invalid = |field, value: f64, expected| Err(KinematicsError::InvalidParameter { field, value, expected });
        let positive = [
            ("position_tolerance", self.position_tolerance),
            ("orientation_tolerance", self.orientation_tolerance),
            ("orientation_weight", self.orientation_weight),
            ("initial_damping", self.initial_damping),
            ("max_damping", self.max_damping),
            ("max_step", self.max_step),
        ];
        for (field, value) in positive {
            if !(value.is_finite() && value > 0.0) {
                return invalid(field, value, "a positive finite number");
            }
        }
        if self.max_damping < self.initial_damping {
            return invalid("max_damping", self.max_damping, "at least ik.initial_damping");
        }
        if !(self.null_space_gain.is_finite() && self.null_space_gain >= 0.0) {
            return invalid("null_space_gain", self.null_space_gain, "a finite number >= 0");
        }
        if !(1..=MAX_BUDGET).contains(&self.max_iterations) {
            return invalid("max_iterations", self.max_iterations as f64, "between 1 and 100000");
        }
        if self.max_restarts > MAX_BUDGET {
            return invalid("max_restarts", self.max_restarts as f64, "at most 100000");
        }
        if self.free_joint_samples == 1 || self.free_joint_samples > MAX_BUDGET {
            return invalid("free_joint_samples", self.free_joint_samples as f64, "0 (no sweep) or between 2 and 100000");
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_defaults_are_valid_and_unusable_values_are_named() {
        IkParams::default().validate().unwrap();
        let base = IkParams::default();
        let cases = [
            ("position_tolerance", IkParams { position_tolerance: -1.0, ..base.clone() }),
            ("orientation_tolerance", IkParams { orientation_tolerance: 0.0, ..base.clone() }),
            ("orientation_weight", IkParams { orientation_weight: f64::NAN, ..base.clone() }),
            ("max_damping", IkParams { max_damping: -1.0, ..base.clone() }),
            ("max_damping", IkParams { max_damping: 1e-4, ..base.clone() }),
            ("max_step", IkParams { max_step: f64::INFINITY, ..base.clone() }),
            ("null_space_gain", IkParams { null_space_gain: -0.1, ..base.clone() }),
            ("max_iterations", IkParams { max_iterations: 0, ..base.clone() }),
            ("max_restarts", IkParams { max_restarts: 1 << 40, ..base.clone() }),
            ("free_joint_samples", IkParams { free_joint_samples: 1, ..base.clone() }),
        ];
        for (field, params) in cases {
            match params.validate() {
                Err(KinematicsError::InvalidParameter { field: f, .. }) => assert_eq!(f, field),
                other => panic!("{field}: {other:?}"),
            }
        }
        IkParams { free_joint_samples: 0, null_space_gain: 0.0, ..base }.validate().unwrap();
    }
}
