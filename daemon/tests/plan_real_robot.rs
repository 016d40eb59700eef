//! Full checks with the URDF robot (Justin): every fixture's answer passes the independent
//! validator, and where the robot cannot do what the heuristic plan does, the test pins down
//! why (which sectors fail IK, which contacts block the others).

mod support;
mod plan_validator;

use std::collections::BTreeSet;
use std::sync::atomic::{AtomicUsize, Ordering as AtomicOrdering};

use clearway::convert::{plan_to_msg, world_from_scene};
use clearway::defaults::JUSTIN_URDF;
use clearway::planner::arm::Arm;
use clearway::planner::collision::CollisionParams;
use clearway::planner::feasibility::{Evaluator, State, Whereabouts};
use clearway::planner::kinematics::IkParams;
use clearway::planner::params::PlannerParams;
use clearway::planner::plan::{Checks, InfeasibleCode, PlanRequest};
use clearway::planner::plan::PlanError;
use clearway::planner::planning::{plan, plan_watching, plan_with_threads};
use clearway::planner::robot_oracle::{Contact, ContactIndices, Obstacle, ObstacleScene, PreparedConfig, PreparedScene, RobotOracle};
use clearway::planner::stop_flag::StopFlag;
use clearway::planner::world::Object;
use nalgebra::Isometry3;
use clearway::planner::robot_spec::RobotSpec;
use clearway::planner::urdf_robot::UrdfRobot;
use clearway::planner::world::{Table, World};
use clearway_proto::SceneMsg;
use plan_validator::Validator;
use support::{arms_of, fixture_world as fixture, justin, random_spec, request_of, sweep_knobs};

fn request(f: &serde_json::Value) -> PlanRequest {
    request_of(f, Checks::Full)
}

/// One open sector's answer in [`why_not`]: arm, sector, and the contacts that block it.
type WhyNot = (Arm, usize, Option<BTreeSet<(String, Obstacle)>>);

/// Why object `id` is not accessible for `arms` once the objects `gone` are off the table:
/// per open sector, `None` when IK fails, else the contacts (other than the hand touching
/// `id`) of its first colliding configuration (pre-grasp, grasp or lift), as (link, obstacle).
fn why_not(world: &World, robot: &UrdfRobot, id: &str, gone: &[&str], arms: &[Arm]) -> Vec<WhyNot> {
    let params = PlannerParams::default();
    let mut ev = Evaluator::new(world, &params, robot, Checks::Full);
    let k = world.index_of(id).unwrap();
    let mut state = State::perceived(world.objects().len());
    for g in gone {
        state.set(world.index_of(g).unwrap(), Whereabouts::Absent);
    }
    let objects = world.objects().iter().filter(|o| !gone.contains(&o.id.as_str())).cloned().collect();
    let scene = ObstacleScene::new(Some(*world.table()), objects);
    let mut out = Vec::new();
    for &arm in arms {
        let access = ev.arm_access(&state, k, arm, true);
        assert!(access.chosen.is_none(), "{id} is accessible by the {arm} arm");
        for i in (0..access.p.len()).filter(|&i| access.p[i] < params.threshold) {
            let contacts = ev.grasp_configs(k, arm, i).map(|g| {
                [&g.pregrasp, &g.grasp, &g.lift]
                    .iter()
                    .map(|q| robot.collisions(q, &scene, params.collision_margin))
                    .map(|c| c.into_iter().filter(|c| !c.is_allowed_hand_touch(arm, id)).map(|c| (c.link, c.obstacle)).collect::<BTreeSet<_>>())
                    .find(|c| !c.is_empty())
                    .unwrap_or_default()
            });
            out.push((arm, i, contacts));
        }
    }
    out
}

#[test]
fn fixtures_with_justin_are_valid() {
    let robot = justin();
    let params = PlannerParams::default();
    for name in ["paper-exp1", "clutter-20", "free", "walled"] {
        let (world, f) = fixture(name);
        let req = request(&f);
        let plan = plan(&world, &robot, &params, &req).unwrap();
        let msg = plan_to_msg(&plan, "", 0);
        let v = Validator { world: &world, robot: &robot, params: &params, arms: req.arms.clone(), heuristic: false };
        v.validate(&msg).unwrap_or_else(|e| panic!("{name}: {e}"));
        let expected = if name == "walled" { clearway_proto::PlanOutcome::Infeasible } else { clearway_proto::PlanOutcome::Ok };
        assert_eq!(msg.status, expected, "{name}");
        println!("{name}: {:?} {:?}", msg.status, msg.steps.iter().map(|s| (&s.object, s.arm, s.sector)).collect::<Vec<_>>());
    }
}

#[test]
fn free_is_grasped_at_once_by_justin() {
    let robot = justin();
    let (world, f) = fixture("free");
    let plan = plan(&world, &robot, &PlannerParams::default(), &request(&f)).unwrap();
    assert!(plan.infeasible.is_none());
    assert_eq!(plan.steps.len(), 1);
    assert_eq!(plan.steps[0].object, "bottle_1");
}

/// paper-exp1 (right arm): as in the heuristic plan, Justin removes 1, then 2, then grasps
/// T, all with the right arm.
#[test]
fn paper_exp1_with_justin_removes_1_then_2() {
    let robot = justin();
    let (world, f) = fixture("paper-exp1");
    let req = request(&f);
    assert_eq!(req.arms, vec![Arm::Right]);
    let plan = plan(&world, &robot, &PlannerParams::default(), &req).unwrap();
    assert!(plan.infeasible.is_none(), "{:?}", plan.infeasible);
    let steps: Vec<_> = plan.steps.iter().map(|s| (s.object.as_str(), s.arm)).collect();
    assert_eq!(steps, vec![("1", Arm::Right), ("2", Arm::Right), ("T", Arm::Right)]);
}

/// clutter-20 (both arms): the heuristic removes jar_7, cup_16 and jar_8. Justin removes
/// those three too, in that order, but first can_14 and jar_0 (they stand on the right arm's
/// side of jar_7 and cup_16); then it grasps the bottle, every step with the right arm.
#[test]
fn clutter_20_with_justin_needs_removals() {
    let robot = justin();
    let params = PlannerParams::default();
    let (world, f) = fixture("clutter-20");
    let req = request(&f);
    let plan = plan(&world, &robot, &params, &req).unwrap();
    assert!(plan.infeasible.is_none(), "{:?}", plan.infeasible);
    assert!(!plan.tree.nodes[0].leaf, "the target is blocked at the root");
    let steps: Vec<_> = plan.steps.iter().map(|s| (s.object.as_str(), s.arm)).collect();
    assert_eq!(
        steps,
        vec![
            ("can_14", Arm::Right),
            ("jar_0", Arm::Right),
            ("jar_7", Arm::Right),
            ("cup_16", Arm::Right),
            ("jar_8", Arm::Right),
            ("bottle_1", Arm::Right)
        ]
    );
    let msg = plan_to_msg(&plan, "", 0);
    Validator { world: &world, robot: &robot, params: &params, arms: req.arms.clone(), heuristic: false }
        .validate(&msg)
        .unwrap();
    // Without the preferred posture's raised elbow the forearm is the problem: with jar_7
    // gone, cup_16's open sectors are all blocked when IK starts from the hanging arm.
    let mut hanging = RobotSpec::default();
    for (side, arm) in [("right", &mut hanging.right), ("left", &mut hanging.left)] {
        for (i, v) in [-0.25, -1.9, 0.0, 1.75, 0.0, 0.0, 0.5].into_iter().enumerate() {
            arm.preferred.insert(format!("{side}_arm_joint{}", i + 1), v);
        }
    }
    let hanging = UrdfRobot::new(JUSTIN_URDF, &hanging, IkParams::default(), &CollisionParams::default()).unwrap();
    let why = why_not(&world, &hanging, "cup_16", &["jar_7"], &req.arms);
    println!("cup_16 with the elbow hanging: {why:?}");
    assert!(!why.is_empty() && why.iter().all(|(_, _, c)| c.as_ref().is_none_or(|c| !c.is_empty())), "{why:?}");
    let forearm_in_table = why
        .iter()
        .filter(|(_, _, c)| c.as_ref().is_some_and(|c| c.contains(&("right_arm_link5".to_string(), Obstacle::Table))))
        .count();
    assert!(2 * forearm_in_table >= why.len(), "{forearm_in_table} of {}: {why:?}", why.len());
}

/// Random scenes pass the validator with Justin: first the generated bottle as the target,
/// then any movable object of denser, sparser and more fixed scenes, with either arm or both.
#[test]
fn random_scenes_with_justin_give_valid_answers() {
    use clearway::planner::random_scene::{random_scene, SceneSpec, TARGET_ID};
    use rand::{Rng, SeedableRng};
    let robot = justin();
    let params = PlannerParams::default();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(2006);
    let mut ok = 0;
    for scene in 0..40 {
        let spec = SceneSpec { others: rng.gen_range(2..30), spread: rng.gen_range(0.15..0.35), ..SceneSpec::default() };
        let world = random_scene(&mut rng, &spec);
        let arms = if scene % 3 == 0 { vec![Arm::Right] } else { vec![Arm::Right, Arm::Left] };
        let req = PlanRequest { target: TARGET_ID.into(), arms: arms.clone(), checks: Checks::Full };
        let msg = plan_to_msg(&plan(&world, &robot, &params, &req).unwrap(), "", 0);
        Validator { world: &world, robot: &robot, params: &params, arms, heuristic: false }
            .validate(&msg)
            .unwrap_or_else(|e| panic!("scene {scene}: {e}"));
        ok += (msg.status == clearway_proto::PlanOutcome::Ok) as usize;
    }
    assert!(ok > 0, "no scene was plannable with Justin");
    println!("Justin: {ok} of 40 random scenes planned");
    let (planned, infeasible) = answers_for_any_target(2006, 300);
    println!("Justin, any target: {planned} planned, {infeasible:?} infeasible");
    // Plans and infeasible answers of both kinds, many times: 171 plans, 93 unreachable
    // targets, 23 unmovable blockers and 13 spent budgets when this was written.
    assert!(planned > 50, "{planned} planned");
    for code in [InfeasibleCode::UnreachableTarget, InfeasibleCode::UnmovableBlocker] {
        assert!(infeasible.get(&format!("{code:?}")).is_some_and(|&n| n >= 10), "{infeasible:?}");
    }
}

/// Answers for any movable object of `scenes` random scenes (seed `seed`) of any density and
/// share of fixed objects, half of them on a table of other extents and thickness, with
/// either arm or both, full checks but in one of five: the plans, and the infeasible answers
/// by code. Each passes the validator, which panics on a wrong one.
fn answers_for_any_target(seed: u64, scenes: usize) -> (usize, std::collections::BTreeMap<String, usize>) {
    use clearway::planner::random_scene::random_scene;
    use rand::{Rng, SeedableRng};
    let robot = justin();
    let params = PlannerParams::default();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let (mut planned, mut infeasible) = (0, std::collections::BTreeMap::new());
    for scene in 0..scenes {
        let spec = random_spec(&mut rng, 35, 0.3);
        let mut world = random_scene(&mut rng, &spec);
        if rng.gen_bool(0.5) {
            let table = Table {
                x: [rng.gen_range(0.2..0.45), rng.gen_range(0.75..1.3)],
                y: [rng.gen_range(-1.0..-0.35), rng.gen_range(0.35..1.0)],
                thickness: rng.gen_range(0.01..0.1),
            };
            let on_it = world.objects().iter().filter(|o| table.contains_circle(o.position[0], o.position[1], o.footprint_radius()));
            world = World::new(table, on_it.cloned().collect()).unwrap();
        }
        let movable: Vec<&str> = world.objects().iter().filter(|o| o.movable).map(|o| o.id.as_str()).collect();
        if movable.is_empty() {
            continue;
        }
        let target = movable[rng.gen_range(0..movable.len())];
        let arms = [vec![Arm::Right], vec![Arm::Left], Arm::BOTH.to_vec()][rng.gen_range(0..3)].clone();
        let checks = if rng.gen_bool(0.2) { Checks::Heuristic } else { Checks::Full };
        let req = PlanRequest { target: target.into(), arms: arms.clone(), checks };
        let msg = plan_to_msg(&plan(&world, &robot, &params, &req).unwrap(), "", 0);
        Validator { world: &world, robot: &robot, params: &params, arms, heuristic: checks == Checks::Heuristic }
            .validate(&msg)
            .unwrap_or_else(|e| panic!("seed {seed}, scene {scene}, target {target} ({checks:?}): {e}"));
        match &msg.reason {
            None => planned += 1,
            Some(reason) => *infeasible.entry(format!("{:?}", reason.code)).or_insert(0) += 1,
        }
    }
    (planned, infeasible)
}

/// [`answers_for_any_target`] at length, by hand: `SWEEP_SEED` (default 1) and
/// `SWEEP_SCENES` (default 8000), e.g.
/// `SWEEP_SEED=2 cargo test --release -p clearway-daemon --test plan_real_robot sweep -- --ignored --nocapture`.
#[test]
#[ignore = "a long sweep, run by hand"]
fn sweep_random_scenes_for_any_target() {
    let (seed, scenes) = sweep_knobs(8000);
    let (planned, infeasible) = answers_for_any_target(seed, scenes);
    println!("seed {seed}, {scenes} scenes: {planned} planned, infeasible {infeasible:?}, all valid");
}

/// walled: the target stands inside a ring of unmovable posts; Justin cannot reach it, and
/// the answer names the posts.
#[test]
fn walled_with_justin_is_blocked_by_the_posts() {
    let robot = justin();
    let (world, f) = fixture("walled");
    let plan = plan(&world, &robot, &PlannerParams::default(), &request(&f)).unwrap();
    let reason = plan.infeasible.as_ref().expect("the posts block the bottle");
    assert_eq!(reason.code, InfeasibleCode::UnmovableBlocker);
    assert_eq!(reason.blockers.len(), 10, "{:?}", reason.blockers);
    assert!(reason.blockers.iter().all(|b| b.starts_with("post_")));
}

/// When no single post reaches the placement influence limit (here raised past every term),
/// the posts still close every sector together: the answer names the fewest of them
/// without which a sector would open, and it does open without them.
#[test]
fn posts_that_close_the_histogram_only_together_are_named() {
    use clearway::planner::accessibility::{histogram, Footprint};
    let robot = justin();
    let (world, f) = fixture("walled");
    let params = PlannerParams { placement_influence_fraction: 10.0, ..PlannerParams::default() };
    let arms = arms_of(&f);
    let answer = plan(&world, &robot, &params, &request(&f)).unwrap();
    let reason = answer.infeasible.as_ref().expect("the posts block the bottle");
    assert_eq!(reason.code, InfeasibleCode::UnmovableBlocker);
    assert!(reason.message.contains("still close every sector of its histogram"), "{}", reason.message);
    let posts = world.objects().iter().filter(|o| o.id.starts_with("post_")).count();
    assert!(!reason.blockers.is_empty() && reason.blockers.len() < posts, "{:?}", reason.blockers);
    assert!(reason.blockers.iter().all(|b| b.starts_with("post_")), "{:?}", reason.blockers);
    let target = world.index_of(f["request"]["target"].as_str().unwrap()).unwrap();
    let footprint = |o: &Object| Footprint { centre: o.centre(), radius: o.footprint_radius() };
    let opens_without = |gone: &[String]| {
        let others: Vec<Footprint> = world
            .objects()
            .iter()
            .enumerate()
            .filter(|&(j, o)| j != target && !o.movable && !gone.contains(&o.id))
            .map(|(_, o)| footprint(o))
            .collect();
        arms.iter().any(|&arm| {
            histogram(&params, arm, &footprint(&world.objects()[target]), &others).unwrap().iter().any(|&p| p < params.threshold)
        })
    };
    assert!(!opens_without(&[]));
    assert!(opens_without(&reason.blockers), "{:?}", reason.blockers);
    println!("walled, no post reaching the limit: {:?}", reason.blockers);
    // The fewest: no smaller set of posts gone opens a sector.
    let ids: Vec<String> = world.objects().iter().filter(|o| o.id.starts_with("post_")).map(|o| o.id.clone()).collect();
    let smaller = reason.blockers.len() - 1;
    for mask in 0u32..1 << ids.len() {
        if mask.count_ones() as usize == smaller {
            let gone: Vec<String> = (0..ids.len()).filter(|&i| mask >> i & 1 == 1).map(|i| ids[i].clone()).collect();
            assert!(!opens_without(&gone), "{gone:?} gone opens a sector, fewer than {:?}", reason.blockers);
        }
    }
}

/// The search spreads a layer's candidates over threads; the plan must not depend on how
/// many: every fixture in both modes, and clutter-20 with a third of its objects as the
/// target (deep trees, several removals), on 1, 2 and 3 threads.
#[test]
fn plans_do_not_depend_on_the_thread_count() {
    let robot = justin();
    let params = PlannerParams::default();
    let mut cases = Vec::new();
    for name in ["free", "paper-exp1", "walled", "clutter-20"] {
        let (world, f) = fixture(name);
        for checks in [Checks::Full, Checks::Heuristic] {
            cases.push((world.clone(), PlanRequest { checks, ..request(&f) }));
        }
    }
    let (clutter, f) = fixture("clutter-20");
    for o in clutter.objects().iter().step_by(3) {
        cases.push((clutter.clone(), PlanRequest { target: o.id.clone(), ..request(&f) }));
    }
    let mut removals = 0;
    for (world, req) in &cases {
        let one = plan(world, &robot, &params, req).unwrap();
        removals += one.steps.len().saturating_sub(1);
        for threads in [2, 3] {
            let many = plan_with_threads(world, &robot, &params, req, threads).unwrap();
            assert_eq!(plan_to_msg(&many, "", 0), plan_to_msg(&one, "", 0), "{} ({:?}) on {threads} threads", req.target, req.checks);
            assert_eq!(many.tree, one.tree);
        }
    }
    // The cases do exercise the threads: many of them need removals.
    assert!(removals >= 20, "only {removals} removals in {} plans", cases.len());
    // A search stopped by max_nodes in the middle of a layer stops at the same node, on any
    // number of threads; and its nodes are the first ones the search without the stop makes
    // (a layer that may reach the budget is evaluated by its walk, the others in rounds).
    for checks in [Checks::Full, Checks::Heuristic] {
        let req = PlanRequest { checks, ..request(&f) };
        let unbounded = plan(&clutter, &robot, &params, &req).unwrap();
        for max_nodes in [4, 12, 30] {
            let small = PlannerParams { max_nodes, ..PlannerParams::default() };
            let one = plan(&clutter, &robot, &small, &req).unwrap();
            assert!(one.tree.budget_spent, "max_nodes {max_nodes} ({checks:?}) did not stop the search");
            assert_eq!(one.tree.nodes.len(), max_nodes);
            assert_eq!(one.tree.nodes[..], unbounded.tree.nodes[..max_nodes], "max_nodes {max_nodes} ({checks:?})");
            assert_eq!(plan_with_threads(&clutter, &robot, &small, &req, 2).unwrap(), one, "max_nodes {max_nodes} ({checks:?})");
        }
    }
}

/// An object that reaches into the robot's body, and a table under it, collide with every
/// configuration: the reason says so and names them, rather than only that IK and collision
/// checks failed.
#[test]
fn a_world_that_reaches_into_the_robot_is_named_in_the_reason() {
    let scene: SceneMsg = serde_json::from_value(serde_json::json!({"objects": [
        {"id": "T", "label": "bottle", "position": [0.62, -0.20, 0.0], "shape": {"type": "cylinder", "radius": 0.035, "height": 0.25}},
        {"id": "crate", "label": "crate", "position": [0.05, 0.0, 0.0], "shape": {"type": "box", "size": [0.3, 0.3, 0.6], "yaw": 0.0}}
    ], "table": {"x": [-0.5, 1.1], "y": [-0.8, 0.8], "thickness": 0.05}}))
    .unwrap();
    let world = world_from_scene(&scene, &Table::default()).unwrap();
    let robot = justin();
    let answer = plan(&world, &robot, &PlannerParams::default(), &PlanRequest { target: "T".into(), arms: Arm::BOTH.to_vec(), checks: Checks::Full }).unwrap();
    let reason = answer.infeasible.expect("no plan");
    assert_eq!(reason.code, InfeasibleCode::UnreachableTarget);
    assert!(reason.message.contains("for the right or the left arm"), "{}", reason.message);
    assert!(reason.message.contains("at its rest posture the robot already touches"), "{}", reason.message);
    assert!(reason.message.contains("\"crate\" (links "), "{}", reason.message);
    assert!(reason.message.contains("torso_link"), "{}", reason.message);
    // Without the crate, on the default table, the same bottle is grasped.
    let alone: SceneMsg = serde_json::from_value(serde_json::json!({"objects": [scene.objects[0]]})).unwrap();
    let alone = world_from_scene(&alone, &Table::default()).unwrap();
    let fine = plan(&alone, &robot, &PlannerParams::default(), &PlanRequest { target: "T".into(), arms: Arm::BOTH.to_vec(), checks: Checks::Full }).unwrap();
    assert!(fine.infeasible.is_none(), "{:?}", fine.infeasible);
}

/// The left arm reaching across the table for a mug on the right strikes a jar fixed in
/// place half a metre from the mug, far outside the mug's histogram: the answer is an
/// unmovable blocker and names the jar (it named no object at all before); with the jar gone
/// the mug is grasped with that arm; and a movable jar is named as still in the way.
#[test]
fn an_unmovable_object_the_arm_strikes_far_from_the_target_is_named() {
    let robot = justin();
    let mug = serde_json::json!({"id": "mug", "label": "mug", "position": [0.434, -0.326, 0.0],
        "shape": {"type": "cylinder", "radius": 0.046, "height": 0.13}});
    let jar = serde_json::json!({"id": "jar", "label": "jar", "movable": false, "position": [0.509, 0.149, 0.0],
        "shape": {"type": "box", "size": [0.047, 0.069, 0.195], "yaw": 0.2}});
    let answer = |objects: serde_json::Value| {
        let scene: SceneMsg = serde_json::from_value(serde_json::json!({ "objects": objects })).unwrap();
        let world = world_from_scene(&scene, &Table::default()).unwrap();
        let request = PlanRequest { target: "mug".into(), arms: vec![Arm::Left], checks: Checks::Full };
        let plan = plan(&world, &robot, &PlannerParams::default(), &request).unwrap();
        let msg = plan_to_msg(&plan, "", 0);
        let params = PlannerParams::default();
        Validator { world: &world, robot: &robot, params: &params, arms: vec![Arm::Left], heuristic: false }.validate(&msg).unwrap();
        plan
    };
    let reason = answer(serde_json::json!([mug, jar])).infeasible.expect("the jar is in the left arm's way");
    assert_eq!(reason.code, InfeasibleCode::UnmovableBlocker);
    assert_eq!(reason.blockers, ["jar"]);
    assert!(reason.message.contains("the robot touches the unmovable objects [\"jar\"]"), "{}", reason.message);
    assert!(!reason.message.contains("weigh on its histogram"), "{}", reason.message);
    let alone = answer(serde_json::json!([mug]));
    assert!(alone.infeasible.is_none(), "{:?}", alone.infeasible);
    // A jar that can be moved goes to the lattice spot nearest to it (the placement rules keep
    // clear of the mug's histogram, not of the arm reaching for it), where it is still in the
    // way: the reason says so.
    let mut movable_jar = jar.clone();
    movable_jar["movable"] = serde_json::json!(true);
    let reason = answer(serde_json::json!([mug, movable_jar])).infeasible.expect("the jar is still in the way");
    assert_eq!(reason.code, InfeasibleCode::UnreachableTarget);
    assert!(
        reason.message.contains(
            "in its way at the start: \"jar\" (removable, but at its spot (0.50, 0.15) the robot still touches it in every grasp \
             that is free with the movable objects gone)"
        ),
        "{}",
        reason.message
    );
}

/// A cup too low for a side grasp (method.md grasps at min(0.5 h, h - 0.02)): the reason says
/// that the arm meets the table at that height, and a slightly taller cup is grasped.
#[test]
fn a_target_too_low_for_the_arm_is_named_in_the_reason() {
    let robot = justin();
    let cup = |height: f64| {
        let scene: SceneMsg = serde_json::from_value(serde_json::json!({"objects": [
            {"id": "cup", "label": "cup", "position": [0.6, -0.2, 0.0], "shape": {"type": "cylinder", "radius": 0.04, "height": height}}
        ]}))
        .unwrap();
        let world = world_from_scene(&scene, &Table::default()).unwrap();
        plan(&world, &robot, &PlannerParams::default(), &PlanRequest { target: "cup".into(), arms: Arm::BOTH.to_vec(), checks: Checks::Full }).unwrap()
    };
    let low = cup(0.10).infeasible.expect("too low");
    assert_eq!(low.code, InfeasibleCode::UnreachableTarget);
    assert!(low.message.contains("the arm touches the table: \"cup\" is 0.100 m tall, so it is grasped 0.050 m above the table"), "{}", low.message);
    assert!(cup(0.12).infeasible.is_none());
}

/// The hand closes on objects up to `max_grasp_width` (0.15 m): a wider target gets no grasp
/// plan, and the reason says how wide it is; one just as wide as the hand opens is grasped.
#[test]
fn a_target_too_wide_for_the_hand_is_named_in_the_reason() {
    let robot = justin();
    let answer = |shape: serde_json::Value| {
        let scene: SceneMsg = serde_json::from_value(serde_json::json!({"objects": [
            {"id": "pot", "label": "pot", "position": [0.6, -0.25, 0.0], "shape": shape}
        ]}))
        .unwrap();
        let world = world_from_scene(&scene, &Table::default()).unwrap();
        plan(&world, &robot, &PlannerParams::default(), &PlanRequest { target: "pot".into(), arms: Arm::BOTH.to_vec(), checks: Checks::Full }).unwrap()
    };
    let wide = answer(serde_json::json!({"type": "cylinder", "radius": 0.08, "height": 0.2})).infeasible.expect("too wide");
    assert_eq!(wide.code, InfeasibleCode::UnreachableTarget);
    assert!(
        wide.message.contains("\"pot\" is too wide for the hand: it is at least 0.160 m across between the fingers from every open sector, and the hand closes on objects up to 0.150 m"),
        "{}",
        wide.message
    );
    let crate_ = answer(serde_json::json!({"type": "box", "size": [0.5, 0.5, 0.2], "yaw": 0.3})).infeasible.expect("too wide");
    assert!(crate_.message.contains("too wide for the hand"), "{}", crate_.message);
    let fits = answer(serde_json::json!({"type": "cylinder", "radius": 0.075, "height": 0.2}));
    assert!(fits.infeasible.is_none(), "{:?}", fits.infeasible);
    // The heuristic mode is the paper's 2-D analysis: open means feasible, whatever the hand.
    let scene: SceneMsg = serde_json::from_value(serde_json::json!({"objects": [
        {"id": "pot", "label": "pot", "position": [0.6, -0.25, 0.0], "shape": {"type": "cylinder", "radius": 0.08, "height": 0.2}}
    ]}))
    .unwrap();
    let world = world_from_scene(&scene, &Table::default()).unwrap();
    let heuristic = plan(&world, &robot, &PlannerParams::default(), &PlanRequest { target: "pot".into(), arms: Arm::BOTH.to_vec(), checks: Checks::Heuristic }).unwrap();
    assert!(heuristic.infeasible.is_none());
}

/// A board 0.25 m long and 0.12 m deep is narrow enough between the fingers from a few
/// sectors only; where those fail IK or collide, the reason says that the others were too
/// wide rather than only that IK and collision checks failed.
#[test]
fn a_target_too_wide_in_some_sectors_says_so() {
    let scene: SceneMsg = serde_json::from_value(serde_json::json!({"objects": [
        {"id": "board", "label": "board", "position": [0.6, -0.2, 0.0], "shape": {"type": "box", "size": [0.25, 0.12, 0.2], "yaw": -15f64.to_radians()}}
    ]}))
    .unwrap();
    let world = world_from_scene(&scene, &Table::default()).unwrap();
    let answer = plan(&world, &justin(), &PlannerParams::default(), &PlanRequest { target: "board".into(), arms: vec![Arm::Right], checks: Checks::Full }).unwrap();
    let reason = answer.infeasible.expect("no sector both narrow enough and reachable");
    assert!(reason.message.contains("none passes IK and collision checks for the right arm"), "{}", reason.message);
    assert!(reason.message.contains("of its 18 open sectors it is wider than the hand opens (0.150 m, planner.max_grasp_width)"), "{}", reason.message);
}

/// An obstacle too wide for the hand is never taken in a removal. In paper-exp1 the jar "1"
/// (0.10 m across) is removed first; with a hand that closes on 0.095 m at most, no plan
/// removes it, and every object a plan does take fits the hand.
#[test]
fn an_obstacle_too_wide_for_the_hand_is_not_removed() {
    let robot = justin();
    let (world, f) = fixture("paper-exp1");
    let removed = |params: &PlannerParams| {
        let answer = plan(&world, &robot, params, &request(&f)).unwrap();
        answer.steps.iter().map(|s| s.object.clone()).collect::<Vec<_>>()
    };
    assert_eq!(removed(&PlannerParams::default()), ["1", "2", "T"]);
    let small_hand = PlannerParams { max_grasp_width: 0.095, ..PlannerParams::default() };
    let answer = plan(&world, &robot, &small_hand, &request(&f)).unwrap();
    let reason = answer.infeasible.expect("without the jar's removal, paper-exp1 has no plan");
    assert!(reason.message.contains("in its way at the start: "), "{}", reason.message);
    assert!(reason.message.contains("\"1\" (the hand cannot take it: at least 0.100 m across between the fingers)"), "{}", reason.message);
    assert!(reason.message.contains("\"2\" (not accessible)"), "{}", reason.message);
    let taken = removed(&small_hand);
    assert!(!taken.contains(&"1".to_string()), "{taken:?}");
    for id in &taken {
        let object = world.object(id).unwrap();
        assert!(object.footprint_radius() * 2.0 <= 0.095, "{id} is {} m across", object.footprint_radius() * 2.0);
    }
}

/// An object too flat for a side grasp (method.md's grasp height is below its base) gets no
/// plan in either mode, and the reason says so; as an obstacle it is never removed.
#[test]
fn an_object_too_flat_to_grasp_gets_no_plan() {
    let robot = justin();
    let scene: SceneMsg = serde_json::from_value(serde_json::json!({"objects": [
        {"id": "coaster", "label": "coaster", "position": [0.6, -0.25, 0.0], "shape": {"type": "cylinder", "radius": 0.05, "height": 0.005}}
    ]}))
    .unwrap();
    let world = world_from_scene(&scene, &Table::default()).unwrap();
    for checks in [Checks::Heuristic, Checks::Full] {
        let answer = plan(&world, &robot, &PlannerParams::default(), &PlanRequest { target: "coaster".into(), arms: Arm::BOTH.to_vec(), checks }).unwrap();
        let reason = answer.infeasible.expect("too flat");
        assert_eq!(reason.code, InfeasibleCode::UnreachableTarget);
        assert!(reason.message.contains("\"coaster\" is 0.005 m tall: too flat for a side grasp"), "{checks:?}: {}", reason.message);
        assert!(answer.steps.is_empty());
    }
}

/// Justin, counting its IK questions and setting `flag` at the `after`-th: a cancel that
/// comes while the search runs.
struct StoppingJustin<'a> {
    inner: &'a UrdfRobot,
    flag: &'a StopFlag,
    after: usize,
    asked: AtomicUsize,
}

impl RobotOracle for StoppingJustin<'_> {
    fn variable_names(&self) -> &[String] {
        self.inner.variable_names()
    }
    fn rest_configuration(&self) -> Vec<f64> {
        self.inner.rest_configuration()
    }
    fn solve_ik(&self, arm: Arm, tcp: &Isometry3<f64>, seed: &[f64]) -> Option<Vec<f64>> {
        if self.asked.fetch_add(1, AtomicOrdering::Relaxed) + 1 == self.after {
            self.flag.stop();
        }
        self.inner.solve_ik(arm, tcp, seed)
    }
    fn tcp_pose(&self, arm: Arm, q: &[f64]) -> Isometry3<f64> {
        self.inner.tcp_pose(arm, q)
    }
    fn within_limits(&self, q: &[f64]) -> bool {
        self.inner.within_limits(q)
    }
    fn collisions(&self, q: &[f64], scene: &ObstacleScene, margin: f64) -> Vec<Contact> {
        self.inner.collisions(q, scene, margin)
    }
    fn is_free(&self, q: &[f64], scene: &ObstacleScene, margin: f64, allow: Option<(Arm, &str)>) -> bool {
        self.inner.is_free(q, scene, margin, allow)
    }
    fn touches_scene(&self, q: &[f64], scene: &PreparedScene, margin: f64) -> bool {
        self.inner.touches_scene(q, scene, margin)
    }
    fn prepare(&self, scene: &ObstacleScene) -> PreparedScene {
        self.inner.prepare(scene)
    }
    fn prepare_replacing(&self, scene: &PreparedScene, index: usize, object: &Object) -> PreparedScene {
        self.inner.prepare_replacing(scene, index, object)
    }
    fn collisions_in(&self, q: &[f64], scene: &PreparedScene, margin: f64, allow: Option<(Arm, &str)>) -> Vec<Contact> {
        self.inner.collisions_in(q, scene, margin, allow)
    }
    fn collisions_prepared_except(&self, config: &PreparedConfig, scene: &PreparedScene, margin: f64, allow: Option<(Arm, &str)>, known: &[usize]) -> Vec<Contact> {
        self.inner.collisions_prepared_except(config, scene, margin, allow, known)
    }
    fn touches_scene_prepared(&self, config: &PreparedConfig, scene: &PreparedScene, margin: f64) -> bool {
        self.inner.touches_scene_prepared(config, scene, margin)
    }
    fn hand_contacts_at(&self, arm: Arm, tcp: &Isometry3<f64>, scene: &PreparedScene, margin: f64, allow: Option<&str>) -> Option<Vec<Contact>> {
        self.inner.hand_contacts_at(arm, tcp, scene, margin, allow)
    }
    fn is_free_in(&self, q: &[f64], scene: &PreparedScene, margin: f64, allow: Option<(Arm, &str)>) -> bool {
        self.inner.is_free_in(q, scene, margin, allow)
    }
    fn contact_indices_prepared_except(&self, config: &PreparedConfig, scene: &PreparedScene, margin: f64, allow: Option<(Arm, usize)>, known: &[usize]) -> ContactIndices {
        self.inner.contact_indices_prepared_except(config, scene, margin, allow, known)
    }
    fn hand_contact_indices_at(&self, arm: Arm, tcp: &Isometry3<f64>, scene: &PreparedScene, margin: f64, allow: Option<usize>) -> Option<ContactIndices> {
        self.inner.hand_contact_indices_at(arm, tcp, scene, margin, allow)
    }
}

/// A search whose stop flag is set gives up within a few candidates: clutter-20 in full mode
/// asks well over a hundred IK questions, and stopped at the 40th it asks few more. Unstopped,
/// the watched search gives the same plan.
#[test]
fn a_stopped_search_gives_up_early() {
    let (world, f) = fixture("clutter-20");
    let justin = justin();
    let params = PlannerParams::default();
    let req = PlanRequest { checks: Checks::Full, ..request(&f) };
    for threads in [1, 2] {
        let never = StopFlag::default();
        let counted = StoppingJustin { inner: &justin, flag: &never, after: usize::MAX, asked: AtomicUsize::new(0) };
        let whole = plan_watching(&world, &counted, &params, &req, threads, &never).unwrap();
        assert_eq!(whole, plan_with_threads(&world, &justin, &params, &req, threads).unwrap());
        let total = counted.asked.into_inner();
        assert!(total > 150, "{total} IK questions");

        let flag = StopFlag::default();
        let stopping = StoppingJustin { inner: &justin, flag: &flag, after: 40, asked: AtomicUsize::new(0) };
        let stopped = plan_watching(&world, &stopping, &params, &req, threads, &flag);
        assert!(matches!(stopped, Err(PlanError::Stopped)), "{stopped:?}");
        let asked = stopping.asked.into_inner();
        eprintln!("{threads} threads: {asked} of {total} IK questions asked with a stop at the 40th");
        assert!(asked <= total / 4, "{threads} threads: {asked} of {total} IK questions asked after a stop at the 40th");
    }
}
