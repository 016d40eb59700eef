//! Scenes and objects as perception publishes them.

use std::collections::BTreeMap;

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// A full scene: replaces the daemon's world when put on `perception/scene`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct SceneMsg {
    /// Every object on the table; ids must be unique.
    pub objects: Vec<ObjectMsg>,
    /// The table, when perception measured it; the configured table otherwise.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub table: Option<TableMsg>,
    /// Perception's own sequence number, echoed in logs; not interpreted.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub seq: Option<u64>,
    /// Perception's time stamp in seconds (the capture time), echoed in logs. A scene stamped
    /// earlier than the last stamped scene the daemon took is refused as out of order, so a
    /// late frame cannot undo a newer one; unstamped scenes are always taken.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stamp: Option<f64>,
}

/// One object, as a full scene lists it or as `perception/objects/{id}` upserts it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ObjectMsg {
    /// Unique id within the scene ("cup_3"); commands may name it.
    pub id: String,
    /// What the object is ("bottle", "glass"); commands name objects by label.
    pub label: String,
    /// Free attributes such as `color`; commands may name them ("the green bottle").
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub attributes: BTreeMap<String, String>,
    /// Whether the robot may move it out of the way (default true).
    #[serde(default = "default_true")]
    pub movable: bool,
    /// x, y of the footprint centre and z of the base, world frame, metres.
    pub position: [f64; 3],
    /// The upright bounding shape.
    pub shape: ShapeMsg,
    /// When perception saw the object (the capture time), seconds, on the clock of the scenes'
    /// `stamp`. It orders the updates of one object: an update on `perception/objects/{id}`
    /// stamped earlier than the last report of that object taken, or captured before an
    /// executed step changed the object, is refused, and a scene that saw the object before
    /// its last update keeps the update's version, so that a late message cannot undo a newer
    /// one. In a scene it stands for the object in place of the scene's `stamp`.
    /// Unstamped reports count as now. The world answers objects without it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stamp: Option<f64>,
}

fn default_true() -> bool {
    true
}

/// An object's upright bounding shape.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum ShapeMsg {
    /// A vertical cylinder standing on its base.
    Cylinder {
        /// Radius, metres, > 0.
        radius: f64,
        /// Height, metres, > 0.
        height: f64,
    },
    /// A box standing on its base, turned by `yaw` about the world z axis.
    Box {
        /// Edge lengths along the box's own x, y, z, metres, each > 0.
        size: [f64; 3],
        /// Rotation about world z, radians.
        #[serde(default)]
        yaw: f64,
    },
}

/// The table: an axis-aligned box whose top face is z = 0.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct TableMsg {
    /// [min, max] of the top face along world x, metres.
    pub x: [f64; 2],
    /// [min, max] of the top face along world y, metres.
    pub y: [f64; 2],
    /// Thickness below z = 0, metres.
    pub thickness: f64,
}
