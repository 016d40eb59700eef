//! Full-mode plans are valid: on every fixture and on 200 seeded random scenes, an independent
//! validator re-derives every waypoint, collision rule, accessibility order and reason.
//! The robot is the reach-sphere robot, whose every answer can be checked by hand.

mod support;
mod plan_validator;

use clearway::convert::plan_to_msg;
use clearway::planner::arm::Arm;
use clearway::planner::params::PlannerParams;
use clearway::planner::plan::{Checks, InfeasibleCode, PlanError, PlanRequest};
use clearway::planner::planning::{explain, plan};
use clearway::planner::random_scene::{random_scene, SceneSpec, TARGET_ID};
use clearway::planner::reach_sphere_robot::ReachSphereRobot;
use clearway_proto::PlanOutcome;
use plan_validator::Validator;
use support::{arms_of, fixture_world};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

#[test]
fn full_plans_on_the_fixtures_are_valid() {
    let robot = ReachSphereRobot::default();
    let params = PlannerParams::default();
    for name in ["paper-exp1", "clutter-20", "free", "walled"] {
        let (world, f) = fixture_world(name);
        let request = PlanRequest { target: f["request"]["target"].as_str().unwrap().into(), arms: arms_of(&f), checks: Checks::Full };
        let plan = plan(&world, &robot, &params, &request).unwrap();
        let msg = plan_to_msg(&plan, "", 0);
        let v = Validator { world: &world, robot: &robot, params: &params, arms: request.arms.clone(), heuristic: false };
        v.validate(&msg).unwrap_or_else(|e| panic!("{name}: {e}"));
        if name != "walled" {
            assert_eq!(msg.status, PlanOutcome::Ok, "{name}: {:?}", msg.reason);
        }
    }
}

#[test]
fn paper_exp1_in_full_mode_removes_1_then_2() {
    let robot = ReachSphereRobot::default();
    let (world, f) = fixture_world("paper-exp1");
    let request = PlanRequest { target: "T".into(), arms: arms_of(&f), checks: Checks::Full };
    let plan = plan(&world, &robot, &PlannerParams::default(), &request).unwrap();
    let order: Vec<&str> = plan.steps.iter().map(|s| s.object.as_str()).collect();
    assert_eq!(order, ["1", "2", "T"]);
    assert!(plan.steps.iter().all(|s| s.arm == Arm::Right));
}

#[test]
fn random_scenes_give_valid_plans() {
    let robot = ReachSphereRobot::default();
    let params = PlannerParams::default();
    let mut rng = ChaCha8Rng::seed_from_u64(20061009);
    let (mut ok, mut removals, mut infeasible) = (0, 0, [0usize; 3]);
    for scene in 0..200 {
        let spec = SceneSpec { others: rng.gen_range(2..30), spread: rng.gen_range(0.15..0.35), ..SceneSpec::default() };
        let world = random_scene(&mut rng, &spec);
        let arms = match scene % 4 {
            0 => vec![Arm::Right],
            1 => vec![Arm::Left],
            _ => vec![Arm::Right, Arm::Left],
        };
        let request = PlanRequest { target: TARGET_ID.into(), arms: arms.clone(), checks: Checks::Full };
        let plan = plan(&world, &robot, &params, &request).unwrap();
        let msg = plan_to_msg(&plan, "", 0);
        let v = Validator { world: &world, robot: &robot, params: &params, arms: arms.clone(), heuristic: false };
        v.validate(&msg).unwrap_or_else(|e| panic!("scene {scene} ({} objects): {e}", world.objects().len()));
        let heuristic_request = PlanRequest { checks: Checks::Heuristic, ..request.clone() };
        let heuristic = plan_to_msg(&clearway::planner::planning::plan(&world, &robot, &params, &heuristic_request).unwrap(), "", 0);
        let vh = Validator { heuristic: true, ..v };
        vh.validate(&heuristic).unwrap_or_else(|e| panic!("scene {scene}, heuristic: {e}"));
        match &plan.infeasible {
            None => {
                ok += 1;
                removals += plan.steps.len() - 1;
            }
            Some(r) => {
                infeasible[match r.code {
                    InfeasibleCode::UnmovableBlocker => 0,
                    InfeasibleCode::UnreachableTarget => 1,
                    InfeasibleCode::BudgetSpent => 2,
                }] += 1
            }
        }
    }
    // The sample must exercise removals and infeasible answers, not only free targets.
    assert!(ok > 50 && removals > 50, "ok {ok}, removals {removals}, infeasible {infeasible:?}");
    println!("ok {ok}, removals {removals}, infeasible (unmovable, unreachable, budget) {infeasible:?}");
}

#[test]
fn the_same_request_gives_the_same_json() {
    let robot = ReachSphereRobot::default();
    let params = PlannerParams::default();
    let (world, _) = fixture_world("clutter-20");
    for checks in [Checks::Full, Checks::Heuristic] {
        let request = PlanRequest { target: "bottle_1".into(), arms: vec![Arm::Right, Arm::Left], checks };
        let a = serde_json::to_string(&plan_to_msg(&plan(&world, &robot, &params, &request).unwrap(), "", 0)).unwrap();
        let b = serde_json::to_string(&plan_to_msg(&plan(&world, &robot, &params, &request).unwrap(), "", 0)).unwrap();
        assert_eq!(a, b);
    }
}

#[test]
fn limits_make_the_answer_budget_spent() {
    let robot = ReachSphereRobot::default();
    let (world, _) = fixture_world("clutter-20");
    let request = PlanRequest { target: "bottle_1".into(), arms: vec![Arm::Right, Arm::Left], checks: Checks::Heuristic };
    let limits = [
        (PlannerParams { max_depth: 2, ..PlannerParams::default() }, "no sequence of up to max_depth 2 removals frees \"bottle_1\""),
        (PlannerParams { max_nodes: 5, ..PlannerParams::default() }, "no removal sequence frees \"bottle_1\" within max_nodes 5"),
    ];
    for (params, says) in limits {
        let plan = plan(&world, &robot, &params, &request).unwrap();
        let reason = plan.infeasible.as_ref().expect("three removals are needed");
        assert_eq!(reason.code, InfeasibleCode::BudgetSpent);
        // The reason names the limit that stopped the search.
        assert!(reason.message.starts_with(says), "{}", reason.message);
        assert!(plan.tree.budget_spent);
        assert!(plan.tree.nodes.len() <= params.max_nodes);
        assert!(plan.tree.nodes.iter().all(|n| n.depth <= params.max_depth));
        let msg = plan_to_msg(&plan, "", 0);
        Validator { world: &world, robot: &robot, params: &params, arms: request.arms.clone(), heuristic: true }.validate(&msg).unwrap();
    }
}

#[test]
fn a_target_fixed_in_place_is_refused_and_still_explained() {
    let robot = ReachSphereRobot::default();
    let params = PlannerParams::default();
    // The walled fixture's posts are fixed; post_0 is one of them.
    let (world, _) = fixture_world("walled");
    for checks in [Checks::Full, Checks::Heuristic] {
        let request = PlanRequest { target: "post_0".into(), arms: vec![Arm::Right, Arm::Left], checks };
        let err = plan(&world, &robot, &params, &request).unwrap_err();
        assert!(matches!(&err, PlanError::FixedTarget { id } if id == "post_0"), "{err}");
        assert_eq!(err.to_string(), "object \"post_0\" is fixed in place (movable: false): a grasp lifts its object, so it cannot be the target");
        // What surrounds it can still be looked at.
        let explained = explain(&world, &robot, &params, "post_0", &request.arms, checks).unwrap();
        assert_eq!(explained.histograms.len(), 2);
    }
}
