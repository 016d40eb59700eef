//! A request to cancel a plan, on `plans/{plan_id}/cancel`.

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// Withdraws a waiting plan or stops an executing one. The payload may also be empty, which
/// is a cancel without a reason. A get is answered with the plan's new `PlanStatusMsg`
/// (state `failed`, its message saying it was cancelled) or an `ErrorMsg`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct CancelMsg {
    /// Why, for a person: it goes into the plan's status and the log.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reason: Option<String>,
}
