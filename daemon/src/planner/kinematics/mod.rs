//! Kinematic chains, forward kinematics, Jacobians and inverse kinematics.
