//! The action plan: the daemon's answer to a command, published on `plans/{plan_id}`.
//!
//! The form of `shared` architecture's "Plan format", with the fields it leaves open made
//! explicit: the removal tree and the target's histograms, so that a client can draw the
//! paper's figures 5 and 6.

use std::collections::BTreeMap;

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use crate::command::{ArmName, ChecksMode};

/// An action plan, or the reason there is none.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct PlanMsg {
    /// Unique per plan; the suffix of `plans/{plan_id}`. Empty for offline plans.
    pub plan_id: String,
    /// The world revision the plan was made on.
    pub world_revision: u64,
    /// `ok`, or `infeasible` (then `reason` says why and `steps` is empty).
    pub status: PlanOutcome,
    /// Why there is no plan; only with `infeasible`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reason: Option<InfeasibleMsg>,
    /// The id of the object to grasp.
    pub target: String,
    /// Other objects that matched an ambiguous command; the target was the most accessible.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub alternatives: Vec<String>,
    /// The arms the request allowed.
    pub arms: Vec<ArmName>,
    /// Which checks made the plan.
    pub checks: ChecksMode,
    /// Ordered steps: every `remove`, then the final `grasp`.
    pub steps: Vec<StepMsg>,
    /// The removal tree and histograms behind the plan.
    pub diagnostics: DiagnosticsMsg,
}

/// Whether a plan exists.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum PlanOutcome {
    /// `steps` reach the target.
    Ok,
    /// No plan within the rules and limits; see `reason`.
    Infeasible,
}

/// Why no plan exists.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct InfeasibleMsg {
    /// The kind of reason.
    pub code: InfeasibleCode,
    /// A sentence for a person, naming the objects and sectors concerned.
    pub message: String,
    /// Objects that block the target and cannot be moved (for `unmovable_blocker`).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub blockers: Vec<String>,
}

/// The reasons method.md distinguishes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum InfeasibleCode {
    /// No movable object can be removed (none accessible or placeable) to free the target,
    /// and unmovable objects block it.
    UnmovableBlocker,
    /// The target is not blocked by objects, yet no sector passes IK and collision
    /// (or every removal sequence leaves it so).
    UnreachableTarget,
    /// `max_depth` or `max_nodes` was reached before a leaf.
    BudgetSpent,
}

/// One action of the plan.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct StepMsg {
    /// `remove` (move an obstacle away) or `grasp` (the target, last).
    pub action: StepAction,
    /// The object's id.
    pub object: String,
    /// The arm that acts.
    pub arm: ArmName,
    /// The chosen sector index of that arm's region G.
    pub sector: usize,
    /// The sector's approach angle phi, radians.
    pub phi: f64,
    /// The accessibility value p(sector) when the step was planned.
    pub p: f64,
    /// For `remove`: the [x, y] spot the object is put down at, world frame, metres.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub place: Option<[f64; 2]>,
    /// The TCP poses and full-robot configurations to pass through, in order.
    pub waypoints: Vec<WaypointMsg>,
}

/// The kinds of step.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum StepAction {
    /// Pick an obstacle up and put it down at `place`.
    Remove,
    /// Grasp the target and lift it.
    Grasp,
}

impl StepAction {
    /// The wire name ("remove", "grasp"), for messages and tables.
    pub fn as_str(self) -> &'static str {
        match self {
            StepAction::Remove => "remove",
            StepAction::Grasp => "grasp",
        }
    }
}

/// One goal configuration of a step.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct WaypointMsg {
    /// `pregrasp`, `grasp`, `lift`, `place_above`, `place` or `retreat`.
    pub name: WaypointName,
    /// The acting arm's TCP pose in the world frame.
    pub tcp: PoseMsg,
    /// Every joint of the robot that is not fixed or mimic, by name, radians (or metres).
    pub joints: BTreeMap<String, f64>,
}

/// Waypoint names, in the order they occur.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum WaypointName {
    /// Before the grasp, backed off along the approach.
    Pregrasp,
    /// The hand around the object.
    Grasp,
    /// The object lifted off the table.
    Lift,
    /// Above the placement spot.
    PlaceAbove,
    /// The object set down at the spot.
    Place,
    /// The hand backed off after placing.
    Retreat,
}

/// A pose in the world frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct PoseMsg {
    /// Position, metres.
    pub position: [f64; 3],
    /// Orientation as a unit quaternion [x, y, z, w].
    pub quaternion: [f64; 4],
}

/// What a client needs to draw the paper's figures 5 and 6.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct DiagnosticsMsg {
    /// The removal tree as far as it was built.
    pub tree: RemovalTreeMsg,
    /// The target's histograms per arm: at the root, then after each removal of the plan.
    pub histograms: Vec<HistogramMsg>,
}

/// The removal tree: nodes in the order they were made (node 0 is the root).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RemovalTreeMsg {
    /// Every node made.
    pub nodes: Vec<TreeNodeMsg>,
    /// Parent-to-child edges, each labelled with the object removed.
    pub edges: Vec<TreeEdgeMsg>,
    /// Indices of leaf nodes (states where the target is accessible).
    pub leaves: Vec<usize>,
    /// The leaf the plan follows, if any.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub chosen_leaf: Option<usize>,
    /// True when `max_depth` or `max_nodes` stopped the search.
    #[serde(default)]
    pub budget_spent: bool,
}

/// One state of the removal search.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct TreeNodeMsg {
    /// Index in `nodes`.
    pub id: usize,
    /// The parent's index; none for the root.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub parent: Option<usize>,
    /// Depth: the number of objects removed.
    pub depth: usize,
    /// Ids of the objects removed so far, in removal order.
    pub removed: Vec<String>,
    /// The removal that made this node (none for the root).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub removal: Option<RemovalMsg>,
    /// Whether the target is accessible in this state.
    pub leaf: bool,
    /// The target's best chosen p in this state, when accessible.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub target_p: Option<f64>,
}

/// How one object was removed in the tree.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RemovalMsg {
    /// The object removed.
    pub object: String,
    /// The arm that removed it.
    pub arm: ArmName,
    /// Its chosen sector.
    pub sector: usize,
    /// Its chosen p.
    pub p: f64,
    /// Where it was put, [x, y].
    pub place: [f64; 2],
}

/// A tree edge.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct TreeEdgeMsg {
    /// Parent node index.
    pub from: usize,
    /// Child node index.
    pub to: usize,
    /// The object removed along this edge.
    pub object: String,
}

/// The target's accessibility histogram for one arm in one state.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct HistogramMsg {
    /// Which object the histogram is of.
    pub object: String,
    /// The arm whose region G it covers.
    pub arm: ArmName,
    /// Objects removed before this state (empty at the root).
    pub removed: Vec<String>,
    /// Approach angle phi of each sector, radians.
    pub phi: Vec<f64>,
    /// p(i) per sector (equation 3).
    pub p: Vec<f64>,
    /// Whether p(i) < t.
    pub open: Vec<bool>,
    /// Whether IK found pre-grasp, grasp and lift (null where not evaluated).
    pub ik: Vec<Option<bool>>,
    /// Whether those configurations are collision-free (null where not evaluated).
    pub collision_free: Vec<Option<bool>>,
    /// The accessibility threshold t.
    pub threshold: f64,
}
