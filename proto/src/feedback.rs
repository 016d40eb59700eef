//! Executor feedback on `executor/feedback` and plan status on `plans/{id}/status`.

use std::collections::BTreeMap;

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// One event of an executor working through a plan.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct FeedbackMsg {
    /// The plan being executed.
    pub plan_id: String,
    /// Index into the plan's `steps`.
    pub step: usize,
    /// What happened to that step.
    pub event: StepEvent,
    /// Why it failed, for a person; only with `failed`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub message: Option<String>,
    /// When the event happened, seconds, on the clock of the scenes' `stamp` (the robot's
    /// wall clock). With it, a stamped scene captured before a succeeded step, but delivered
    /// after it, does not undo the step's effect on its object.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stamp: Option<f64>,
    /// Who executes the plan: any name unique among the executors (a Zenoh session id, a
    /// host name), at most 128 characters. The first accepted feedback that names one claims
    /// the plan for it, and feedback naming another is then refused, so that two executors
    /// that both took a plan never run it twice. Feedback without it is taken from anyone.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub executor: Option<String>,
    /// The robot's joint positions when the step ended, by joint name, radians (metres for a
    /// prismatic joint), as the executor measured them; only with `succeeded`. A succeeded
    /// grasp's hold then stands there, wherever the arm ended (a carry posture, or a plan with
    /// heuristic checks, which has no joints), instead of at the plan's last waypoint. Every
    /// name must be a joint of the robot and every value within its limits (by 0.02 rad or
    /// 2 cm); joints left out are taken at rest.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub joints: Option<BTreeMap<String, f64>>,
}

/// What an executor reports about one step.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum StepEvent {
    /// The executor began the step.
    Started,
    /// The step completed; its effect on the world is applied.
    Succeeded,
    /// The step failed; the plan fails and the daemon replans.
    Failed,
}

/// The life-cycle state of a plan.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum PlanState {
    /// The planner is working on it.
    Planning,
    /// Published and waiting for an executor.
    Ready,
    /// An executor has started a step.
    Executing,
    /// Every step succeeded.
    Done,
    /// A step failed, planning found no plan, or no executor took it up in time.
    Failed,
    /// Replaced by a newer plan (a replan, or a scene change made it stale).
    Superseded,
}

impl PlanState {
    /// The wire name ("ready", "executing", ...), for messages.
    pub fn as_str(self) -> &'static str {
        match self {
            PlanState::Planning => "planning",
            PlanState::Ready => "ready",
            PlanState::Executing => "executing",
            PlanState::Done => "done",
            PlanState::Failed => "failed",
            PlanState::Superseded => "superseded",
        }
    }
}

/// Published on `plans/{plan_id}/status` at every change of state.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct PlanStatusMsg {
    /// The plan this status is about.
    pub plan_id: String,
    /// Its new state.
    pub state: PlanState,
    /// The world revision at this change.
    pub world_revision: u64,
    /// For `superseded`: the plan that replaces it, when there is one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub superseded_by: Option<String>,
    /// For `failed` and `superseded`: why, for a person.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub message: Option<String>,
    /// For `executing`: the executor that claimed the plan, when its feedback named one. An
    /// executor that sent `started` knows from it whether the plan is its own to run.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub executor: Option<String>,
}
