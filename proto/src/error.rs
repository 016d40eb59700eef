//! The error body every failed query is replied with (`reply_err`).

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// `{code, message}`: the body of every error reply.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ErrorMsg {
    /// A stable machine-readable code.
    pub code: ErrorCode,
    /// A sentence for a person: what was wrong and what would be right.
    pub message: String,
}

/// Stable error codes; clients branch on these, people read the message.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum ErrorCode {
    /// The payload is not valid JSON, or not of the expected form.
    MalformedPayload,
    /// Well-formed but invalid values: NaN, negative sizes, duplicate ids, out of bounds.
    InvalidValue,
    /// The payload exceeds the configured size or object-count limit.
    PayloadTooLarge,
    /// The command names no object the world has.
    UnknownTarget,
    /// The command's target is fixed in place (`movable: false`): a grasp ends with its
    /// object lifted, which a fixed one cannot be.
    FixedTarget,
    /// The command's verb is not one the parser knows.
    UnknownVerb,
    /// The command text is empty or says nothing plannable.
    EmptyCommand,
    /// The named object id does not exist (explain, deletes).
    UnknownObject,
    /// Every arm the command allows already holds an object.
    HandOccupied,
    /// The plan the command was making was cancelled before it was ready.
    Cancelled,
    /// The planner could not be run (busy, shutting down, internal fault).
    Unavailable,
    /// An unexpected internal error; the message says what.
    Internal,
}

/// Put on `rejected` for every put the daemon refused: puts have no reply, so this is
/// where a perception node, commander or executor learns what was wrong.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RejectionMsg {
    /// The key the refused put arrived on.
    pub key: String,
    /// Why it was refused.
    pub error: ErrorMsg,
    /// The plan the refused put was about (feedback and cancels), when it could be read: every
    /// executor hears every rejection, and this tells it whether the refusal is of its plan.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub plan_id: Option<String>,
    /// The executor the refused feedback named, when it named one: of two executors on one
    /// plan, the one whose feedback was refused is told apart from the other by this.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub executor: Option<String>,
}
