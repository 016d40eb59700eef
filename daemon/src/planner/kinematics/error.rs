//! The kinematics module's error type.

use thiserror::Error;

use crate::planner::robot_model::RobotModelError;

/// Why a chain could not be built or a kinematics request could not be answered.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum KinematicsError {
    /// The URDF could not be turned into a robot model (malformed, not a tree, a loop...).
    #[error(transparent)]
    Model(#[from] RobotModelError),
    /// A chain names a link the robot does not have.
    #[error("unknown link {link:?} (the {role} of a chain)")]
    UnknownLink {
        /// The missing link.
        link: String,
        /// "base" or "tip".
        role: &'static str,
    },
    /// The tip is not below the base in the tree, so no serial chain joins them.
    #[error("link {tip:?} is not below link {base:?}: no serial chain joins them")]
    TipNotBelowBase {
        /// The base link.
        base: String,
        /// The tip link.
        tip: String,
    },
    /// A locked joint name that is not a variable of the robot.
    #[error("cannot lock {joint:?}: it is not a movable, non-mimic joint of the robot")]
    UnknownJoint {
        /// The name given.
        joint: String,
    },
    /// Every joint between base and tip is fixed or locked.
    #[error("the chain {base:?} -> {tip:?} has no free variable")]
    NoVariables {
        /// The base link.
        base: String,
        /// The tip link.
        tip: String,
    },
    /// A chain was asked for by a name nobody defined.
    #[error("unknown chain {name:?} (known: {known:?})")]
    UnknownChain {
        /// The name asked for.
        name: String,
        /// The chains that exist.
        known: Vec<String>,
    },
    /// A configuration whose length is not the robot's number of variables.
    #[error("configuration has {got} values, the robot has {expected} variables")]
    ConfigurationLength {
        /// Values given.
        got: usize,
        /// Variables of the robot.
        expected: usize,
    },
    /// Inverse kinematics found no configuration within tolerance.
    #[error("pose not reachable: best residual {position_error:.3e} m, {orientation_error:.3e} rad")]
    Unreachable {
        /// Best position residual found, metres.
        position_error: f64,
        /// Best orientation residual found, radians.
        orientation_error: f64,
    },
    /// An `ik` parameter that no solve can work with (a tolerance that is not positive, a
    /// NaN weight, a budget of no steps or of billions).
    #[error("ik.{field} = {value} is invalid: {expected}")]
    InvalidParameter {
        /// The parameter.
        field: &'static str,
        /// Its value.
        value: f64,
        /// What it must be, in words.
        expected: &'static str,
    },
}
