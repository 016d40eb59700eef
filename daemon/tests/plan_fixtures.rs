//! The fixtures pin the method down: root histograms against the references, heuristic plans
//! against `expect_heuristic`, and `walled` infeasible for the right reason.

mod support;

use clearway::planner::arm::Arm;
use clearway::planner::params::PlannerParams;
use clearway::planner::plan::{Checks, InfeasibleCode, StepAction};
use clearway::planner::planning::{best_root_p, plan};
use clearway::planner::reach_sphere_robot::ReachSphereRobot;
use support::{arm, fixture, request_of, world_of};

const FIXTURES: [&str; 4] = ["paper-exp1", "clutter-20", "free", "walled"];

#[test]
fn root_histograms_match_the_references() {
    let robot = ReachSphereRobot::default();
    for name in FIXTURES {
        let f = fixture(name);
        let world = world_of(&f);
        let mut req = request_of(&f, Checks::Heuristic);
        req.arms = vec![Arm::Right, Arm::Left];
        let plan = plan(&world, &robot, &PlannerParams::default(), &req).unwrap();
        for a in Arm::BOTH {
            let h = plan.histograms.iter().find(|h| h.arm == a && h.removed.is_empty()).unwrap();
            let reference: Vec<f64> =
                f["reference_histograms_at_root"][a.as_str()].as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).collect();
            assert_eq!(h.p.len(), reference.len());
            for (i, (got, want)) in h.p.iter().zip(&reference).enumerate() {
                assert!((got - want).abs() < 1e-9, "{name} {a} sector {i}: {got} vs {want}");
            }
        }
    }
}

#[test]
fn heuristic_plans_match_expect_heuristic() {
    let robot = ReachSphereRobot::default();
    for name in FIXTURES {
        let f = fixture(name);
        let expect = &f["expect_heuristic"];
        let world = world_of(&f);
        let plan = plan(&world, &robot, &PlannerParams::default(), &request_of(&f, Checks::Heuristic)).unwrap();
        if expect["status"] == "infeasible" {
            let reason = plan.infeasible.as_ref().unwrap_or_else(|| panic!("{name}: expected infeasible"));
            assert!(plan.steps.is_empty());
            assert_eq!(reason.code, InfeasibleCode::UnmovableBlocker, "{name}: {reason:?}");
            continue;
        }
        assert!(plan.infeasible.is_none(), "{name}: {:?}", plan.infeasible);
        let removals: Vec<_> = plan.steps.iter().filter(|s| s.action == StepAction::Remove).collect();
        let want = expect["removals"].as_array().unwrap();
        assert_eq!(removals.len(), want.len(), "{name}: removals {:?}", removals.iter().map(|s| &s.object).collect::<Vec<_>>());
        for (got, want) in removals.iter().zip(want) {
            assert_eq!(got.object, want["id"].as_str().unwrap(), "{name}");
            assert_eq!(got.arm, arm(&want["arm"]), "{name} {}", got.object);
            assert_eq!(got.sector as u64, want["sector"].as_u64().unwrap(), "{name} {}", got.object);
            let place = got.place.unwrap();
            let want_place = [want["place"][0].as_f64().unwrap(), want["place"][1].as_f64().unwrap()];
            assert!((place[0] - want_place[0]).abs() < 1e-9 && (place[1] - want_place[1]).abs() < 1e-9, "{name} {}: {place:?} vs {want_place:?}", got.object);
        }
        let grasp = plan.steps.last().unwrap();
        assert_eq!(grasp.action, StepAction::Grasp);
        assert_eq!(grasp.object, f["request"]["target"].as_str().unwrap());
        assert_eq!(grasp.arm, arm(&expect["target"]["arm"]), "{name}");
        assert_eq!(grasp.sector as u64, expect["target"]["sector"].as_u64().unwrap(), "{name}");
        assert!((grasp.p - expect["target"]["p"].as_f64().unwrap()).abs() < 1e-9, "{name}: p {}", grasp.p);
        // One histogram per arm at the root and after each removal.
        assert_eq!(plan.histograms.len(), 2 * (removals.len() + 1));
    }
}

#[test]
fn walled_names_only_unmovable_blockers() {
    let robot = ReachSphereRobot::default();
    let f = fixture("walled");
    let world = world_of(&f);
    for checks in [Checks::Heuristic, Checks::Full] {
        let plan = plan(&world, &robot, &PlannerParams::default(), &request_of(&f, checks)).unwrap();
        let reason = plan.infeasible.unwrap();
        assert_eq!(reason.code, InfeasibleCode::UnmovableBlocker);
        assert!(!reason.blockers.is_empty());
        for b in &reason.blockers {
            assert!(!world.object(b).unwrap().movable, "{b} is movable");
        }
        // Nothing could be removed: the tree is the root alone.
        assert_eq!(plan.tree.nodes.len(), 1);
    }
}

#[test]
fn best_root_p_is_the_smallest_sector_value() {
    let f = fixture("free");
    let world = world_of(&f);
    let p = best_root_p(&world, &PlannerParams::default(), "bottle_1", &[Arm::Right, Arm::Left]).unwrap();
    let reference = f["reference_histograms_at_root"]["right"]
        .as_array()
        .unwrap()
        .iter()
        .chain(f["reference_histograms_at_root"]["left"].as_array().unwrap())
        .map(|v| v.as_f64().unwrap())
        .fold(f64::INFINITY, f64::min);
    assert!((p - reference).abs() < 1e-12);
    assert!(best_root_p(&world, &PlannerParams::default(), "nope", &[Arm::Right]).is_none());
}
