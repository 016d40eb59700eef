//! The committed JSON Schemas under `proto/schema/` must match the types.
//! Run with `UPDATE_SCHEMAS=1` to rewrite them.

use std::path::PathBuf;

use clearway_proto::schema::{message_schemas, render_schema};

fn schema_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("schema")
}

#[test]
fn committed_schemas_are_current() {
    let update = std::env::var_os("UPDATE_SCHEMAS").is_some_and(|v| v == "1");
    let dir = schema_dir();
    let mut stale = Vec::new();
    for (name, schema) in message_schemas() {
        let fresh = render_schema(&schema);
        let path = dir.join(name);
        let committed = std::fs::read_to_string(&path).unwrap_or_default();
        if committed != fresh {
            if update {
                std::fs::create_dir_all(&dir).expect("create proto/schema");
                std::fs::write(&path, fresh).expect("write schema");
            } else {
                stale.push(name);
            }
        }
    }
    assert!(stale.is_empty(), "stale schemas {stale:?}: rerun with UPDATE_SCHEMAS=1 and commit proto/schema/");
}

#[test]
fn every_message_has_one_schema_file() {
    let names: Vec<&str> = message_schemas().iter().map(|(n, _)| *n).collect();
    for expected in [
        "plan.json", "scene.json", "object.json", "command.json", "error.json", "plan_status.json",
        "feedback.json", "world.json", "explain_request.json", "explain_reply.json", "rejection.json",
    ] {
        assert!(names.contains(&expected), "{expected} missing");
    }
    let mut sorted = names.clone();
    sorted.sort_unstable();
    sorted.dedup();
    assert_eq!(sorted.len(), names.len(), "duplicate schema names");
}

#[test]
fn scene_schema_requires_objects_and_knows_both_shapes() {
    let (_, scene) = message_schemas().into_iter().find(|(n, _)| *n == "scene.json").unwrap();
    let text = render_schema(&scene);
    let value: serde_json::Value = serde_json::from_str(&text).unwrap();
    assert_eq!(value["required"], serde_json::json!(["objects"]));
    assert!(text.contains("\"cylinder\"") && text.contains("\"box\""));
}
