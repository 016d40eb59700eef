//! The executor loop over real Zenoh: feedback moves obstacles and attaches the target; a
//! failed step fails the plan, the daemon replans and supersedes it; a scene change near a
//! waiting plan supersedes it too.

mod service_common;

use std::collections::BTreeMap;
use std::sync::atomic::Ordering;
use std::time::Duration;

use clearway_proto::*;
use service_common::*;

fn feedback(plan_id: &str, step: usize, event: StepEvent) -> FeedbackMsg {
    FeedbackMsg { plan_id: plan_id.into(), step, event, message: None, stamp: None, executor: None, joints: None }
}

/// A subscriber's samples, in order.
type Samples = zenoh::pubsub::Subscriber<zenoh::handlers::FifoChannelHandler<zenoh::sample::Sample>>;

/// A daemon started with `backend` and `config`, and a session that sees every plan and plan
/// status it publishes from then on.
async fn watched(
    backend: std::sync::Arc<ScriptedBackend>,
    config: impl FnOnce(&mut clearway::service::Config),
) -> (Daemon, zenoh::Session, clearway_proto::Keys, Samples, Samples) {
    let (daemon, session) = started(backend, config).await;
    let k = keys();
    let plans = session.declare_subscriber(k.plans_wildcard()).await.unwrap();
    let statuses = session.declare_subscriber(k.plan_status_wildcard()).await.unwrap();
    // The subscriptions reach the daemon before anything is published.
    tokio::time::sleep(Duration::from_millis(200)).await;
    (daemon, session, k, plans, statuses)
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn executed_steps_change_the_world_and_finish_the_plan() {
    let (daemon, session) = started(ScriptedBackend::new(Duration::ZERO), |_| {}).await;
    let k = keys();
    let statuses = session.declare_subscriber(k.plan_status_wildcard()).await.unwrap();
    tokio::time::sleep(Duration::from_millis(200)).await;
    let plan: PlanMsg = get(&session, &k.command(), "grasp the green bottle with the right hand").await.unwrap();
    let id = plan.plan_id.clone();
    let _: PlanStatusMsg = next(&statuses).await; // planning
    let _: PlanStatusMsg = next(&statuses).await; // ready

    put_json(&session, &k.feedback(), &feedback(&id, 0, StepEvent::Started)).await;
    let executing: PlanStatusMsg = next(&statuses).await;
    assert_eq!((executing.plan_id.as_str(), executing.state), (id.as_str(), PlanState::Executing));
    put_json(&session, &k.feedback(), &feedback(&id, 0, StepEvent::Succeeded)).await;
    let w = world_until(&session, |w| w.revision == 2).await;
    let moved = w.objects.iter().find(|o| o.id == "2").unwrap();
    assert_eq!(moved.position, [0.40, -0.60, 0.0]);
    put_json(&session, &k.feedback(), &feedback(&id, 1, StepEvent::Succeeded)).await;
    put_json(&session, &k.feedback(), &feedback(&id, 2, StepEvent::Started)).await;
    put_json(&session, &k.feedback(), &feedback(&id, 2, StepEvent::Succeeded)).await;
    let done: PlanStatusMsg = next(&statuses).await;
    assert_eq!((done.state, done.world_revision), (PlanState::Done, 4));
    let w = world(&session).await;
    assert_eq!(w.revision, 4);
    assert_eq!(w.objects.iter().find(|o| o.id == "1").unwrap().position, [0.40, -0.48, 0.0]);
    assert!(w.objects.iter().all(|o| o.id != "T"), "the target is off the table");
    assert_eq!(w.held.len(), 1);
    assert_eq!((w.held[0].arm, w.held[0].object.id.as_str()), (ArmName::Right, "T"));
    daemon.stop().await.unwrap();
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_failed_step_replans_under_a_new_id_and_supersedes_the_old_plan() {
    let (daemon, session) = started(ScriptedBackend::new(Duration::ZERO), |_| {}).await;
    let k = keys();
    let plans = session.declare_subscriber(k.plans_wildcard()).await.unwrap();
    let statuses = session.declare_subscriber(k.plan_status_wildcard()).await.unwrap();
    tokio::time::sleep(Duration::from_millis(200)).await;
    let first: PlanMsg = get(&session, &k.command(), "grasp the green bottle with the right hand").await.unwrap();
    let _: PlanMsg = next(&plans).await;
    let _: PlanStatusMsg = next(&statuses).await;
    let _: PlanStatusMsg = next(&statuses).await;
    put_json(&session, &k.feedback(), &feedback(&first.plan_id, 0, StepEvent::Succeeded)).await;
    let _: PlanStatusMsg = next(&statuses).await; // executing
    let mut failed = feedback(&first.plan_id, 1, StepEvent::Failed);
    failed.message = Some("object slipped".into());
    put_json(&session, &k.feedback(), &failed).await;

    let status: PlanStatusMsg = next(&statuses).await;
    assert_eq!((status.plan_id.as_str(), status.state), (first.plan_id.as_str(), PlanState::Failed));
    assert!(status.message.unwrap().contains("object slipped"));
    let replan: PlanMsg = next(&plans).await;
    assert_ne!(replan.plan_id, first.plan_id);
    assert_eq!(replan.world_revision, 2, "made on the world after the executed step");
    assert_eq!(replan.target, "T");
    let objects: Vec<&str> = replan.steps.iter().map(|s| s.object.as_str()).collect();
    assert_eq!(objects, vec!["1", "T"], "obstacle 2 is already out of the way");
    let mut seen = Vec::new();
    for _ in 0..3 {
        let s: PlanStatusMsg = next(&statuses).await;
        seen.push((s.plan_id.clone(), s.state, s.superseded_by.clone()));
    }
    assert!(seen.contains(&(replan.plan_id.clone(), PlanState::Ready, None)), "{seen:?}");
    assert!(seen.contains(&(first.plan_id.clone(), PlanState::Superseded, Some(replan.plan_id.clone()))), "{seen:?}");
    // The old plan takes no more feedback.
    let rejected = session.declare_subscriber(k.rejected()).await.unwrap();
    tokio::time::sleep(Duration::from_millis(200)).await;
    let named = FeedbackMsg { executor: Some("arm_controller".into()), ..feedback(&first.plan_id, 1, StepEvent::Succeeded) };
    put_json(&session, &k.feedback(), &named).await;
    let r: RejectionMsg = next(&rejected).await;
    assert!(r.error.message.contains("is superseded"), "{}", r.error.message);
    // The rejection names what was refused, so each executor can tell its own refusals apart.
    assert_eq!((r.plan_id.as_deref(), r.executor.as_deref()), (Some(first.plan_id.as_str()), Some("arm_controller")));
    daemon.stop().await.unwrap();
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_scene_change_near_a_waiting_plan_supersedes_it() {
    let (daemon, session) = started(ScriptedBackend::new(Duration::ZERO), |_| {}).await;
    let k = keys();
    let plans = session.declare_subscriber(k.plans_wildcard()).await.unwrap();
    let statuses = session.declare_subscriber(k.plan_status_wildcard()).await.unwrap();
    tokio::time::sleep(Duration::from_millis(200)).await;
    let first: PlanMsg = get(&session, &k.command(), "grasp T with the right hand").await.unwrap();
    let _: PlanMsg = next(&plans).await;
    let _: PlanStatusMsg = next(&statuses).await;
    let _: PlanStatusMsg = next(&statuses).await;

    // Far away (more than 0.25 m from T, 1, 2 and the placements): the plan keeps waiting.
    let mut far = fixture_scene("paper-exp1").objects[0].clone();
    far.id = "far".into();
    far.position = [0.9, 0.6, 0.0];
    put_json(&session, &k.object("far").unwrap(), &far).await;
    world_until(&session, |w| w.revision == 2).await;
    assert!(nothing_within(&statuses, Duration::from_millis(300)).await);

    // Next to the target: replanned and superseded.
    let mut near = far.clone();
    near.id = "near".into();
    near.position = [0.70, -0.15, 0.0];
    put_json(&session, &k.object("near").unwrap(), &near).await;
    let replan: PlanMsg = next(&plans).await;
    assert_eq!(replan.world_revision, 3);
    assert!(replan.steps.iter().any(|s| s.object == "near"));
    let mut seen = Vec::new();
    for _ in 0..3 {
        let s: PlanStatusMsg = next(&statuses).await;
        seen.push((s.plan_id.clone(), s.state, s.superseded_by.clone()));
    }
    assert!(seen.contains(&(first.plan_id.clone(), PlanState::Superseded, Some(replan.plan_id.clone()))), "{seen:?}");
    daemon.stop().await.unwrap();
}

/// A burst of updates near a waiting plan costs one replan while it runs, not one per
/// update, and the replacement ends up made on the last world of the burst.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_burst_of_changes_near_a_waiting_plan_is_replanned_once_at_a_time() {
    let backend = ScriptedBackend::new(Duration::from_millis(300));
    let (daemon, session) = started(backend.clone(), |_| {}).await;
    let k = keys();
    let plans = session.declare_subscriber(k.plans_wildcard()).await.unwrap();
    tokio::time::sleep(Duration::from_millis(200)).await;
    let first: PlanMsg = get(&session, &k.command(), "grasp T with the right hand").await.unwrap();
    let _: PlanMsg = next(&plans).await;
    assert_eq!(backend.plans.load(Ordering::SeqCst), 1);

    // Ten nudges of an object next to the target, faster than one plan takes. Each is wider
    // than `replan.position_tolerance` (5 mm), so a replan made on any world but the last is
    // replanned again, and the last replan is made on the last world however the nudges and
    // the replans interleave.
    let mut near = fixture_scene("paper-exp1").objects[0].clone();
    near.id = "near".into();
    let last_y = -0.15 + 0.006 * 9.0;
    for i in 0..10 {
        near.position = [0.70, -0.15 + 0.006 * i as f64, 0.0];
        put_json(&session, &k.object("near").unwrap(), &near).await;
    }
    let last_revision = world_until(&session, |w| w.objects.iter().any(|o| o.id == "near" && (o.position[1] - last_y).abs() < 1e-9)).await.revision;
    // Replans follow until one is made on the last world; then all is quiet.
    let mut replans = Vec::new();
    loop {
        let plan: PlanMsg = next(&plans).await;
        let done = plan.world_revision == last_revision;
        replans.push(plan);
        if done {
            break;
        }
    }
    assert!(nothing_within(&plans, Duration::from_millis(800)).await);
    // One for the first nudge, at most one more for the nudges made while it ran (and, on a
    // slow machine, a third at most): never one per nudge.
    assert!(replans.len() <= 3, "{} replans for 10 nudges", replans.len());
    assert_eq!(backend.plans.load(Ordering::SeqCst), 1 + replans.len());
    assert_ne!(replans[0].plan_id, first.plan_id);
    daemon.stop().await.unwrap();
}

/// The status messages of plan `plan_id` until one in `state` arrives.
async fn status_of(statuses: &zenoh::pubsub::Subscriber<zenoh::handlers::FifoChannelHandler<zenoh::sample::Sample>>, plan_id: &str, state: PlanState) -> PlanStatusMsg {
    loop {
        let s: PlanStatusMsg = next(statuses).await;
        if s.plan_id == plan_id && s.state == state {
            return s;
        }
    }
}

/// Two green bottles, T (the nearer, chosen) and G2 (the alternative), and a waiting plan for
/// "the green bottle"; then `change` made to T, whose replan must take G2 alone, and to G2.
/// Returns the last plan's superseded status (it has no replacement), and the daemon, the
/// session and the plans subscriber for further checks.
async fn green_bottles_changed_one_by_one(change: impl Fn(&mut ObjectMsg)) -> (Daemon, zenoh::Session, Samples, PlanStatusMsg) {
    let (daemon, session, k, plans, statuses) = watched(ScriptedBackend::new(Duration::ZERO), |_| {}).await;
    let scene = fixture_scene("paper-exp1");
    let mut target = scene.objects.iter().find(|o| o.id == "T").unwrap().clone();
    let mut other = target.clone();
    other.id = "G2".into();
    other.position = [0.9, 0.6, 0.0];
    put_json(&session, &k.object("G2").unwrap(), &other).await;
    world_until(&session, |w| w.revision == 2).await;
    let first: PlanMsg = get(&session, &k.command(), "grasp the green bottle with the right hand").await.unwrap();
    assert_eq!((first.target.as_str(), first.alternatives.clone()), ("T", vec!["G2".to_owned()]));
    let _: PlanMsg = next(&plans).await;

    change(&mut target);
    put_json(&session, &k.object("T").unwrap(), &target).await;
    let replan: PlanMsg = next(&plans).await;
    assert_eq!(replan.world_revision, 3);
    assert_eq!(replan.target, "G2", "T no longer fits the command");
    assert!(replan.alternatives.is_empty(), "{:?}", replan.alternatives);
    let superseded = status_of(&statuses, &first.plan_id, PlanState::Superseded).await;
    assert_eq!(superseded.superseded_by.as_deref(), Some(replan.plan_id.as_str()));

    change(&mut other);
    put_json(&session, &k.object("G2").unwrap(), &other).await;
    let superseded = status_of(&statuses, &replan.plan_id, PlanState::Superseded).await;
    assert_eq!(superseded.superseded_by, None);
    (daemon, session, plans, superseded)
}

/// A replan follows the command's words: when perception now calls the target something the
/// command did not ask for, the replacement takes another object that fits, and when none
/// does, the stale plan is superseded with no replacement rather than replanned for the wrong
/// object.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_replan_takes_an_object_that_still_fits_the_commands_words() {
    let (daemon, _session, plans, superseded) = green_bottles_changed_one_by_one(|o| {
        o.attributes.insert("color".into(), "red".into());
    })
    .await;
    let message = superseded.message.unwrap();
    assert!(message.contains("\"G2\" no longer fits \"green bottle\""), "{message}");
    assert!(message.contains("no object on the table matches"), "{message}");
    assert!(nothing_within(&plans, Duration::from_millis(300)).await, "no plan for an object the command did not name");
    daemon.stop().await.unwrap();
}

/// A waiting plan whose target perception now reports fixed in place (`movable: false`) is
/// replanned for another object that fits, and with none left, superseded saying why.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_target_reported_fixed_gives_way_to_a_movable_one() {
    let (daemon, session, plans, superseded) = green_bottles_changed_one_by_one(|o| o.movable = false).await;
    let message = superseded.message.unwrap();
    assert!(message.contains("\"G2\" is fixed in place now (movable: false), and \"green bottle\" fits only objects fixed in place"), "{message}");
    assert!(nothing_within(&plans, Duration::from_millis(300)).await, "no plan for an object fixed in place");
    let refused = get::<PlanMsg>(&session, &keys().command(), "grasp the green bottle").await.unwrap_err();
    assert_eq!(refused.code, ErrorCode::FixedTarget);
    daemon.stop().await.unwrap();
}

/// Perception's delete of an object in a hand empties the hand (it was handed over), and
/// the hand takes part in commands again.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_delete_of_the_held_object_frees_its_hand() {
    let (daemon, session) = started(ScriptedBackend::new(Duration::ZERO), |_| {}).await;
    let k = keys();
    tokio::time::sleep(Duration::from_millis(200)).await;
    let plan: PlanMsg = get(&session, &k.command(), "bring me T with the right hand").await.unwrap();
    for step in 0..plan.steps.len() {
        put_json(&session, &k.feedback(), &feedback(&plan.plan_id, step, StepEvent::Succeeded)).await;
    }
    let held = world_until(&session, |w| !w.held.is_empty()).await;
    assert_eq!((held.held[0].arm, held.held[0].object.id.as_str()), (ArmName::Right, "T"));
    let busy = get::<PlanMsg>(&session, &k.command(), "grasp the red can with the right hand").await.unwrap_err();
    assert_eq!(busy.code, ErrorCode::HandOccupied);
    assert!(busy.message.contains("or deletes it"), "{}", busy.message);

    session.delete(k.object("T").unwrap()).await.unwrap();
    let emptied = world_until(&session, |w| w.held.is_empty()).await;
    assert_eq!(emptied.revision, held.revision + 1);
    assert!(emptied.objects.iter().all(|o| o.id != "T"));
    let next_plan: PlanMsg = get(&session, &k.command(), "grasp the red can with the right hand").await.unwrap();
    assert_eq!(next_plan.arms, vec![ArmName::Right]);
    daemon.stop().await.unwrap();
}

/// A ready plan that no executor starts within `replan.ready_timeout_s` fails, and later
/// world changes near it no longer replan it.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_ready_plan_nobody_starts_fails_after_the_timeout() {
    let backend = ScriptedBackend::new(Duration::ZERO);
    let (daemon, session) = started(backend.clone(), |c| c.replan.ready_timeout_s = 1).await;
    let k = keys();
    let statuses = session.declare_subscriber(k.plan_status_wildcard()).await.unwrap();
    tokio::time::sleep(Duration::from_millis(200)).await;
    let plan: PlanMsg = get(&session, &k.command(), "grasp T with the right hand").await.unwrap();
    let asked = std::time::Instant::now();
    let failed = status_of(&statuses, &plan.plan_id, PlanState::Failed).await;
    let waited = asked.elapsed();
    assert!(waited >= Duration::from_millis(900), "failed after {waited:?}, before its timeout");
    assert!(failed.message.as_deref().unwrap().starts_with("not taken up"), "{:?}", failed.message);
    // A change next to it no longer makes a plan.
    let mut near = fixture_scene("paper-exp1").objects[0].clone();
    near.id = "near".into();
    near.position = [0.70, -0.15, 0.0];
    put_json(&session, &k.object("near").unwrap(), &near).await;
    world_until(&session, |w| w.objects.iter().any(|o| o.id == "near")).await;
    assert!(nothing_within(&statuses, Duration::from_millis(300)).await);
    assert_eq!(backend.plans.load(Ordering::SeqCst), 1);
    daemon.stop().await.unwrap();
}

/// A failed step whose request cannot be replanned (the target left the table meanwhile)
/// says so on the failed plan's status, instead of leaving the commander waiting.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_failed_step_without_a_replan_says_why_on_its_status() {
    let (daemon, session) = started(ScriptedBackend::new(Duration::ZERO), |_| {}).await;
    let k = keys();
    let statuses = session.declare_subscriber(k.plan_status_wildcard()).await.unwrap();
    tokio::time::sleep(Duration::from_millis(200)).await;
    let plan: PlanMsg = get(&session, &k.command(), "grasp T with the right hand").await.unwrap();
    put_json(&session, &k.feedback(), &feedback(&plan.plan_id, 0, StepEvent::Started)).await;
    status_of(&statuses, &plan.plan_id, PlanState::Executing).await;
    session.delete(k.object("T").unwrap()).await.unwrap();
    world_until(&session, |w| w.objects.iter().all(|o| o.id != "T")).await;
    put_json(&session, &k.feedback(), &feedback(&plan.plan_id, 0, StepEvent::Failed)).await;
    let first = status_of(&statuses, &plan.plan_id, PlanState::Failed).await;
    assert!(first.message.unwrap().starts_with("step 0 (remove "));
    let second = status_of(&statuses, &plan.plan_id, PlanState::Failed).await;
    let message = second.message.unwrap();
    assert!(message.starts_with("no replan after the failed step: \"T\" is no longer on the table"), "{message}");
    daemon.stop().await.unwrap();
}

/// A waiting plan whose target another plan grasped says where the target went: in a hand,
/// not gone; a new command for it, and an explain, name the hand too.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_waiting_plan_whose_target_another_plan_grasped_names_the_hand() {
    let (daemon, session, k, _plans, statuses) = watched(ScriptedBackend::new(Duration::ZERO), |_| {}).await;
    let left: PlanMsg = get(&session, &k.command(), "grasp T with the left hand").await.unwrap();
    let right: PlanMsg = get(&session, &k.command(), "grasp the green bottle with the right hand").await.unwrap();
    let last = left.steps.len() - 1;
    for step in 0..=last {
        put_json(&session, &k.feedback(), &feedback(&left.plan_id, step, StepEvent::Started)).await;
        put_json(&session, &k.feedback(), &feedback(&left.plan_id, step, StepEvent::Succeeded)).await;
    }
    // The left plan's removals moved objects near T: the right plan may have been replanned
    // on the way (each replacement superseding the one before) until T went into the hand.
    // Every status is kept, as those of different plans may come in any order.
    let mut seen = Vec::<PlanStatusMsg>::new();
    let superseded = loop {
        seen.push(next(&statuses).await);
        let mut waiting = right.plan_id.clone();
        let last = loop {
            let Some(s) = seen.iter().find(|s| s.plan_id == waiting && s.state == PlanState::Superseded) else { break None };
            match &s.superseded_by {
                Some(by) => waiting = by.clone(),
                None => break Some(s.clone()),
            }
        };
        if let Some(last) = last {
            break last;
        }
    };
    assert!(seen.iter().any(|s| s.plan_id == left.plan_id && s.state == PlanState::Done));
    let message = superseded.message.unwrap();
    assert!(message.contains("\"T\" is in the left hand, and no object on the table matches \"green bottle\"; the left hand holds T (green bottle)"), "{message}");
    let again = get::<PlanMsg>(&session, &k.command(), "grasp T").await.unwrap_err();
    assert_eq!(again.code, ErrorCode::UnknownTarget);
    assert!(again.message.contains("no object on the table matches \"T\"; the left hand holds T (green bottle); the table has: "), "{}", again.message);
    let explain = get::<ExplainReply>(&session, &k.explain(), r#"{"object": "T"}"#).await.unwrap_err();
    assert_eq!(explain.code, ErrorCode::UnknownObject);
    assert!(explain.message.starts_with("\"T\" is in the left hand, not on the table; the table has: "), "{}", explain.message);
    daemon.stop().await.unwrap();
}

/// A camera's noise (moves of a few millimetres) leaves a waiting plan alone; drift adds up
/// against the plan's own world until it counts. A replacement made for a world change keeps
/// its command's ready timeout.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn camera_noise_leaves_a_waiting_plan_and_drift_replans_it_on_the_commands_clock() {
    let backend = ScriptedBackend::new(Duration::ZERO);
    let (daemon, session, k, plans, statuses) = watched(backend.clone(), |c| c.replan.ready_timeout_s = 3).await;
    let asked = std::time::Instant::now();
    let first: PlanMsg = get(&session, &k.command(), "grasp T with the right hand").await.unwrap();
    let _: PlanMsg = next(&plans).await;
    let mut target = fixture_scene("paper-exp1").objects.iter().find(|o| o.id == "T").unwrap().clone();
    let x = target.position[0];
    for (i, dx) in [0.002, -0.003, 0.004, 0.001].into_iter().enumerate() {
        target.position[0] = x + dx;
        put_json(&session, &k.object("T").unwrap(), &target).await;
        world_until(&session, |w| w.revision == 2 + i as u64).await;
    }
    assert!(nothing_within(&plans, Duration::from_millis(300)).await, "noise replanned the plan");
    assert_eq!(backend.plans.load(Ordering::SeqCst), 1);
    // 4 mm, then 7 mm from where the plan saw it: the second counts.
    tokio::time::sleep(Duration::from_millis(1500)).await;
    target.position[0] = x + 0.007;
    put_json(&session, &k.object("T").unwrap(), &target).await;
    let replan: PlanMsg = next(&plans).await;
    assert_eq!(replan.world_revision, 6);
    status_of(&statuses, &first.plan_id, PlanState::Superseded).await;
    // Made about 2 s after the command, it fails 3 to 4 s after the command, not 3 s after itself.
    let failed = status_of(&statuses, &replan.plan_id, PlanState::Failed).await;
    let waited = asked.elapsed();
    assert!(failed.message.unwrap().starts_with("not taken up"));
    assert!(waited < Duration::from_millis(4600), "the replacement expired {waited:?} after the command");
    daemon.stop().await.unwrap();
}

/// An arm that an executing plan still needs takes no part in new commands, and an executor
/// that goes silent frees it.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_busy_arm_is_left_out_of_new_plans_until_its_executor_goes_silent() {
    let (daemon, session) = started(ScriptedBackend::new(Duration::ZERO), |c| c.replan.executor_silence_s = 1).await;
    let k = keys();
    let statuses = session.declare_subscriber(k.plan_status_wildcard()).await.unwrap();
    tokio::time::sleep(Duration::from_millis(200)).await;
    let running: PlanMsg = get(&session, &k.command(), "grasp T").await.unwrap();
    assert_eq!(running.steps[0].arm, ArmName::Right);
    put_json(&session, &k.feedback(), &feedback(&running.plan_id, 0, StepEvent::Started)).await;
    status_of(&statuses, &running.plan_id, PlanState::Executing).await;
    let other: PlanMsg = get(&session, &k.command(), "grasp the red can").await.unwrap();
    assert_eq!(other.arms, vec![ArmName::Left]);
    let busy = get::<PlanMsg>(&session, &k.command(), "grasp the red can with the right hand").await.unwrap_err();
    assert_eq!(busy.code, ErrorCode::HandOccupied);
    assert!(busy.message.contains(&format!("the right arm is executing plan {}", running.plan_id)), "{}", busy.message);
    let silent = status_of(&statuses, &running.plan_id, PlanState::Failed).await;
    assert!(silent.message.unwrap().starts_with("the executor went silent"));
    let freed: PlanMsg = get(&session, &k.command(), "grasp the red can with the right hand").await.unwrap();
    assert_eq!(freed.arms, vec![ArmName::Right]);
    daemon.stop().await.unwrap();
}

/// A cancel over Zenoh: a waiting plan is withdrawn, an executing one stops and frees its arm
/// for the next command; the replies and the published statuses say so; the plans' feedback
/// is refused afterwards; finished, unknown and wildcard cancels are refused.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn cancelled_plans_stop_and_free_their_arm() {
    let (daemon, session) = started(ScriptedBackend::new(Duration::ZERO), |_| {}).await;
    let k = keys();
    let statuses = session.declare_subscriber(k.plan_status_wildcard()).await.unwrap();
    let rejections = session.declare_subscriber(k.rejected()).await.unwrap();
    tokio::time::sleep(Duration::from_millis(200)).await;
    let command = "grasp the green bottle with the right hand";

    // Waiting: withdrawn, with the reason given.
    let waiting: PlanMsg = get(&session, &k.command(), command).await.unwrap();
    let _: PlanStatusMsg = next(&statuses).await; // planning
    let _: PlanStatusMsg = next(&statuses).await; // ready
    let cancel = k.plan_cancel(&waiting.plan_id).unwrap();
    let reply: PlanStatusMsg = get(&session, &cancel, r#"{"reason": "the operator changed their mind"}"#).await.unwrap();
    assert_eq!(reply.state, PlanState::Failed);
    assert_eq!(reply.message.as_deref(), Some("cancelled: the operator changed their mind; it had not started"));
    let published: PlanStatusMsg = next(&statuses).await;
    assert_eq!(published, reply);
    put_json(&session, &k.feedback(), &feedback(&waiting.plan_id, 0, StepEvent::Started)).await;
    let refused: RejectionMsg = next(&rejections).await;
    assert!(refused.error.message.contains("is failed, not ready or executing"), "{}", refused.error.message);
    assert_eq!((refused.plan_id.as_deref(), refused.executor.as_deref()), (Some(waiting.plan_id.as_str()), None));
    let again = get::<PlanStatusMsg>(&session, &cancel, "").await.unwrap_err();
    assert_eq!(again.code, ErrorCode::InvalidValue);
    assert!(again.message.contains("nothing to cancel"), "{}", again.message);

    // Executing: stopped after its first step, whose effect stays; the arm is free again.
    let running: PlanMsg = get(&session, &k.command(), command).await.unwrap();
    let _: PlanStatusMsg = next(&statuses).await; // planning
    let _: PlanStatusMsg = next(&statuses).await; // ready
    put_json(&session, &k.feedback(), &feedback(&running.plan_id, 0, StepEvent::Succeeded)).await;
    let executing: PlanStatusMsg = next(&statuses).await;
    assert_eq!(executing.state, PlanState::Executing);
    let moved = world_until(&session, |w| w.objects.iter().any(|o| o.id == "2" && o.position == [0.40, -0.60, 0.0])).await;
    // A put cancels too; an empty payload is a cancel without a reason.
    put_json(&session, &k.plan_cancel(&running.plan_id).unwrap(), &CancelMsg::default()).await;
    let stopped: PlanStatusMsg = next(&statuses).await;
    assert_eq!((stopped.plan_id.as_str(), stopped.state), (running.plan_id.as_str(), PlanState::Failed));
    assert_eq!(
        stopped.message.as_deref(),
        Some("cancelled on request, after 1 of its 3 steps; the world keeps the effects of the steps reported done")
    );
    assert_eq!(world(&session).await.objects, moved.objects, "a cancel changes nothing in the world");
    put_json(&session, &k.feedback(), &feedback(&running.plan_id, 1, StepEvent::Succeeded)).await;
    let refused: RejectionMsg = next(&rejections).await;
    assert_eq!(refused.key, k.feedback());
    let next_plan: PlanMsg = get(&session, &k.command(), command).await.unwrap();
    assert_eq!(next_plan.status, PlanOutcome::Ok, "the right arm is free again: {:?}", next_plan.reason);

    // Unknown plans, wildcards and bad payloads.
    let unknown = get::<PlanStatusMsg>(&session, &k.plan_cancel("no-such-plan").unwrap(), "").await.unwrap_err();
    assert!(unknown.message.contains("there is no plan \"no-such-plan\" to cancel"), "{}", unknown.message);
    let wildcard = get::<PlanStatusMsg>(&session, &k.plan_cancel_wildcard(), "").await.unwrap_err();
    assert!(wildcard.message.contains("a cancel names one plan"), "{}", wildcard.message);
    let cancel_next = k.plan_cancel(&next_plan.plan_id).unwrap();
    let bad = get::<PlanStatusMsg>(&session, &cancel_next, r#"{"reason": "x", "why": 1}"#).await.unwrap_err();
    assert_eq!(bad.code, ErrorCode::MalformedPayload, "{}", bad.message);
    let still: PlanStatusMsg = get(&session, &cancel_next, "").await.unwrap();
    assert_eq!(still.message.as_deref(), Some("cancelled on request; it had not started"), "a refused cancel left the plan waiting");
    daemon.stop().await.unwrap();
}

/// A camera frame captured before a step but delivered after the executor reported it (both
/// stamped on one clock) does not undo the step: the removed object keeps its placement and
/// the grasped target stays in the hand, while the frame's other news is taken.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_late_frame_does_not_undo_executed_steps() {
    let (daemon, session) = started(ScriptedBackend::new(Duration::ZERO), |_| {}).await;
    let k = keys();
    tokio::time::sleep(Duration::from_millis(200)).await;
    let frame = |stamp: f64| SceneMsg { stamp: Some(stamp), ..fixture_scene("paper-exp1") };
    put_json(&session, &k.scene(), &frame(100.0)).await;
    let before = world_until(&session, |w| w.revision == 2).await;
    let plan: PlanMsg = get(&session, &k.command(), "grasp the green bottle with the right hand").await.unwrap();
    let stamped = |step: usize, stamp: f64| FeedbackMsg { stamp: Some(stamp), ..feedback(&plan.plan_id, step, StepEvent::Succeeded) };
    put_json(&session, &k.feedback(), &stamped(0, 101.0)).await;
    put_json(&session, &k.feedback(), &stamped(1, 102.0)).await;
    put_json(&session, &k.feedback(), &stamped(2, 103.0)).await;
    let done = world_until(&session, |w| w.held.len() == 1).await;
    // The frame of 100.5 s shows every object where it stood before the steps, and "0" gone
    // (someone took it away).
    let mut late = frame(100.5);
    late.objects.retain(|o| o.id != "0");
    put_json(&session, &k.scene(), &late).await;
    let after = world_until(&session, |w| w.revision > done.revision).await;
    let at = |w: &WorldMsg, id: &str| w.objects.iter().find(|o| o.id == id).map(|o| o.position);
    for id in ["1", "2"] {
        assert_eq!(at(&after, id), at(&done, id), "the removal of {id} stays");
        assert_ne!(at(&after, id), at(&before, id));
    }
    assert_eq!(after.held.len(), 1, "the bottle grasped at 103 s stays in the hand");
    // A frame of 102.5 s, after the removals and before the grasp: perception's word on the
    // removed objects (it measures "1" a little off), the bottle stays in the hand.
    let mut between = frame(102.5);
    for o in &mut between.objects {
        if let Some(p) = at(&done, &o.id) {
            o.position = [p[0] + 0.003, p[1], p[2]];
        }
    }
    between.objects.retain(|o| o.id != "0");
    put_json(&session, &k.scene(), &between).await;
    let after = world_until(&session, |w| w.revision > after.revision).await;
    assert_eq!(at(&after, "1").unwrap()[0], at(&done, "1").unwrap()[0] + 0.003);
    assert_eq!(after.held.len(), 1);
    assert_eq!(after.held[0].object.id, "T");
    assert!(at(&after, "T").is_none());
    assert!(at(&after, "0").is_none(), "the frame's other news is taken");
    // A frame captured after the steps is perception's word: the bottle is back on the table.
    put_json(&session, &k.scene(), &frame(104.0)).await;
    let later = world_until(&session, |w| w.revision > after.revision).await;
    assert!(later.held.is_empty());
    assert_eq!(at(&later, "2"), at(&before, "2"));
    // A stamp beyond f64 is refused as broken JSON.
    let rejections = session.declare_subscriber(k.rejected()).await.unwrap();
    tokio::time::sleep(Duration::from_millis(100)).await;
    let again: PlanMsg = get(&session, &k.command(), "grasp the green bottle with the right hand").await.unwrap();
    let bad = format!(r#"{{"plan_id": "{}", "step": 0, "event": "succeeded", "stamp": 1e400}}"#, again.plan_id);
    session.put(k.feedback(), bad).await.unwrap();
    let refused: RejectionMsg = next(&rejections).await;
    assert_eq!(refused.error.code, ErrorCode::MalformedPayload, "{}", refused.error.message);
    daemon.stop().await.unwrap();
}

/// A plan can be cancelled while it is being made (its `planning` status is out): its search
/// stops, it is never published, and the command's get is answered with `cancelled`. A
/// cancel of a plan whose failed step is being replanned stops and withdraws that replan.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn cancels_reach_plans_being_made_and_replans_of_failed_steps() {
    let backend = ScriptedBackend::new(Duration::from_millis(600));
    let (daemon, session, k, plans, statuses) = watched(backend.clone(), |_| {}).await;
    let command = "grasp the green bottle with the right hand";

    let asking = {
        let session = session.clone();
        let key = k.command();
        tokio::spawn(async move { get::<PlanMsg>(&session, &key, command).await })
    };
    let planning: PlanStatusMsg = next(&statuses).await;
    assert_eq!(planning.state, PlanState::Planning);
    let cancel = k.plan_cancel(&planning.plan_id).unwrap();
    let reply: PlanStatusMsg = get(&session, &cancel, r#"{"reason": "wrong bottle"}"#).await.unwrap();
    assert_eq!(reply.message.as_deref(), Some("cancelled: wrong bottle, while it was being made: it will not be published"));
    let answer = asking.await.unwrap().unwrap_err();
    assert_eq!(answer.code, ErrorCode::Cancelled, "{}", answer.message);
    assert!(answer.message.contains("wrong bottle"), "{}", answer.message);
    assert_eq!(backend.plans.load(Ordering::SeqCst), 0, "the cancel stopped the search before it finished");
    let published: PlanStatusMsg = next(&statuses).await;
    assert_eq!(published, reply);
    assert!(nothing_within(&plans, Duration::from_millis(300)).await, "a plan cancelled while made is never published");
    assert!(nothing_within(&statuses, Duration::from_millis(100)).await, "nor does it become ready");
    // Asked again, the daemon tells what became of the plan.
    let again = get::<PlanStatusMsg>(&session, &cancel, "").await.unwrap_err();
    assert!(
        again.message.contains(&format!("plan {:?} was never published; its last status was failed: \"cancelled: wrong bottle, while it was being made", planning.plan_id)),
        "{}",
        again.message
    );

    // A failed step is replanned; cancelling the failed plan withdraws the replan.
    let first: PlanMsg = get(&session, &k.command(), command).await.unwrap();
    let _: PlanMsg = next(&plans).await;
    let _: PlanStatusMsg = next(&statuses).await; // planning
    let _: PlanStatusMsg = next(&statuses).await; // ready
    put_json(&session, &k.feedback(), &feedback(&first.plan_id, 0, StepEvent::Failed)).await;
    let failed: PlanStatusMsg = next(&statuses).await;
    assert_eq!((failed.plan_id.as_str(), failed.state), (first.plan_id.as_str(), PlanState::Failed));
    let replanning: PlanStatusMsg = next(&statuses).await;
    assert_eq!(replanning.state, PlanState::Planning);
    let reply: PlanStatusMsg = get(&session, &k.plan_cancel(&first.plan_id).unwrap(), "").await.unwrap();
    assert!(reply.message.as_deref().unwrap().contains("the replan being made for it is withdrawn"), "{reply:?}");
    let _: PlanStatusMsg = next(&statuses).await; // the cancel's own status
    let withdrawn: PlanStatusMsg = next(&statuses).await;
    assert_eq!((withdrawn.plan_id.as_str(), withdrawn.state), (replanning.plan_id.as_str(), PlanState::Superseded));
    assert_eq!(withdrawn.superseded_by.as_deref(), Some(first.plan_id.as_str()));
    assert!(withdrawn.message.as_deref().unwrap().contains("was cancelled"), "{withdrawn:?}");
    assert!(nothing_within(&plans, Duration::from_millis(300)).await, "the withdrawn replan is never published");
    assert_eq!(backend.plans.load(Ordering::SeqCst), 1, "the cancel stopped the replan's search before it finished");
    let again = get::<PlanStatusMsg>(&session, &k.plan_cancel(&replanning.plan_id).unwrap(), "").await.unwrap_err();
    assert!(again.message.contains("was never published; its last status was superseded: \"withdrawn: plan"), "{}", again.message);
    daemon.stop().await.unwrap();
}

/// A waiting plan's replacement for a world change is withdrawn when an executor starts the
/// waiting plan while it is being made, and its search stops at once: a replacement that
/// will not be published holds no planning thread to its end.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_replacement_stops_when_its_waiting_plan_starts() {
    let backend = ScriptedBackend::new(Duration::from_millis(600));
    let (daemon, session, k, plans, statuses) = watched(backend.clone(), |_| {}).await;
    let first: PlanMsg = get(&session, &k.command(), "grasp T with the right hand").await.unwrap();
    let _: PlanMsg = next(&plans).await;
    let _: PlanStatusMsg = next(&statuses).await; // planning
    let _: PlanStatusMsg = next(&statuses).await; // ready
    assert_eq!(backend.plans.load(Ordering::SeqCst), 1);

    // Next to the target: a replacement is searched for.
    let mut near = fixture_scene("paper-exp1").objects[0].clone();
    near.id = "near".into();
    near.position = [0.70, -0.15, 0.0];
    put_json(&session, &k.object("near").unwrap(), &near).await;
    let replacing: PlanStatusMsg = next(&statuses).await;
    assert_eq!(replacing.state, PlanState::Planning);
    assert_ne!(replacing.plan_id, first.plan_id);

    // The executor starts the waiting plan meanwhile: it stays, and the replacement goes.
    put_json(&session, &k.feedback(), &feedback(&first.plan_id, 0, StepEvent::Started)).await;
    let mut seen = Vec::new();
    for _ in 0..2 {
        let s: PlanStatusMsg = next(&statuses).await;
        seen.push((s.plan_id.clone(), s.state, s.superseded_by.clone(), s.message.clone()));
    }
    assert!(seen.contains(&(first.plan_id.clone(), PlanState::Executing, None, None)), "{seen:?}");
    let withdrawn = seen.iter().find(|s| s.0 == replacing.plan_id).expect("the replacement's status");
    assert_eq!((withdrawn.1, withdrawn.2.as_deref()), (PlanState::Superseded, Some(first.plan_id.as_str())), "{seen:?}");
    assert!(withdrawn.3.as_deref().unwrap().contains("started executing"), "{seen:?}");
    assert!(nothing_within(&plans, Duration::from_millis(300)).await, "the withdrawn replacement is never published");
    assert_eq!(backend.plans.load(Ordering::SeqCst), 1, "the replacement's search stopped before it finished");
    // Asked about, the daemon tells what became of it.
    let again = get::<PlanStatusMsg>(&session, &k.plan_cancel(&replacing.plan_id).unwrap(), "").await.unwrap_err();
    assert!(again.message.contains("was never published; its last status was superseded: \"withdrawn: plan"), "{}", again.message);
    // The waiting plan runs on.
    put_json(&session, &k.feedback(), &feedback(&first.plan_id, 0, StepEvent::Succeeded)).await;
    world_until(&session, |w| w.objects.iter().any(|o| o.id == first.steps[0].object && o.position[..2] == first.steps[0].place.unwrap()[..2])).await;
    daemon.stop().await.unwrap();
}

/// A waiting plan whose world-change replan fails after the plan left `ready` (here: an
/// executor started it while the replan waited for the planner) keeps its state: it is not
/// superseded mid-execution, and its feedback is still taken.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_failed_replan_leaves_a_plan_that_started_meanwhile_alone() {
    let backend = ScriptedBackend::new(Duration::from_millis(400));
    let (daemon, session, k, plans, statuses) = watched(backend.clone(), |c| c.limits.planning_concurrency = 1).await;
    let command = "grasp the green bottle with the right hand";
    let first: PlanMsg = get(&session, &k.command(), command).await.unwrap();
    let _: PlanMsg = next(&plans).await;
    let _: PlanStatusMsg = next(&statuses).await; // planning
    let _: PlanStatusMsg = next(&statuses).await; // ready

    // Another command holds the one planning permit...
    let busy = {
        let session = session.clone();
        let key = k.command();
        tokio::spawn(async move { get::<PlanMsg>(&session, &key, command).await })
    };
    let other: PlanStatusMsg = next(&statuses).await;
    assert_eq!(other.state, PlanState::Planning);
    // ... while the target turns red, so the replan of the first plan can only fail, and
    // waits for the permit; and an executor starts the first plan meanwhile.
    let mut target = fixture_scene("paper-exp1").objects.iter().find(|o| o.id == "T").unwrap().clone();
    target.attributes.insert("color".into(), "red".into());
    put_json(&session, &k.object("T").unwrap(), &target).await;
    world_until(&session, |w| w.revision == 2).await;
    put_json(&session, &k.feedback(), &feedback(&first.plan_id, 0, StepEvent::Started)).await;
    let executing = status_of(&statuses, &first.plan_id, PlanState::Executing).await;
    assert_eq!(executing.message, None);
    busy.await.unwrap().unwrap();

    // The replan found nothing and changed nothing: no superseded status, feedback taken.
    let deadline = tokio::time::Instant::now() + Duration::from_millis(1200);
    while let Ok(Ok(sample)) = tokio::time::timeout_at(deadline, statuses.recv_async()).await {
        let s: PlanStatusMsg = serde_json::from_slice(&sample.payload().to_bytes()).unwrap();
        assert!(s.plan_id != first.plan_id, "the started plan's status changed: {s:?}");
    }
    put_json(&session, &k.feedback(), &feedback(&first.plan_id, 0, StepEvent::Succeeded)).await;
    world_until(&session, |w| w.objects.iter().any(|o| o.id == first.steps[0].object && o.position[..2] == first.steps[0].place.unwrap()[..2])).await;
    daemon.stop().await.unwrap();
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn measured_joints_place_the_hold_and_wrong_ones_are_refused_whole() {
    let (daemon, session, k, _plans, statuses) = watched(ScriptedBackend::new(Duration::ZERO), |_| {}).await;
    let rejections = session.declare_subscriber(k.rejected()).await.unwrap();
    tokio::time::sleep(Duration::from_millis(200)).await;
    let plan: PlanMsg = get(&session, &k.command(), "grasp the green bottle with the right hand").await.unwrap();
    let id = plan.plan_id.clone();
    let _: PlanStatusMsg = next(&statuses).await; // planning
    let _: PlanStatusMsg = next(&statuses).await; // ready
    let joints = |pairs: &[(&str, f64)]| Some(pairs.iter().map(|&(n, v)| (n.to_owned(), v)).collect::<BTreeMap<_, _>>());
    // Joints with a started step, and joints the robot lacks, are refused; the step waits.
    let early = FeedbackMsg { joints: joints(&[("right_arm_joint1", 0.1)]), ..feedback(&id, 0, StepEvent::Started) };
    put_json(&session, &k.feedback(), &early).await;
    let refused: RejectionMsg = next(&rejections).await;
    assert!(refused.error.message.contains("joints come with a succeeded step only"), "{}", refused.error.message);
    for step in 0..2 {
        put_json(&session, &k.feedback(), &feedback(&id, step, StepEvent::Succeeded)).await;
    }
    let wrong = FeedbackMsg { joints: joints(&[("bad_joint", 0.1)]), ..feedback(&id, 2, StepEvent::Succeeded) };
    put_json(&session, &k.feedback(), &wrong).await;
    let refused: RejectionMsg = next(&rejections).await;
    assert_eq!(refused.plan_id.as_deref(), Some(id.as_str()));
    assert!(refused.error.message.contains(&format!("feedback for plan {id:?} step 2: joint \"bad_joint\"")), "{}", refused.error.message);
    assert!(world(&session).await.held.is_empty(), "the refused step is not applied");
    // The grasp reported again with joints the robot has: the hold is where they put the hand.
    let measured = FeedbackMsg { joints: joints(&[("right_arm_joint1", 0.1)]), ..feedback(&id, 2, StepEvent::Succeeded) };
    put_json(&session, &k.feedback(), &measured).await;
    let w = world_until(&session, |w| !w.held.is_empty()).await;
    let hold = w.held[0].hold.clone().expect("a hold from the measured joints");
    assert_eq!(hold.joints, joints(&[("right_arm_joint1", 0.1)]).unwrap());
    let bottle = fixture_scene("paper-exp1").objects.into_iter().find(|o| o.id == "T").unwrap();
    assert_eq!(hold.position, [bottle.position[0], bottle.position[1], bottle.position[2] + 0.1]);
    daemon.stop().await.unwrap();
}
