//! The world model as the daemon answers it on `world`.

use std::collections::BTreeMap;

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use crate::command::ArmName;
use crate::scene::{ObjectMsg, TableMsg};

/// A snapshot of the daemon's world model.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct WorldMsg {
    /// The robot this world belongs to.
    pub robot: String,
    /// Increases by one with every change (scene, upsert, delete, executed step).
    pub revision: u64,
    /// The table in use.
    pub table: TableMsg,
    /// Objects on the table, sorted by id.
    pub objects: Vec<ObjectMsg>,
    /// Objects held in a hand (off the table).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub held: Vec<HeldMsg>,
}

/// An object held by a hand after a succeeded grasp.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct HeldMsg {
    /// The hand holding it.
    pub arm: ArmName,
    /// The object as it was when grasped.
    pub object: ObjectMsg,
    /// Where the holding arm stands and the object hangs; absent when the grasp was planned
    /// without joints (heuristic checks) or perception put the object in the hand. Plans of
    /// the other arm take the holding arm at `hold.joints` and keep clear of it and of the
    /// object; without `hold` they take it at rest and the object is no obstacle.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub hold: Option<HoldMsg>,
}

/// Where a hand holds its object after a grasp: the grasp step's last waypoint, or where the
/// executor's feedback measured the arm.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct HoldMsg {
    /// The robot's joints there, by name, radians (or metres): the holding arm's are read.
    pub joints: BTreeMap<String, f64>,
    /// The object's base centre there, world frame, metres: where it was grasped, moved as
    /// the hand moved from the grasp waypoint to the last one (the lift raises it), or to
    /// where the measured joints put the hand.
    pub position: [f64; 3],
}
