//! `Evaluator::object_choice` skips the sector checks that cannot change its answer; the
//! answer must still be method.md's rule applied to each arm's full trial (`arm_access`):
//! the arm with the smaller chosen p, the right arm on a tie. Checked on seeded random scenes
//! in random states (objects perceived, gone or put down at lattice spots), for every
//! object, every arm set and both check modes, with the reach-sphere robot and with Justin.

mod support;

use clearway::planner::accessibility::compare_p;
use clearway::planner::arm::Arm;
use clearway::planner::feasibility::{Choice, Evaluator, State, Whereabouts};
use clearway::planner::params::PlannerParams;
use clearway::planner::plan::Checks;
use clearway::planner::random_scene::{random_scene, SceneSpec};
use clearway::planner::reach_sphere_robot::ReachSphereRobot;
use clearway::planner::robot_oracle::RobotOracle;
use clearway::planner::world::World;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// method.md's rule over each arm's whole trial, as `arm_access` reports it.
fn reference_choice(ev: &mut Evaluator<'_>, params: &PlannerParams, state: &State, k: usize, arms: &[Arm]) -> Option<Choice> {
    let mut best: Option<Choice> = None;
    for arm in Arm::BOTH.into_iter().filter(|a| arms.contains(a)) {
        let access = ev.arm_access(state, k, arm, false);
        if let Some(sector) = access.chosen {
            let candidate = Choice { arm, sector, p: access.p[sector] };
            if best.is_none_or(|b| compare_p(params, candidate.p, b.p) == std::cmp::Ordering::Less) {
                best = Some(candidate);
            }
        }
    }
    best
}

/// A state with each object perceived, gone or put down at a random spot near it.
fn random_state(world: &World, params: &PlannerParams, rng: &mut ChaCha8Rng) -> State {
    let mut state = State::perceived(world.objects().len());
    for (j, object) in world.objects().iter().enumerate() {
        let roll: f64 = rng.gen();
        if roll < 0.2 {
            state.set(j, Whereabouts::Absent);
        } else if roll < 0.35 {
            let c = object.centre();
            let a = (c.x / params.placement_grid).round() as i64 + rng.gen_range(-3..=3);
            let b = (c.y / params.placement_grid).round() as i64 + rng.gen_range(-3..=3);
            state.set(j, Whereabouts::Placed((a, b)));
        }
    }
    state
}

/// Compares the two on `scenes` random scenes, `states` states each; returns how many
/// answers were some arm's choice (so that the test is known to cover accessible objects).
fn compare(robot: &dyn RobotOracle, seed: u64, scenes: usize, states: usize) -> usize {
    let params = PlannerParams::default();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let spec = SceneSpec { others: 11, ..SceneSpec::default() };
    let mut accessible = 0;
    for _ in 0..scenes {
        let world = random_scene(&mut rng, &spec);
        for checks in [Checks::Full, Checks::Heuristic] {
            let mut tested = Evaluator::new(&world, &params, robot, checks);
            let mut reference = Evaluator::new(&world, &params, robot, checks);
            for s in 0..states {
                let state = if s == 0 { State::perceived(world.objects().len()) } else { random_state(&world, &params, &mut rng) };
                for k in 0..world.objects().len() {
                    if !state.is_perceived(k) {
                        continue;
                    }
                    for arms in [&[Arm::Right, Arm::Left][..], &[Arm::Right], &[Arm::Left]] {
                        let got = tested.object_choice(&state, k, arms);
                        let want = reference_choice(&mut reference, &params, &state, k, arms);
                        assert_eq!(got, want, "object {} in {state:?}, arms {arms:?}, {checks:?}", world.objects()[k].id);
                        accessible += usize::from(got.is_some());
                    }
                }
            }
        }
    }
    accessible
}

#[test]
fn object_choice_equals_the_per_arm_rule_with_the_reach_sphere_robot() {
    let accessible = compare(&ReachSphereRobot::default(), 11, 200, 10);
    assert!(accessible > 500, "only {accessible} accessible answers");
}

#[test]
fn object_choice_equals_the_per_arm_rule_with_justin() {
    let robot = support::justin();
    let accessible = compare(&robot, 12, 10, 5);
    assert!(accessible > 50, "only {accessible} accessible answers");
}
