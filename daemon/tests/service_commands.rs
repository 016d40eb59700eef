//! Commands over real Zenoh on loopback: a get is answered with the plan, a put publishes it,
//! ambiguous targets pick the most accessible, explain answers without planning.

mod service_common;

use std::time::Duration;

use clearway_proto::*;
use service_common::*;

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_command_get_is_answered_with_the_published_plan() {
    let (daemon, session) = started(ScriptedBackend::new(Duration::ZERO), |_| {}).await;
    let k = keys();
    let plans = session.declare_subscriber(k.plans_wildcard()).await.unwrap();
    let statuses = session.declare_subscriber(k.plan_status_wildcard()).await.unwrap();
    tokio::time::sleep(Duration::from_millis(200)).await;

    let plan: PlanMsg = get(&session, &k.command(), "Please grasp the green bottle with the right hand.").await.unwrap();
    assert_eq!(plan.target, "T");
    assert_eq!(plan.status, PlanOutcome::Ok);
    assert_eq!(plan.arms, vec![ArmName::Right]);
    assert_eq!(plan.world_revision, 1);
    assert!(plan.alternatives.is_empty());
    let steps: Vec<(StepAction, &str, Option<[f64; 2]>)> =
        plan.steps.iter().map(|s| (s.action, s.object.as_str(), s.place)).collect();
    assert_eq!(
        steps,
        vec![
            (StepAction::Remove, "2", Some([0.40, -0.60])),
            (StepAction::Remove, "1", Some([0.40, -0.48])),
            (StepAction::Grasp, "T", None)
        ]
    );
    assert!(plan.plan_id.starts_with('p'), "{}", plan.plan_id);

    let published: PlanMsg = next(&plans).await;
    assert_eq!(published, plan);
    let planning: PlanStatusMsg = next(&statuses).await;
    let ready: PlanStatusMsg = next(&statuses).await;
    assert_eq!((planning.plan_id.as_str(), planning.state), (plan.plan_id.as_str(), PlanState::Planning));
    assert_eq!((ready.plan_id.as_str(), ready.state, ready.world_revision), (plan.plan_id.as_str(), PlanState::Ready, 1));

    // Structured and JSON-text commands, and the heuristic check mode.
    let by_id: PlanMsg = get(&session, &k.command(), r#"{"task": "grasp", "target": {"id": "0"}, "arms": ["left"]}"#).await.unwrap();
    assert_eq!((by_id.target.as_str(), by_id.arms.clone()), ("0", vec![ArmName::Left]));
    let text: PlanMsg = get(&session, &k.command(), r#"{"text": "fetch the red mug", "checks": "heuristic"}"#).await.unwrap();
    assert_eq!((text.target.as_str(), text.checks), ("2", ChecksMode::Heuristic));
    assert_ne!(text.plan_id, plan.plan_id);
    daemon.stop().await.unwrap();
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_command_put_publishes_a_plan_without_a_reply() {
    let (daemon, session) = started(ScriptedBackend::new(Duration::ZERO), |_| {}).await;
    let k = keys();
    let plans = session.declare_subscriber(k.plans_wildcard()).await.unwrap();
    tokio::time::sleep(Duration::from_millis(200)).await;
    session.put(k.command(), "pick up the red can").await.unwrap();
    let plan: PlanMsg = next(&plans).await;
    assert_eq!(plan.target, "0");
    assert_eq!(plan.arms, vec![ArmName::Right, ArmName::Left]);
    assert_eq!(plan.steps.last().map(|s| s.action), Some(StepAction::Grasp));
    daemon.stop().await.unwrap();
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn an_ambiguous_target_takes_the_most_accessible_and_names_the_others() {
    let (daemon, session) = started(ScriptedBackend::new(Duration::ZERO), |_| {}).await;
    // Three red objects: 1 at 0.494 m from the base, 2 at 0.582 m, 0 at 0.587 m.
    let plan: PlanMsg = get(&session, &keys().command(), "grasp the red object").await.unwrap();
    assert_eq!(plan.target, "1");
    assert_eq!(plan.alternatives, vec!["2".to_owned(), "0".to_owned()]);
    daemon.stop().await.unwrap();
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn explain_answers_without_planning() {
    let backend = ScriptedBackend::new(Duration::ZERO);
    let (daemon, session) = started(backend.clone(), |_| {}).await;
    let reply: ExplainReply = get(&session, &keys().explain(), r#"{"object": "T"}"#).await.unwrap();
    assert_eq!((reply.object.as_str(), reply.world_revision), ("T", 1));
    assert_eq!(reply.tree.leaves, vec![0]);
    assert_eq!(backend.plans.load(std::sync::atomic::Ordering::SeqCst), 0);
    let err = get::<ExplainReply>(&session, &keys().explain(), r#"{"object": "nope"}"#).await.unwrap_err();
    assert_eq!(err.code, ErrorCode::UnknownObject);
    assert!(err.message.contains("T (green bottle)"), "{}", err.message);
    let err = get::<ExplainReply>(&session, &keys().explain(), "T").await.unwrap_err();
    assert_eq!(err.code, ErrorCode::MalformedPayload);
    daemon.stop().await.unwrap();
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn an_infeasible_plan_is_replied_and_its_status_is_failed() {
    let (daemon, session) = started(ScriptedBackend::new(Duration::ZERO), |_| {}).await;
    let k = keys();
    let statuses = session.declare_subscriber(k.plan_status_wildcard()).await.unwrap();
    let mut wall = fixture_scene("paper-exp1").objects[3].clone();
    wall.id = "wall".into();
    wall.movable = false;
    wall.position = [0.66, -0.25, 0.0];
    put_json(&session, &k.object("wall").unwrap(), &wall).await;
    world_until(&session, |w| w.revision == 2).await;
    let plan: PlanMsg = get(&session, &k.command(), "grasp T").await.unwrap();
    assert_eq!(plan.status, PlanOutcome::Infeasible);
    assert_eq!(plan.reason.as_ref().unwrap().blockers, vec!["wall".to_owned()]);
    let _planning: PlanStatusMsg = next(&statuses).await;
    let failed: PlanStatusMsg = next(&statuses).await;
    assert_eq!(failed.state, PlanState::Failed);
    assert!(failed.message.unwrap().contains("wall"));
    daemon.stop().await.unwrap();
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_lone_command_plans_on_every_planning_permit() {
    for concurrency in [2, 1] {
        let backend = ScriptedBackend::new(Duration::ZERO);
        let (daemon, session) = started(backend.clone(), |c| c.limits.planning_concurrency = concurrency).await;
        let k = keys();
        let _: PlanMsg = get(&session, &k.command(), "grasp the green bottle").await.unwrap();
        let _: PlanMsg = get(&session, &k.command(), "grasp the red mug").await.unwrap();
        assert_eq!(*backend.threads.lock().unwrap(), vec![concurrency; 2]);
        daemon.stop().await.unwrap();
    }
}

/// Among several matches, the most accessible one that cannot be planned gives way to the next
/// one that can: "the blue cup" means any blue cup.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn an_ambiguous_target_falls_back_to_a_match_that_can_be_planned() {
    let backend = ScriptedBackend::new(Duration::ZERO);
    let (daemon, session) = started(backend.clone(), |_| {}).await;
    let k = keys();
    let mut cup = fixture_scene("paper-exp1").objects[1].clone();
    cup.label = "cup".into();
    cup.attributes.insert("color".into(), "blue".into());
    let mut wall = cup.clone();
    wall.label = "wall".into();
    wall.movable = false;
    // Cup A is ranked first (nearer the base) but walled in; cup B is free.
    for (id, x, y, object) in [("A", 0.40, 0.50, &cup), ("B", 0.70, 0.55, &cup), ("wall", 0.40, 0.62, &wall)] {
        let mut o = object.clone();
        o.id = id.into();
        o.position = [x, y, 0.0];
        put_json(&session, &k.object(id).unwrap(), &o).await;
    }
    world_until(&session, |w| w.revision == 4).await;
    let plan: PlanMsg = get(&session, &k.command(), "grasp the blue cup").await.unwrap();
    assert_eq!(plan.status, PlanOutcome::Ok);
    assert_eq!((plan.target.as_str(), plan.alternatives.clone()), ("B", vec!["A".to_owned()]));
    assert_eq!(backend.plans.load(std::sync::atomic::Ordering::SeqCst), 2);
    // Asked for by id, the walled-in cup stays infeasible: no other object fits an id.
    let plan: PlanMsg = get(&session, &k.command(), r#"{"task": "grasp", "target": {"id": "A"}}"#).await.unwrap();
    assert_eq!((plan.status, plan.target.as_str()), (PlanOutcome::Infeasible, "A"));
    daemon.stop().await.unwrap();
}

async fn target_of(session: &zenoh::Session, text: &str) -> Result<String, ErrorMsg> {
    get::<PlanMsg>(session, &keys().command(), text).await.map(|plan| plan.target)
}

/// Commands are read against the world's labels and ids: a label of several words is said in
/// order and together, "and lift it" is part of the grasp, an object may be called "arm", and
/// a quoted id names an object whose id is a word the parser would drop.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn commands_name_objects_by_their_labels_in_order_and_by_quoted_ids() {
    let (daemon, session) = started(ScriptedBackend::new(Duration::ZERO), |_| {}).await;
    let k = keys();
    let template = fixture_scene("paper-exp1").objects[1].clone();
    let added =
        [("s", "salt shaker", 0.70, 0.30), ("p", "pepper shaker", 0.80, 0.30), ("sp", "salt and pepper shaker", 0.90, 0.30), ("arm_1", "arm", 0.80, 0.55), ("the", "cup", 0.95, 0.55)];
    for (id, label, x, y) in added {
        let object = ObjectMsg { id: id.into(), label: label.into(), position: [x, y, 0.0], ..template.clone() };
        put_json(&session, &k.object(id).unwrap(), &object).await;
    }
    world_until(&session, |w| w.revision == 1 + added.len() as u64).await;

    assert_eq!(target_of(&session, "grasp the salt and pepper shaker").await, Ok("sp".to_owned()));
    assert_eq!(target_of(&session, "grasp the salt shaker").await, Ok("s".to_owned()));
    let two = target_of(&session, "grasp the salt shaker and the pepper shaker").await.unwrap_err();
    assert_eq!(two.code, ErrorCode::InvalidValue);
    assert!(two.message.contains("send one command for each: \"grasp the salt shaker\" and \"grasp the pepper shaker\""), "{}", two.message);

    let plain: PlanMsg = get(&session, &k.command(), "grasp the jar").await.unwrap();
    let lifted: PlanMsg = get(&session, &k.command(), "grasp the jar and then lift it up").await.unwrap();
    assert_eq!((lifted.target.as_str(), &lifted.steps, &lifted.arms), (plain.target.as_str(), &plain.steps, &plain.arms));
    let put = target_of(&session, "grasp the jar and put it on the shelf").await.unwrap_err();
    assert_eq!(put.code, ErrorCode::UnknownVerb);
    assert!(put.message.contains("\"put it on the shelf\"") && put.message.contains("plans grasps only"), "{}", put.message);

    assert_eq!(target_of(&session, "grasp the arm").await, Ok("arm_1".to_owned()));
    let by_left: PlanMsg = get(&session, &k.command(), "grasp the arm with the left arm").await.unwrap();
    assert_eq!((by_left.target.as_str(), by_left.arms.clone()), ("arm_1", vec![ArmName::Left]));

    assert_eq!(target_of(&session, "grasp \"the\"").await, Ok("the".to_owned()));
    let wrong_case = target_of(&session, "grasp 'The'").await.unwrap_err();
    assert_eq!(wrong_case.code, ErrorCode::UnknownTarget);
    assert!(wrong_case.message.contains("has the id \"The\"") && wrong_case.message.contains("the (red cup)"), "{}", wrong_case.message);
    daemon.stop().await.unwrap();
}
