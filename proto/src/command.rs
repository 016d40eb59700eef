//! Commands sent to the daemon on `command`.

use std::collections::BTreeMap;

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// A command payload. A payload that is not a JSON object is natural-style text and is
/// handled as `CommandMsg::Text`; a JSON object is one of these forms.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(untagged)]
pub enum CommandMsg {
    /// `{"text": "grasp the green bottle", "arms": [...], "checks": "full"}`.
    Text(TextCommand),
    /// `{"task": "grasp", "target": {...}, "arms": [...], "checks": "full"}`.
    Structured(StructuredCommand),
}

/// A natural-style command with optional overrides.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct TextCommand {
    /// The sentence, e.g. "pick up cup_3 with the left hand".
    pub text: String,
    /// Arms allowed for the whole plan; overrides what the text says.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub arms: Option<Vec<ArmName>>,
    /// `full` (IK and collision, default) or `heuristic`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub checks: Option<ChecksMode>,
}

/// A command already broken down into its parts.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct StructuredCommand {
    /// What to do with the target.
    pub task: Task,
    /// Which object.
    pub target: TargetSpec,
    /// Arms allowed for the whole plan; default both.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub arms: Option<Vec<ArmName>>,
    /// `full` (IK and collision, default) or `heuristic`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub checks: Option<ChecksMode>,
}

/// The tasks the planner knows.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum Task {
    /// Grasp the target and lift it (pick up, take, fetch, ... all mean this).
    Grasp,
}

/// Names the target: by id, or by label (or kind) and attributes.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct TargetSpec {
    /// The object's id; when given, label and attributes must match it if also given.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub id: Option<String>,
    /// The object's label ("bottle").
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub label: Option<String>,
    /// Attributes the object must have ({"color": "green"}).
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub attributes: BTreeMap<String, String>,
    /// A kind of object instead of a label: every object whose label's head noun (its last
    /// word, or the word before "of", "with" or "for") is of it
    /// (built in: "drink", "drinkware", "container", "fruit", "food", "utensil", "tool",
    /// "dish"; a site adds its own in the daemon's config; a sentence says "bring me a drink").
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub kind: Option<String>,
    /// Objects not meant, left out before the place picks: `[{"attributes": {"color":
    /// "orange"}}]` ("the cup but not the orange one").
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub except: Vec<TargetSpec>,
    /// Where the object stands, or how big it is, among the objects the fields above fit:
    /// `{"extreme": "left"}`, `{"extreme": "largest", "rank": 2}`, `{"relation": "next_to",
    /// "of": {"label": "bottle"}}`. A sentence says the same in words ("the cup on the left").
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub place: Option<PlaceSpec>,
}

/// Where a structured target stands, or how big it is: an extreme (with a rank), or a
/// relation to another object, as the robot sees the table (x forward, y to its left).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct PlaceSpec {
    /// The object with the most of this, of those that fit.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub extreme: Option<PlaceExtreme>,
    /// With `extreme`: which one, counting from it (1, the default, is the extreme itself).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rank: Option<u32>,
    /// The object in this relation to `of`, nearest to it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub relation: Option<PlaceRelation>,
    /// With `relation`: the other object.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub of: Option<Box<TargetSpec>>,
    /// With `relation` `between`: the second other object (`of` is the first).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub and: Option<Box<TargetSpec>>,
    /// A second place, which picks first: this place then picks among the objects in the half
    /// `within` points to. `{"extreme": "tallest", "within": {"extreme": "right"}}` is the
    /// tallest of those in the right half of where they stand. A half is the objects at least
    /// midway between the least and the best by its measure (for a relation, the nearer half of
    /// the objects in it), and always holds the extreme one. It has no `within` of its own.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub within: Option<Box<PlaceSpec>>,
    /// A second relation that holds together with this one (both relations, or betweens):
    /// the object in both, the nearest to the two others (the least sum of the distances).
    /// `{"relation": "behind", "of": {"label": "box"}, "also": {"relation": "left_of", "of":
    /// {"label": "mug"}}}` is "the one behind the box and left of the mug". Not with
    /// `within`; it has no `within` or `also` of its own.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub also: Option<Box<PlaceSpec>>,
}

/// An edge of the table or a size.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum PlaceExtreme {
    /// The greatest y.
    Left,
    /// The least y.
    Right,
    /// The least x (nearest the robot's edge of the table).
    Front,
    /// The greatest x.
    Back,
    /// The least distance from the torso's axis.
    Nearest,
    /// The greatest distance from the torso's axis.
    Farthest,
    /// The greatest volume.
    Largest,
    /// The least volume.
    Smallest,
    /// The greatest height.
    Tallest,
    /// The least height.
    Shortest,
    /// The least distance from the middle of where the objects that fit the rest of the
    /// description stand (the mean of their positions): "the middle cup" of a row.
    Middle,
    /// The least distance from the middle of the table top: "the cup in the middle of the
    /// table".
    TableMiddle,
}

/// A relation to another object, in the quarter of the table around it that faces that way
/// (`next_to` and `far_from`: any side; `between`: two objects, see its own).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum PlaceRelation {
    /// Nearest to it.
    NextTo,
    /// Farther from the robot.
    Behind,
    /// Nearer the robot.
    InFrontOf,
    /// To the robot's left of it.
    LeftOf,
    /// To the robot's right of it.
    RightOf,
    /// Farthest from it (from the nearest of them, when the other description fits several).
    FarFrom,
    /// Between `of` and `and`: inside the square whose diagonal joins them, nearest to that
    /// diagonal.
    Between,
}

/// One of the robot's two arms.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum ArmName {
    /// The right arm (preferred on ties).
    Right,
    /// The left arm.
    Left,
}

impl ArmName {
    /// The wire name ("right", "left"), for messages and tables.
    pub fn as_str(self) -> &'static str {
        match self {
            ArmName::Right => "right",
            ArmName::Left => "left",
        }
    }
}

/// How thoroughly sectors are checked.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum ChecksMode {
    /// Open sectors only: no IK, no collision (the paper's fast heuristic).
    Heuristic,
    /// IK and collision checks on every waypoint (default).
    #[default]
    Full,
}
