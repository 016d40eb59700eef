//! What the planner must know about a robot beyond its URDF: which links end each arm's
//! chain, which links are the hand, the torso posture and each arm's rest and preferred
//! postures.
//!
//! Deserialised from the `robot` section of the config; `Default` is Justin's
//! (`config/robots/justin.urdf`), and every field may be omitted to keep Justin's value.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use super::arm::Arm;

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
    /// The posture IK pulls the arm's redundant degree of freedom towards (elbow down and
    /// out, wrist near the middle of its ranges), joint name to value. Empty: no pull.
    #[serde(default)]
    pub preferred: BTreeMap<String, f64>,
}

/// The torso joints and their locked posture.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TorsoSpec {
    /// The torso's independent joints (default `torso_joint1..3`).
    pub joints: Vec<String>,
    /// Their locked values, joint name to value (default all 0).
    pub posture: BTreeMap<String, f64>,
    /// Whether IK may move the torso joints (default false: the torso stays locked).
    pub in_chain: bool,
}

/// The planner's view of a robot.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RobotSpec {
    /// The right arm (default: Justin's right arm).
    #[serde(default = "ArmSpec::justin_right")]
    pub right: ArmSpec,
    /// The left arm (default: Justin's left arm).
    #[serde(default = "ArmSpec::justin_left")]
    pub left: ArmSpec,
    /// The torso (default: Justin's, locked at 0).
    pub torso: TorsoSpec,
}

/// Justin's rest posture of the right arm, joints 1..7 in radians: the upper arm hanging
/// down and slightly out, the elbow a little bent with the forearm down and forward, the hand
/// below the table top and behind its front edge, clear of the torso.
pub const JUSTIN_RIGHT_REST: [f64; 7] = [0.0, -1.9, 0.0, 0.25, 0.0, 0.0, 0.0];

/// Justin's preferred posture of the right arm for IK, joints 1..7 in radians: a side grasp
/// in front of the chest with the elbow down, the wrist near the middle of its ranges.
pub const JUSTIN_RIGHT_PREFERRED: [f64; 7] = [-0.25, -1.9, 0.0, 1.75, 0.0, 0.0, 0.5];

/// Joint name to value for one side's arm joints 1..7. The left arm uses the right arm's
/// values: robot.md's left DH table (and the left TCP turn) mirror the right ones so that
/// equal joint values give postures mirrored in the x-z plane (checked by a test).
fn arm_postures(side: &str, values: &[f64; 7]) -> BTreeMap<String, f64> {
    values.iter().enumerate().map(|(i, v)| (format!("{side}_arm_joint{}", i + 1), *v)).collect()
}

impl ArmSpec {
    /// Justin's right arm: `world` -> `right_tcp`, hand `right_hand`.
    pub fn justin_right() -> Self {
        Self {
            base_link: "world".into(),
            tip_link: "right_tcp".into(),
            hand_links: vec!["right_hand".into()],
            rest: arm_postures("right", &JUSTIN_RIGHT_REST),
            preferred: arm_postures("right", &JUSTIN_RIGHT_PREFERRED),
        }
    }

    /// Justin's left arm: `world` -> `left_tcp`, hand `left_hand`.
    pub fn justin_left() -> Self {
        Self {
            base_link: "world".into(),
            tip_link: "left_tcp".into(),
            hand_links: vec!["left_hand".into()],
            rest: arm_postures("left", &JUSTIN_RIGHT_REST),
            preferred: arm_postures("left", &JUSTIN_RIGHT_PREFERRED),
        }
    }
}

impl Default for TorsoSpec {
    fn default() -> Self {
        let joints: Vec<String> = (1..=3).map(|i| format!("torso_joint{i}")).collect();
        let posture = joints.iter().map(|j| (j.clone(), 0.0)).collect();
        Self { joints, posture, in_chain: false }
    }
}

impl Default for RobotSpec {
    fn default() -> Self {
        Self { right: ArmSpec::justin_right(), left: ArmSpec::justin_left(), torso: TorsoSpec::default() }
    }
}

impl RobotSpec {
    /// The spec of one arm.
    pub fn arm(&self, arm: Arm) -> &ArmSpec {
        match arm {
            Arm::Right => &self.right,
            Arm::Left => &self.left,
        }
    }

    /// The joints IK must keep fixed for an arm's chain: the torso's, unless it is in the chain.
    pub fn locked_joints(&self) -> &[String] {
        if self.torso.in_chain {
            &[]
        } else {
            &self.torso.joints
        }
    }
}
