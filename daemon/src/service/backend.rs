//! The boundary between the service and the planning core: a trait on wire types, called
//! from blocking threads (never on the async runtime).

use std::collections::BTreeMap;

use clearway_proto::{
    ArmName, ChecksMode, ErrorMsg, ExplainReply, ExplainRequest, HoldMsg, ObjectMsg, PlanMsg, SceneMsg, StepMsg, TableMsg, WorldMsg,
};

use super::resolve::TargetQuery;
pub use crate::planner::stop_flag::StopFlag;

/// What the service asks the planner for, once the command is parsed and the target resolved.
#[derive(Debug, Clone, PartialEq)]
pub struct PlanRequest {
    /// The id of the object to grasp (on the table of the world planned on).
    pub target: String,
    /// Other objects the command matched; reported in the plan.
    pub alternatives: Vec<String>,
    /// The arms allowed, in order of preference (never empty).
    pub arms: Vec<ArmName>,
    /// Full checks or the heuristic.
    pub checks: ChecksMode,
    /// The command's description of the target ("green bottle", or an id). A replan keeps
    /// the target only while it still fits these words, and otherwise resolves them again.
    pub words: TargetQuery,
}

/// The planning core as the service sees it. Every method is blocking and pure in its inputs.
pub trait PlanningBackend: Send + Sync + 'static {
    /// Planner-specific checks of a full scene (beyond the service's: finite, positive, unique).
    fn validate_scene(&self, scene: &SceneMsg) -> Result<(), ErrorMsg>;
    /// Planner-specific checks of a whole world: the world model keeps only worlds that pass,
    /// so that every command can be planned on it.
    fn validate_world(&self, world: &WorldMsg) -> Result<(), ErrorMsg>;
    /// Planner-specific checks of one object standing on `table` among `others` (the world's
    /// objects on the table, the object's own earlier version among them).
    fn validate_object(&self, object: &ObjectMsg, table: &TableMsg, others: &mut dyn Iterator<Item = &ObjectMsg>) -> Result<(), ErrorMsg>;
    /// A plan for `request` in `world`, computed on up to `threads` threads (the plan is the
    /// same for any count); an infeasible plan is `Ok` with status `infeasible`, `Err` means
    /// the planner could not answer. The service sets `plan_id`. Once `stop` is set (the plan
    /// was cancelled) the planner may give up early with [`clearway_proto::ErrorCode::Cancelled`].
    fn plan(&self, world: &WorldMsg, request: &PlanRequest, threads: usize, stop: &StopFlag) -> Result<PlanMsg, ErrorMsg>;
    /// One score per candidate id, lower = more accessible; picks among ambiguous targets.
    fn rank_candidates(&self, world: &WorldMsg, candidates: &[String], arms: &[ArmName]) -> Vec<f64>;
    /// Histograms, reachability and the removal tree of one object, without planning.
    fn explain(&self, world: &WorldMsg, request: &ExplainRequest) -> Result<ExplainReply, ErrorMsg>;
    /// Checks joint positions an executor measured (feedback's `joints`): every name a joint
    /// of the robot, every value finite and within its joint's limits, up to a little slack
    /// for a measurement.
    fn validate_joints(&self, joints: &BTreeMap<String, f64>) -> Result<(), ErrorMsg>;
    /// Where the hand holds `object` (as it stood when grasped) after the succeeded grasp
    /// `step`, with the robot at the measured `joints` (which [`Self::validate_joints`]
    /// passed): the object moved as the hand moved from the step's grasp pose.
    fn hold_at_joints(&self, object: &ObjectMsg, step: &StepMsg, joints: &BTreeMap<String, f64>) -> Result<HoldMsg, ErrorMsg>;
    /// Where the hand holds `object` after the succeeded grasp `step` when neither the step
    /// (planned with heuristic checks) nor the executor gives the arm's joints: at the
    /// posture IK gives for the step's grasp, solved as the full checks solve it (pre-grasp
    /// from rest, grasp, lift). An estimate, since the executor chose its own joints; an
    /// error when IK finds no such posture.
    fn hold_by_ik(&self, object: &ObjectMsg, step: &StepMsg) -> Result<HoldMsg, ErrorMsg>;
}
