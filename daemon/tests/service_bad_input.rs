//! Bad input over real Zenoh: every refused get gets an error reply, every refused put a
//! rejection on `rejected`; the world is unchanged and the daemon keeps serving.

mod service_common;

use std::time::Duration;

use clearway_proto::*;
use service_common::*;

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn refused_command_gets_are_error_replies() {
    let (daemon, session) = started(ScriptedBackend::new(Duration::ZERO), |c| c.limits.max_payload_bytes = 4096).await;
    let k = keys();
    let cases: Vec<(Vec<u8>, ErrorCode, &str)> = vec![
        (b"grasp the purple elephant".to_vec(), ErrorCode::UnknownTarget, "T (green bottle)"),
        (b"throw the green bottle".to_vec(), ErrorCode::UnknownVerb, "pick up"),
        (b"".to_vec(), ErrorCode::EmptyCommand, "empty"),
        (b"  ?! ".to_vec(), ErrorCode::EmptyCommand, "empty"),
        (br#"{"text": "grasp T", "arms": ["middle"]}"#.to_vec(), ErrorCode::MalformedPayload, "not valid"),
        (br#"{"task": "grasp", "target": {"id": 7}}"#.to_vec(), ErrorCode::MalformedPayload, "not valid"),
        (br#"{"task": "grasp", "target": {}}"#.to_vec(), ErrorCode::EmptyCommand, "names no"),
        (vec![b'x'; 5000], ErrorCode::PayloadTooLarge, "4096"),
    ];
    for (payload, code, says) in cases {
        let err = get::<PlanMsg>(&session, &k.command(), payload.clone()).await.unwrap_err();
        assert_eq!(err.code, code, "{}", String::from_utf8_lossy(&payload[..payload.len().min(60)]));
        assert!(err.message.contains(says), "{}", err.message);
    }
    // Still serving.
    let plan: PlanMsg = get(&session, &k.command(), "grasp the green bottle").await.unwrap();
    assert_eq!(plan.target, "T");
    daemon.stop().await.unwrap();
}

fn object_json(id: &str, position: &str, shape: &str) -> String {
    format!(r#"{{"id": "{id}", "label": "cup", "position": {position}, "shape": {shape}}}"#)
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn refused_puts_are_rejected_and_leave_the_world_unchanged() {
    let (daemon, session) = started(ScriptedBackend::new(Duration::ZERO), |_| {}).await;
    let k = keys();
    let rejected = session.declare_subscriber(k.rejected()).await.unwrap();
    tokio::time::sleep(Duration::from_millis(200)).await;
    let before = world(&session).await;
    assert_eq!(before.revision, 1);

    let cyl = r#"{"type": "cylinder", "radius": 0.03, "height": 0.1}"#;
    let good = |id: &str| object_json(id, "[0.6, 0.1, 0.0]", cyl);
    let huge: String = {
        let objects: Vec<String> = (0..10_000).map(|i| good(&format!("o{i}"))).collect();
        format!(r#"{{"objects": [{}]}}"#, objects.join(","))
    };
    let many: String = {
        let objects: Vec<String> = (0..1001).map(|i| object_json(&format!("{i}"), "[0.6,0,0]", r#"{"type":"box","size":[0.1,0.1,0.1]}"#)).collect();
        format!(r#"{{"objects":[{}]}}"#, objects.join(","))
    };
    let cases: Vec<(String, String, ErrorCode)> = vec![
        (k.scene(), "{\"objects\": [".into(), ErrorCode::MalformedPayload),
        (k.scene(), "[1, 2]".into(), ErrorCode::MalformedPayload),
        (k.scene(), format!(r#"{{"objects": [{}, {}]}}"#, good("a"), good("a")), ErrorCode::InvalidValue),
        (k.scene(), format!(r#"{{"objects": [{}]}}"#, object_json("a", "[1e400, 0, 0]", cyl)), ErrorCode::MalformedPayload),
        (k.scene(), format!(r#"{{"objects": [{}]}}"#, object_json("a", "[NaN, 0, 0]", cyl)), ErrorCode::MalformedPayload),
        (k.scene(), format!(r#"{{"objects": [{}]}}"#, object_json("a", "[0.6, 0, 0]", r#"{"type": "cylinder", "radius": -0.03, "height": 0.1}"#)), ErrorCode::InvalidValue),
        (k.scene(), format!(r#"{{"objects": [{}]}}"#, object_json("a", "[0.6, 0, 0]", r#"{"type": "cylinder", "radius": 0.03, "height": 3.0}"#)), ErrorCode::InvalidValue),
        (k.scene(), format!(r#"{{"objects": [{}], "extra": 1}}"#, good("a")), ErrorCode::MalformedPayload),
        (k.scene(), huge, ErrorCode::PayloadTooLarge),
        (k.scene(), many, ErrorCode::PayloadTooLarge),
        (k.object("b").unwrap(), good("c"), ErrorCode::InvalidValue),
        (k.object("b").unwrap(), object_json("b", "[0.6, \"x\", 0]", cyl), ErrorCode::MalformedPayload),
        (k.object("b").unwrap(), object_json("b", "[0.6, 0, 0]", r#"{"type": "box", "size": [0.1, -1, 0.1]}"#), ErrorCode::InvalidValue),
        (k.command(), "grasp the purple elephant".into(), ErrorCode::UnknownTarget),
        (k.command(), "dance".into(), ErrorCode::UnknownVerb),
        (k.feedback(), r#"{"plan_id": "nope", "step": 0, "event": "started"}"#.into(), ErrorCode::InvalidValue),
        (k.feedback(), r#"{"plan_id": "nope", "step": -1, "event": "started"}"#.into(), ErrorCode::MalformedPayload),
    ];
    for (key, payload, code) in cases {
        session.put(&key, payload.clone().into_bytes()).await.unwrap();
        let rejection: RejectionMsg = next(&rejected).await;
        assert_eq!(rejection.key, key);
        assert_eq!(rejection.error.code, code, "{}: {}", &payload[..payload.len().min(80)], rejection.error.message);
    }
    session.delete(k.object("not-there").unwrap()).await.unwrap();
    let rejection: RejectionMsg = next(&rejected).await;
    assert_eq!(rejection.error.code, ErrorCode::UnknownObject);

    assert_eq!(world(&session).await, before, "refused messages change nothing");
    // And the daemon keeps serving: a good upsert and delete still apply.
    session.put(k.object("b").unwrap(), good("b")).await.unwrap();
    let after = world_until(&session, |w| w.revision == 2).await;
    assert!(after.objects.iter().any(|o| o.id == "b"));
    session.delete(k.object("b").unwrap()).await.unwrap();
    let after = world_until(&session, |w| w.revision == 3).await;
    assert_eq!(after.objects, before.objects);
    assert!(nothing_within(&rejected, Duration::from_millis(200)).await);
    daemon.stop().await.unwrap();
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_flood_of_commands_past_the_limit_is_refused_at_once_and_the_daemon_serves_on() {
    let backend = ScriptedBackend::new(Duration::from_millis(400));
    let (daemon, session) = started(backend, |c| {
        c.limits.planning_concurrency = 1;
        c.limits.max_pending_requests = 2;
    })
    .await;
    let k = keys();
    let flood: Vec<_> = (0..5)
        .map(|_| {
            let (session, key) = (session.clone(), k.command());
            tokio::spawn(async move { get::<PlanMsg>(&session, &key, "grasp the green bottle").await })
        })
        .collect();
    let mut answers = Vec::new();
    for task in flood {
        answers.push(task.await.unwrap());
    }
    // Refused, not queued: queued ones would all be planned in the end.
    let planned = answers.iter().filter(|a| a.is_ok()).count();
    let refused: Vec<&ErrorMsg> = answers.iter().filter_map(|a| a.as_ref().err()).collect();
    assert_eq!((planned, refused.len()), (2, 3), "{answers:?}");
    for e in &refused {
        assert_eq!(e.code, ErrorCode::Unavailable);
        assert!(e.message.contains("limits.max_pending_requests") && e.message.contains("answering 2 commands"), "{}", e.message);
    }
    // Once answered, the slots are free again.
    let plan: PlanMsg = get(&session, &k.command(), "grasp the green bottle").await.unwrap();
    assert_eq!(plan.status, PlanOutcome::Ok);
    daemon.stop().await.unwrap();
}
