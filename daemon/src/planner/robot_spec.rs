//! What the planner must know about a robot beyond its URDF: which links end each arm's
//! chain, which links are the hand, the torso posture and each arm's rest and preferred
//! postures.
//!
//! Deserialised from the `robot` section of the config; `Default` is Justin's
//! (`config/robots/justin.urdf`), and every field may be omitted to keep Justin's value.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use super::arm::Arm;
use super::kinematics::{Chain, KinematicsError};
use super::robot_model::RobotModel;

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

/// An arm as the config gives it: every field optional, each one given replacing Justin's
/// value of that side as a whole (a `rest` given is the whole rest posture).
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ArmSpecPatch {
    base_link: Option<String>,
    tip_link: Option<String>,
    hand_links: Option<Vec<String>>,
    rest: Option<BTreeMap<String, f64>>,
    preferred: Option<BTreeMap<String, f64>>,
}

impl ArmSpecPatch {
    fn over(self, base: ArmSpec) -> ArmSpec {
        ArmSpec {
            base_link: self.base_link.unwrap_or(base.base_link),
            tip_link: self.tip_link.unwrap_or(base.tip_link),
            hand_links: self.hand_links.unwrap_or(base.hand_links),
            rest: self.rest.unwrap_or(base.rest),
            preferred: self.preferred.unwrap_or(base.preferred),
        }
    }
}

fn right_over_justin<'de, D: serde::Deserializer<'de>>(d: D) -> Result<ArmSpec, D::Error> {
    Ok(ArmSpecPatch::deserialize(d)?.over(ArmSpec::justin_right()))
}

fn left_over_justin<'de, D: serde::Deserializer<'de>>(d: D) -> Result<ArmSpec, D::Error> {
    Ok(ArmSpecPatch::deserialize(d)?.over(ArmSpec::justin_left()))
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
    /// The right arm (default: Justin's right arm; each field given replaces Justin's).
    #[serde(default = "ArmSpec::justin_right", deserialize_with = "right_over_justin")]
    pub right: ArmSpec,
    /// The left arm (default: Justin's left arm; each field given replaces Justin's).
    #[serde(default = "ArmSpec::justin_left", deserialize_with = "left_over_justin")]
    pub left: ArmSpec,
    /// The torso (default: Justin's, locked at 0).
    pub torso: TorsoSpec,
}

/// Justin's rest posture of the right arm, joints 1..7 in radians: the upper arm hanging
/// down and slightly out, the elbow a little bent with the forearm down and forward, the hand
/// below the table top and behind its front edge, clear of the torso.
pub const JUSTIN_RIGHT_REST: [f64; 7] = [0.0, -1.9, 0.0, 0.25, 0.0, 0.0, 0.0];

/// Justin's preferred posture of the right arm for IK, joints 1..7 in radians: a side grasp
/// in front of the chest with the upper arm raised forward (joint 2 at -1.0 instead of
/// hanging at -1.9) and turned out (joint 3 at -1.5), so that the elbow stands out to the
/// side and above the table and the forearm comes down onto the level hand; the wrist near
/// the middle of its ranges. With the elbow hanging down instead, grasps 0.06 m above the
/// table 0.5 m out leave the elbow 0.09 m above the table and the forearm almost flat, in
/// the table (clutter-20's cup_16).
pub const JUSTIN_RIGHT_PREFERRED: [f64; 7] = [-0.25, -1.0, -1.5, 1.75, 0.0, 0.0, 0.5];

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

    /// The IK chain of an arm: its base and tip links, the torso locked unless in the chain.
    pub fn chain(&self, model: &RobotModel, arm: Arm) -> Result<Chain, KinematicsError> {
        let a = self.arm(arm);
        Chain::new(model, &a.base_link, &a.tip_link, self.locked_joints())
    }

    /// The full-robot configuration with the torso at its posture and both arms at rest
    /// (variables named nowhere are 0).
    pub fn rest_configuration(&self, model: &RobotModel) -> Result<Vec<f64>, KinematicsError> {
        let mut q = vec![0.0; model.variables.len()];
        for posture in [&self.torso.posture, &self.right.rest, &self.left.rest] {
            set_posture(model, posture, &mut q)?;
        }
        Ok(q)
    }

    /// The rest configuration with `arm` at its preferred posture instead: the seed and the
    /// preferred posture for that arm's IK.
    pub fn preferred_configuration(&self, model: &RobotModel, arm: Arm) -> Result<Vec<f64>, KinematicsError> {
        let mut q = self.rest_configuration(model)?;
        set_posture(model, &self.arm(arm).preferred, &mut q)?;
        Ok(q)
    }
}

/// Writes a name-to-value posture into a full-robot configuration (a spec's postures, a held
/// object's hold); fails on a name that is not a variable of `model`.
pub fn set_posture(model: &RobotModel, posture: &BTreeMap<String, f64>, q: &mut [f64]) -> Result<(), KinematicsError> {
    for (name, value) in posture {
        let id = model.variable_id(name).ok_or_else(|| KinematicsError::UnknownJoint { joint: name.clone() })?;
        q[id] = *value;
    }
    Ok(())
}
