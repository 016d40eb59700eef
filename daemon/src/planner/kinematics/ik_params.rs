//! Parameters of the inverse-kinematics solver: the `ik` section of the config.

use serde::{Deserialize, Serialize};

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
