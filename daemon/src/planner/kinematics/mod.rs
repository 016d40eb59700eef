//! Kinematic chains, forward kinematics, Jacobians and inverse kinematics.
//!
//! - [`Chain`]: a serial chain from a base link down to a tip link of a [`RobotModel`]
//!   (for Justin: `world` -> `right_tcp` and `world` -> `left_tcp`). Its variables are the
//!   robot variables driven by the joints on the path, minus the locked ones (the torso by
//!   default); mimic joints on the path follow their leader, and a leader's Jacobian column
//!   accumulates its mimics' contributions.
//! - [`Chain::tip_pose`] and [`Chain::jacobian`]: forward kinematics of the tip and the
//!   geometric Jacobian (6 x n, base frame, linear rows then angular rows, at the tip).
//! - [`IkSolver`]: damped least squares with an adaptive (Levenberg-Marquardt) damping,
//!   joint-limit clamping, a null-space pull to a preferred posture and random restarts from
//!   an injected RNG; it returns an [`IkOutcome`]. For S-R-S arms (Justin's) a closed-form
//!   sweep ([`SphericalArm`]) proves poses unreachable and gives the restarts their starts. Configured by [`IkParams`] (config
//!   section `ik`).
//!
//! Every function maps a full-robot configuration (one value per [`RobotModel::variables`]
//! entry) to its results; nothing here reads a clock, a file or a global RNG.
//!
//! [`RobotModel`]: crate::planner::robot_model::RobotModel
//! [`RobotModel::variables`]: crate::planner::robot_model::RobotModel::variables

mod chain;
mod error;
mod ik;
mod ik_params;
mod spherical_arm;

pub use chain::{Chain, ChainScratch, JointAxis};
pub use error::KinematicsError;
pub use ik::{IkFailure, IkOutcome, IkSolution, IkSolver};
pub use ik_params::IkParams;
pub use spherical_arm::{SphericalArm, Sweep};
