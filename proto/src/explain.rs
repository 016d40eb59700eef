//! `explain`: an object's accessibility, reachability and removal tree, without planning.

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use crate::command::{ArmName, ChecksMode};
use crate::plan::{HistogramMsg, InfeasibleMsg, RemovalTreeMsg};

/// Sent as the payload of a get on `explain`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ExplainRequest {
    /// The object to analyse.
    pub object: String,
    /// Arms to analyse (default both).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub arms: Option<Vec<ArmName>>,
    /// `full` (default) or `heuristic`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub checks: Option<ChecksMode>,
}

/// The answer to an explain request.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ExplainReply {
    /// The object analysed.
    pub object: String,
    /// The world revision analysed.
    pub world_revision: u64,
    /// Its histograms per arm in the current world.
    pub histograms: Vec<HistogramMsg>,
    /// The brute-force reachability analysis per arm (paper section II, figure 2).
    pub reachability: Vec<ReachabilityMsg>,
    /// The removal tree the planner would build.
    pub tree: RemovalTreeMsg,
    /// Set when the tree found no way to the object.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub infeasible: Option<InfeasibleMsg>,
}

/// Reachability of an object's whole circumference by one arm.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ReachabilityMsg {
    /// The arm.
    pub arm: ArmName,
    /// Sampling step, radians (5 degrees by default).
    pub step: f64,
    /// One sample per step, starting at angle 0 (world +x from the object), counter-clockwise.
    pub samples: Vec<ReachSampleMsg>,
    /// The largest connected stretch of reachable samples (wrapping around), if any.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub largest_stretch: Option<StretchMsg>,
}

/// One sampled approach direction.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ReachSampleMsg {
    /// World-frame angle of the outward approach direction, radians.
    pub angle: f64,
    /// IK found the grasp pose.
    pub ik: bool,
    /// The configuration is collision-free (false where IK failed).
    pub collision_free: bool,
}

/// A run of consecutive reachable samples.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct StretchMsg {
    /// Angle of the first sample, radians.
    pub start: f64,
    /// Angle of the last sample, radians.
    pub end: f64,
    /// How many samples.
    pub count: usize,
}
