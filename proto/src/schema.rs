//! JSON Schemas of every message, generated from the types with `schemars`.
//!
//! The committed copies under `proto/schema/` are what the Python clients validate against;
//! the `schemas` test of this crate fails when they are stale and rewrites them when run with
//! `UPDATE_SCHEMAS=1`.

use schemars::{schema_for, Schema};

use crate::{
    CancelMsg, CommandMsg, ErrorMsg, ExplainReply, ExplainRequest, FeedbackMsg, ObjectMsg, PlanMsg,
    PlanStatusMsg, RejectionMsg, SceneMsg, WorldMsg,
};

/// Every message's schema with the file name it is committed under (`proto/schema/{name}`).
///
/// The reply to a command get is a `PlanMsg` (or an `ErrorMsg`), so there is no separate
/// command-reply schema.
pub fn message_schemas() -> Vec<(&'static str, Schema)> {
    vec![
        ("plan.json", schema_for!(PlanMsg)),
        ("scene.json", schema_for!(SceneMsg)),
        ("object.json", schema_for!(ObjectMsg)),
        ("command.json", schema_for!(CommandMsg)),
        ("error.json", schema_for!(ErrorMsg)),
        ("plan_status.json", schema_for!(PlanStatusMsg)),
        ("feedback.json", schema_for!(FeedbackMsg)),
        ("world.json", schema_for!(WorldMsg)),
        ("explain_request.json", schema_for!(ExplainRequest)),
        ("explain_reply.json", schema_for!(ExplainReply)),
        ("rejection.json", schema_for!(RejectionMsg)),
        ("cancel.json", schema_for!(CancelMsg)),
    ]
}

/// The text committed for one schema: pretty JSON with a trailing newline.
pub fn render_schema(schema: &Schema) -> String {
    let mut text = serde_json::to_string_pretty(schema).unwrap_or_default();
    text.push('\n');
    text
}
