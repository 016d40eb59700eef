//! What the planner must know about a robot beyond its URDF: which links end each arm's
//! chain, which links are the hand, the torso posture and each arm's rest posture.
//!
//! Deserialised from the `robot` section of the config; `Default` is Justin's.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

/// One arm's chain and postures.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ArmSpec {
    /// The chain's base link (`world`).
    pub base_link: String,
    /// The chain's tip link: the TCP frame (`right_tcp`).
    pub tip_link: String,
    /// Links of the hand: only these may touch the grasp target.
    pub hand_links: Vec<String>,
    /// The rest posture the arm holds while the other arm works, joint name to value.
    pub rest: BTreeMap<String, f64>,
}

/// The torso joints and their locked posture.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TorsoSpec {
    /// The torso's independent joints.
    pub joints: Vec<String>,
    /// Their locked values, joint name to value.
    pub posture: BTreeMap<String, f64>,
    /// Whether IK may move the torso joints (default false: the torso stays locked).
    pub in_chain: bool,
}

/// The planner's view of a robot.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobotSpec {
    /// The right arm.
    pub right: ArmSpec,
    /// The left arm.
    pub left: ArmSpec,
    /// The torso.
    pub torso: TorsoSpec,
}
