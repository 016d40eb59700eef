//! The world model as the daemon answers it on `world`.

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
}
