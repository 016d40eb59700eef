//! Full checks with the URDF robot (Justin): every fixture's answer passes the independent
//! validator, and where the robot cannot do what the heuristic plan does, the test pins down
//! why (which sectors fail IK, which contacts block the others).

mod plan_validator;

use std::collections::BTreeSet;

use clearway::convert::{plan_to_msg, world_from_scene};
use clearway::defaults::JUSTIN_URDF;
use clearway::planner::arm::Arm;
use clearway::planner::collision::CollisionParams;
use clearway::planner::feasibility::{Evaluator, State};
use clearway::planner::kinematics::IkParams;
use clearway::planner::params::PlannerParams;
use clearway::planner::plan::{Checks, InfeasibleCode, PlanRequest};
use clearway::planner::planning::plan;
use clearway::planner::robot_oracle::{Obstacle, ObstacleScene, RobotOracle};
use clearway::planner::robot_spec::RobotSpec;
use clearway::planner::urdf_robot::UrdfRobot;
use clearway::planner::world::{Table, World};
use clearway_proto::SceneMsg;
use plan_validator::Validator;

fn justin() -> UrdfRobot {
    UrdfRobot::new(JUSTIN_URDF, &RobotSpec::default(), IkParams::default(), &CollisionParams::default()).unwrap()
}

fn fixture(name: &str) -> (World, serde_json::Value) {
    let path = format!("{}/../tests/fixtures/scenes/{name}.json", env!("CARGO_MANIFEST_DIR"));
    let f: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    let scene: SceneMsg = serde_json::from_value(f["scene"].clone()).unwrap();
    (world_from_scene(&scene, &Table::default()).unwrap(), f)
}

fn request(f: &serde_json::Value) -> PlanRequest {
    PlanRequest {
        target: f["request"]["target"].as_str().unwrap().into(),
        arms: f["request"]["arms"].as_array().unwrap().iter().map(|a| if a == "right" { Arm::Right } else { Arm::Left }).collect(),
        checks: Checks::Full,
    }
}

/// Why object `id` is not accessible at the root for `arms`: per open sector, "no IK" or the
/// contacts at its first colliding configuration (pre-grasp, grasp or lift).
fn why_not(world: &World, robot: &UrdfRobot, id: &str, arms: &[Arm]) -> Vec<(Arm, usize, Option<BTreeSet<Obstacle>>)> {
    let params = PlannerParams::default();
    let mut ev = Evaluator::new(world, &params, robot, Checks::Full);
    let k = world.index_of(id).unwrap();
    let state = State::perceived(world.objects().len());
    let scene = ObstacleScene { table: Some(*world.table()), objects: world.objects().to_vec() };
    let mut out = Vec::new();
    for &arm in arms {
        let access = ev.arm_access(&state, k, arm, true);
        assert!(access.chosen.is_none(), "{id} is accessible by the {arm} arm");
        for i in (0..access.p.len()).filter(|&i| access.p[i] < params.threshold) {
            let contacts = ev.grasp_configs(k, arm, i).map(|g| {
                [&g.pregrasp, &g.grasp, &g.lift]
                    .iter()
                    .map(|q| robot.collisions(q, &scene, params.collision_margin))
                    .find(|c| c.iter().any(|c| !c.is_allowed_hand_touch(arm, id)))
                    .map(|c| c.into_iter().filter(|c| !c.is_allowed_hand_touch(arm, id)).map(|c| c.obstacle).collect())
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

/// paper-exp1 (right arm): the heuristic removes 1, then 2. Justin's hand (a cylinder of
/// radius 0.10 m about the approach axis) cannot side-grasp the jar (h 0.16 m) or the mug
/// (h 0.11 m) at method.md's grasp height (half the height: 0.08 m and 0.055 m): every open
/// sector either fails IK or puts the hand into the table. The target itself (h 0.25 m) would
/// be accessible with the blockers gone, so the answer is `unreachable_target`.
#[test]
fn paper_exp1_with_justin_shows_why_the_blockers_stay() {
    let robot = justin();
    let (world, f) = fixture("paper-exp1");
    let plan = plan(&world, &robot, &PlannerParams::default(), &request(&f)).unwrap();
    let reason = plan.infeasible.as_ref().expect("Justin's hand cannot take the blockers");
    assert_eq!(reason.code, InfeasibleCode::UnreachableTarget);
    // 1: open sectors 0-5 reach IK with the hand in the table; sectors 6-17 fail IK.
    let why = why_not(&world, &robot, "1", &[Arm::Right]);
    println!("1: {why:?}");
    assert_eq!(why.len(), 18);
    let blocked: Vec<_> = why.iter().filter_map(|(_, _, c)| c.as_ref()).collect();
    assert!(!blocked.is_empty());
    assert!(blocked.iter().all(|c| c.contains(&Obstacle::Table)), "{blocked:?}");
    // 2 has no open sector before 1 is gone.
    assert!(why_not(&world, &robot, "2", &[Arm::Right]).is_empty());
    assert_eq!(plan.tree.nodes.len(), 1, "no object can be removed at the root");
}

/// clutter-20: the heuristic needs three removals (jar_7, cup_16, jar_8); with Justin the
/// target is blocked and none of the short objects around it can be side-grasped clear of the
/// table, so no removal exists and the answer says so.
#[test]
fn clutter_20_with_justin_needs_removals_and_shows_why() {
    let robot = justin();
    let (world, f) = fixture("clutter-20");
    let req = request(&f);
    let plan = plan(&world, &robot, &PlannerParams::default(), &req).unwrap();
    // The target is not accessible at the root: removals are needed.
    assert!(!plan.tree.nodes[0].leaf);
    match &plan.infeasible {
        None => assert!(plan.steps.len() >= 2, "removals expected"),
        Some(reason) => {
            assert_eq!(reason.code, InfeasibleCode::UnreachableTarget);
            // jar_7, the heuristic's first removal: every open sector with IK has the hand in
            // the table. cup_16 and jar_8 have no open sector before jar_7 is gone.
            let why = why_not(&world, &robot, "jar_7", &req.arms);
            println!("jar_7: {why:?}");
            let blocked: Vec<_> = why.iter().filter_map(|(_, _, c)| c.as_ref()).collect();
            assert!(!blocked.is_empty());
            assert!(blocked.iter().all(|c| c.contains(&Obstacle::Table)), "{blocked:?}");
            for id in ["cup_16", "jar_8"] {
                assert!(why_not(&world, &robot, id, &req.arms).is_empty(), "{id}");
            }
        }
    }
}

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
}
