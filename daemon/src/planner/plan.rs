//! The planner's answer in domain terms: the ordered steps with their waypoints, the removal
//! tree and the target's histograms (what a client needs for the paper's figures 5 and 6),
//! or the reason there is no plan.

use nalgebra::Isometry3;
use thiserror::Error;

use super::arm::Arm;
use super::params::ParamsError;

/// How thoroughly sectors are checked.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Checks {
    /// Open sectors only: no IK, no collision (the paper's fast heuristic).
    Heuristic,
    /// IK and collision on every waypoint (default).
    #[default]
    Full,
}

/// What to plan: grasp `target` with the allowed `arms`.
#[derive(Debug, Clone, PartialEq)]
pub struct PlanRequest {
    /// The target's id.
    pub target: String,
    /// Arms allowed for the whole plan (non-empty).
    pub arms: Vec<Arm>,
    /// Which checks decide feasibility.
    pub checks: Checks,
}

/// Why the planner could not answer at all (as opposed to answering "infeasible").
#[derive(Debug, Clone, PartialEq, Error)]
pub enum PlanError {
    /// The target is not in the world.
    #[error("no object with id {id:?} in the world")]
    UnknownObject {
        /// The id asked for.
        id: String,
    },
    /// The target is fixed in place (`movable: false`): a grasp ends with its object lifted,
    /// which a fixed one cannot be, so it is no target (it may still block others).
    #[error("object {id:?} is fixed in place (movable: false): a grasp lifts its object, so it cannot be the target")]
    FixedTarget {
        /// The id asked for.
        id: String,
    },
    /// The request allows no arm.
    #[error("the request allows no arm")]
    NoArms,
    /// Every arm the request allows holds an object already.
    #[error("every allowed arm holds an object already ({held}); a hand grasps one object at a time")]
    HandsFull {
        /// Which hand holds what.
        held: String,
    },
    /// The parameters are unusable.
    #[error(transparent)]
    Params(#[from] ParamsError),
    /// The robot's configuration layout does not match its rest configuration.
    #[error("the robot's rest configuration has {got} values for {expected} variables")]
    RobotLayout {
        /// Variables named.
        expected: usize,
        /// Values in the rest configuration.
        got: usize,
    },
    /// The search was asked to stop ([`super::stop_flag::StopFlag`]) before it finished.
    #[error("the search was stopped before it finished")]
    Stopped,
}

/// Waypoint names, in the order they occur.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum WaypointKind {
    /// Before the grasp, backed off along the approach.
    Pregrasp,
    /// The hand around the object.
    Grasp,
    /// The object lifted.
    Lift,
    /// Above the placement spot.
    PlaceAbove,
    /// The object set down.
    Place,
    /// The hand backed off after placing.
    Retreat,
}

/// One goal of a step.
#[derive(Debug, Clone, PartialEq)]
pub struct Waypoint {
    /// Which waypoint.
    pub kind: WaypointKind,
    /// The acting arm's TCP pose in the world frame.
    pub tcp: Isometry3<f64>,
    /// The full-robot configuration (in the robot's variable order); none with heuristic
    /// checks, which solve no IK.
    pub joints: Option<Vec<f64>>,
}

/// The kinds of step.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StepAction {
    /// Move an obstacle out of the way.
    Remove,
    /// Grasp the target (the last step).
    Grasp,
}

/// One action of the plan.
#[derive(Debug, Clone, PartialEq)]
pub struct Step {
    /// Remove or grasp.
    pub action: StepAction,
    /// The object's id.
    pub object: String,
    /// The acting arm.
    pub arm: Arm,
    /// The chosen sector.
    pub sector: usize,
    /// Its approach angle phi, radians.
    pub phi: f64,
    /// p(sector) in the state the step starts from.
    pub p: f64,
    /// For removals: the spot [x, y] the object is put down at.
    pub place: Option<[f64; 2]>,
    /// Waypoints in order.
    pub waypoints: Vec<Waypoint>,
}

/// How one object was removed in a tree node.
#[derive(Debug, Clone, PartialEq)]
pub struct Removal {
    /// The object's id.
    pub object: String,
    /// The arm.
    pub arm: Arm,
    /// The chosen sector.
    pub sector: usize,
    /// Its p.
    pub p: f64,
    /// Where it was put.
    pub place: [f64; 2],
}

/// One node of the removal tree.
#[derive(Debug, Clone, PartialEq)]
pub struct TreeNode {
    /// Index in [`RemovalTree::nodes`].
    pub id: usize,
    /// Parent index; none for the root.
    pub parent: Option<usize>,
    /// Objects removed so far.
    pub depth: usize,
    /// Ids removed so far, in removal order.
    pub removed: Vec<String>,
    /// The removal that made this node.
    pub removal: Option<Removal>,
    /// Whether the target is accessible here.
    pub leaf: bool,
    /// The target's chosen p here, when accessible.
    pub target_p: Option<f64>,
}

/// The removal tree as far as it was built.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct RemovalTree {
    /// Nodes in the order made; node 0 is the root.
    pub nodes: Vec<TreeNode>,
    /// Leaf indices.
    pub leaves: Vec<usize>,
    /// The leaf the plan follows.
    pub chosen_leaf: Option<usize>,
    /// Whether `max_depth` or `max_nodes` stopped the search.
    pub budget_spent: bool,
}

/// An object's histogram for one arm in one state, with what was checked per sector.
#[derive(Debug, Clone, PartialEq)]
pub struct HistogramReport {
    /// The object.
    pub object: String,
    /// The arm.
    pub arm: Arm,
    /// Objects removed before this state.
    pub removed: Vec<String>,
    /// phi per sector, radians.
    pub phi: Vec<f64>,
    /// p per sector.
    pub p: Vec<f64>,
    /// p < t per sector.
    pub open: Vec<bool>,
    /// IK found (none where not evaluated).
    pub ik: Vec<Option<bool>>,
    /// Collision-free (none where not evaluated).
    pub collision_free: Vec<Option<bool>>,
    /// The threshold t.
    pub threshold: f64,
}

/// The kinds of "no plan".
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum InfeasibleCode {
    /// Unmovable objects block the target and removing movable ones cannot help.
    UnmovableBlocker,
    /// The target is not blocked by objects, yet no sector passes IK and collision, or every
    /// removal sequence leaves it so.
    UnreachableTarget,
    /// `max_depth` or `max_nodes` was reached before a leaf.
    BudgetSpent,
}

/// Why there is no plan.
#[derive(Debug, Clone, PartialEq)]
pub struct Infeasibility {
    /// The kind.
    pub code: InfeasibleCode,
    /// A sentence for a person.
    pub message: String,
    /// Unmovable blockers (for `UnmovableBlocker`), by id.
    pub blockers: Vec<String>,
}

/// The planner's answer.
#[derive(Debug, Clone, PartialEq)]
pub struct Plan {
    /// The target's id.
    pub target: String,
    /// The arms allowed.
    pub arms: Vec<Arm>,
    /// The checks used.
    pub checks: Checks,
    /// Names of the configuration variables, the order of every waypoint's `joints`.
    pub variable_names: Vec<String>,
    /// None when the plan reaches the target; the reason otherwise (then `steps` is empty).
    pub infeasible: Option<Infeasibility>,
    /// Removals in order, then the grasp.
    pub steps: Vec<Step>,
    /// The removal tree.
    pub tree: RemovalTree,
    /// The target's histograms per arm: at the root, then after each removal of the plan.
    pub histograms: Vec<HistogramReport>,
}

/// One sampled approach direction of the brute-force reachability analysis.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReachSample {
    /// World-frame angle of the outward approach direction, radians.
    pub angle: f64,
    /// IK found pre-grasp, grasp and lift.
    pub ik: bool,
    /// Those configurations are collision-free (false where IK failed).
    pub collision_free: bool,
}

/// A run of consecutive reachable samples.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Stretch {
    /// Angle of the first sample, radians.
    pub start: f64,
    /// Angle of the last sample, radians.
    pub end: f64,
    /// How many samples.
    pub count: usize,
}

/// The brute-force reachability of an object's circumference by one arm.
#[derive(Debug, Clone, PartialEq)]
pub struct Reachability {
    /// The arm.
    pub arm: Arm,
    /// Sampling step, radians.
    pub step: f64,
    /// One sample per step from angle 0 (world +x), counter-clockwise.
    pub samples: Vec<ReachSample>,
    /// The largest run of reachable samples, wrapping around.
    pub largest_stretch: Option<Stretch>,
}

/// Everything `explain` reports about an object, without planning steps.
#[derive(Debug, Clone, PartialEq)]
pub struct Explanation {
    /// The object.
    pub object: String,
    /// Its histograms per arm in the world as perceived.
    pub histograms: Vec<HistogramReport>,
    /// Brute-force reachability per arm.
    pub reachability: Vec<Reachability>,
    /// The removal tree the planner builds for it.
    pub tree: RemovalTree,
    /// Set when the tree found no way to the object.
    pub infeasible: Option<Infeasibility>,
}
