//! Plans while a hand holds an object (full checks, Justin): the holding arm stands where its
//! grasp left it, the object hangs in its hand, and the other arm's plan keeps clear of both.

mod support;
mod plan_validator;

use clearway::convert::plan_to_msg;
use clearway::planner::arm::Arm;
use clearway::planner::params::PlannerParams;
use clearway::planner::plan::{Checks, Plan, PlanError, PlanRequest, WaypointKind};
use clearway::planner::planning::plan;
use clearway::planner::robot_oracle::{Contact, ContactIndices, Obstacle, ObstacleScene, PreparedConfig, PreparedScene, RobotOracle};
use clearway::planner::urdf_robot::UrdfRobot;
use clearway::planner::world::{HeldObject, Object, Shape, World};
use nalgebra::Isometry3;
use plan_validator::Validator;
use support::{fixture, holding_after, justin, random_spec, sweep_knobs, without, world_of};

/// The `free` fixture: a bottle on the right, a cup and a glass on the left, none in the way.
fn free_world() -> World {
    world_of(&fixture("free"))
}

fn full(target: &str, arms: &[Arm]) -> PlanRequest {
    PlanRequest { target: target.into(), arms: arms.to_vec(), checks: Checks::Full }
}

fn validate(world: &World, robot: &UrdfRobot, arms: &[Arm], plan: &Plan) {
    let params = PlannerParams::default();
    let validator = Validator { world, robot, params: &params, arms: arms.to_vec(), heuristic: false };
    validator.validate(&plan_to_msg(plan, "p", 0)).unwrap();
}

/// The right hand holding the bottle where the grasp of `free_world` leaves it: the lift's
/// configuration, the bottle raised as the lift raised the hand.
fn right_hand_holding_the_bottle(world: &World, robot: &UrdfRobot) -> (World, HeldObject) {
    let grasp = plan(world, robot, &PlannerParams::default(), &full("bottle_1", &[Arm::Right])).unwrap();
    let (holding, held) = holding_after(world, grasp.steps.last().unwrap());
    assert!(held.object.position[2] > 0.04, "the lift raises the bottle: {:?}", held.object.position);
    (holding, held)
}

#[test]
fn the_other_arm_plans_around_the_holding_arm_where_its_grasp_left_it() {
    let robot = justin();
    let (holding, held) = right_hand_holding_the_bottle(&free_world(), &robot);
    // The holding hand's own contact with its bottle is allowed: its lift is free.
    let mut scene = ObstacleScene::new(Some(*holding.table()), holding.objects().to_vec());
    scene.held = vec![(Arm::Right, held.object.clone())];
    let at_lift = robot.collisions(&held.configuration, &scene, PlannerParams::default().collision_margin);
    assert!(at_lift.is_empty(), "{at_lift:?}");

    let cup = plan(&holding, &robot, &PlannerParams::default(), &full("cup_1", &[Arm::Right, Arm::Left])).unwrap();
    assert!(cup.infeasible.is_none(), "{:?}", cup.infeasible);
    assert_eq!(cup.arms, vec![Arm::Left], "the holding arm takes no part");
    let right = robot.arm_variables(Arm::Right);
    for step in &cup.steps {
        assert_eq!(step.arm, Arm::Left);
        for w in &step.waypoints {
            let q = w.joints.as_ref().unwrap();
            for &v in &right {
                assert_eq!(q[v], held.configuration[v], "{:?}: the right arm stands where it holds the bottle", w.kind);
            }
        }
    }
    // The validator checks every configuration against the held bottle and the right arm.
    validate(&holding, &robot, &[Arm::Left], &cup);
    let free_cup = plan(&free_world(), &robot, &PlannerParams::default(), &full("cup_1", &[Arm::Left])).unwrap();
    assert_ne!(free_cup.steps, cup.steps, "the right arm's posture shows in the waypoints");
}

#[test]
fn a_hand_that_holds_cannot_grasp_again() {
    let robot = justin();
    let (holding, _) = right_hand_holding_the_bottle(&free_world(), &robot);
    let err = plan(&holding, &robot, &PlannerParams::default(), &full("cup_1", &[Arm::Right])).unwrap_err();
    assert!(matches!(&err, PlanError::HandsFull { held } if held.contains("right hand holds \"bottle_1\"")), "{err}");
}

#[test]
fn a_held_object_where_the_other_hand_would_pass_blocks_that_approach() {
    let robot = justin();
    let params = PlannerParams::default();
    let world = free_world();
    let before = plan(&world, &robot, &params, &full("cup_1", &[Arm::Left])).unwrap();
    let step = before.steps.last().unwrap();
    let pregrasp = step.waypoints.iter().find(|w| w.kind == WaypointKind::Pregrasp).unwrap();
    // A box in the right hand, floating where the left hand's pre-grasp stood (the right arm
    // at rest: only the box's place matters here).
    let p = pregrasp.tcp.translation.vector;
    let crate_in_hand = Object {
        id: "box_held".into(),
        label: "box".into(),
        attributes: Default::default(),
        movable: true,
        position: [p.x, p.y, p.z - 0.03],
        shape: Shape::Box { size: [0.06, 0.06, 0.06], yaw: 0.0 },
    };
    let held = HeldObject { arm: Arm::Right, object: crate_in_hand, configuration: robot.rest_configuration() };
    let holding = world.clone().holding(vec![held.clone()]).unwrap();
    let mut scene = ObstacleScene::new(Some(*holding.table()), holding.objects().to_vec());
    scene.held = vec![(Arm::Right, held.object.clone())];
    let contacts = robot.collisions(pregrasp.joints.as_ref().unwrap(), &scene, params.collision_margin);
    assert!(contacts.iter().any(|c| c.obstacle == Obstacle::Held("box_held".into())), "{contacts:?}");

    let after = plan(&holding, &robot, &params, &full("cup_1", &[Arm::Left])).unwrap();
    match after.steps.last() {
        Some(last) => {
            assert_ne!(last.sector, step.sector, "the blocked approach is not taken");
            validate(&holding, &robot, &[Arm::Left], &after);
        }
        None => assert!(after.infeasible.is_some()),
    }
}

#[test]
fn heuristic_plans_ignore_what_the_hands_hold_but_not_which_hand_is_full() {
    let robot = justin();
    let world = free_world();
    let (holding, _) = right_hand_holding_the_bottle(&world, &robot);
    let request = PlanRequest { target: "cup_1".into(), arms: vec![Arm::Right, Arm::Left], checks: Checks::Heuristic };
    let with = plan(&holding, &robot, &PlannerParams::default(), &request).unwrap();
    let alone = plan(&without(&world, "bottle_1"), &robot, &PlannerParams::default(), &PlanRequest { arms: vec![Arm::Left], ..request.clone() }).unwrap();
    assert_eq!(with.steps, alone.steps);
    assert_eq!(with.arms, vec![Arm::Left]);
}

/// Justin without [`RobotOracle::starting_at`]: every query of a plan made while a hand holds
/// takes the full check, since both arms stand away from rest.
struct NotRebased(UrdfRobot);

impl RobotOracle for NotRebased {
    fn variable_names(&self) -> &[String] {
        self.0.variable_names()
    }
    fn rest_configuration(&self) -> Vec<f64> {
        self.0.rest_configuration()
    }
    fn arm_variables(&self, arm: Arm) -> Vec<usize> {
        self.0.arm_variables(arm)
    }
    fn solve_ik(&self, arm: Arm, tcp: &Isometry3<f64>, seed: &[f64]) -> Option<Vec<f64>> {
        self.0.solve_ik(arm, tcp, seed)
    }
    fn tcp_pose(&self, arm: Arm, q: &[f64]) -> Isometry3<f64> {
        self.0.tcp_pose(arm, q)
    }
    fn within_limits(&self, q: &[f64]) -> bool {
        self.0.within_limits(q)
    }
    fn collisions(&self, q: &[f64], scene: &ObstacleScene, margin: f64) -> Vec<Contact> {
        self.0.collisions(q, scene, margin)
    }
    fn is_free(&self, q: &[f64], scene: &ObstacleScene, margin: f64, allow: Option<(Arm, &str)>) -> bool {
        self.0.is_free(q, scene, margin, allow)
    }
    fn touches_scene(&self, q: &[f64], scene: &PreparedScene, margin: f64) -> bool {
        self.0.touches_scene(q, scene, margin)
    }
    fn prepare(&self, scene: &ObstacleScene) -> PreparedScene {
        self.0.prepare(scene)
    }
    fn prepare_replacing(&self, scene: &PreparedScene, index: usize, object: &Object) -> PreparedScene {
        self.0.prepare_replacing(scene, index, object)
    }
    fn collisions_in(&self, q: &[f64], scene: &PreparedScene, margin: f64, allow: Option<(Arm, &str)>) -> Vec<Contact> {
        self.0.collisions_in(q, scene, margin, allow)
    }
    fn collisions_prepared_except(&self, config: &PreparedConfig, scene: &PreparedScene, margin: f64, allow: Option<(Arm, &str)>, known: &[usize]) -> Vec<Contact> {
        self.0.collisions_prepared_except(config, scene, margin, allow, known)
    }
    fn contact_indices_prepared_except(&self, config: &PreparedConfig, scene: &PreparedScene, margin: f64, allow: Option<(Arm, usize)>, known: &[usize]) -> ContactIndices {
        self.0.contact_indices_prepared_except(config, scene, margin, allow, known)
    }
    fn touches_scene_prepared(&self, config: &PreparedConfig, scene: &PreparedScene, margin: f64) -> bool {
        self.0.touches_scene_prepared(config, scene, margin)
    }
    fn hand_contacts_at(&self, arm: Arm, tcp: &Isometry3<f64>, scene: &PreparedScene, margin: f64, allow: Option<&str>) -> Option<Vec<Contact>> {
        self.0.hand_contacts_at(arm, tcp, scene, margin, allow)
    }
    fn hand_contact_indices_at(&self, arm: Arm, tcp: &Isometry3<f64>, scene: &PreparedScene, margin: f64, allow: Option<usize>) -> Option<ContactIndices> {
        self.0.hand_contact_indices_at(arm, tcp, scene, margin, allow)
    }
    fn is_free_in(&self, q: &[f64], scene: &PreparedScene, margin: f64, allow: Option<(Arm, &str)>) -> bool {
        self.0.is_free_in(q, scene, margin, allow)
    }
}

#[test]
fn the_robot_resting_at_the_holding_posture_plans_as_the_full_checks_do() {
    let robot = justin();
    let (holding, _) = right_hand_holding_the_bottle(&free_world(), &robot);
    let plain = NotRebased(justin());
    for target in ["cup_1", "glass_1"] {
        let request = full(target, &[Arm::Right, Arm::Left]);
        let rebased = plan(&holding, &robot, &PlannerParams::default(), &request).unwrap();
        assert_eq!(rebased, plan(&holding, &plain, &PlannerParams::default(), &request).unwrap(), "{target}");
    }
}

/// Random scenes where one hand took an object first (its plan's lift, the object raised with
/// it): every answer for a second object, plan or infeasible, passes the validator, whose
/// own accessibility check starts the other arm where it holds. Both answers come many times.
#[test]
fn random_scenes_with_a_hand_full_give_valid_answers() {
    let (planned, infeasible) = answers_with_a_hand_full(3, 200);
    println!("a hand full: {planned} planned, {infeasible} infeasible");
    assert!(planned > 20 && infeasible > 20, "{planned} planned, {infeasible} infeasible");
}

/// Plans and infeasible answers for a second object in `scenes` random scenes (seed `seed`)
/// where a hand holds the first, each through the validator (which panics on a wrong one).
fn answers_with_a_hand_full(seed: u64, scenes: usize) -> (usize, usize) {
    use clearway::planner::random_scene::random_scene;
    use rand::{Rng, SeedableRng};
    let robot = justin();
    let params = PlannerParams::default();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let (mut planned, mut infeasible) = (0, 0);
    for scene in 0..scenes {
        let spec = random_spec(&mut rng, 25, 0.2);
        let world = random_scene(&mut rng, &spec);
        let movable: Vec<String> = world.objects().iter().filter(|o| o.movable).map(|o| o.id.clone()).collect();
        let first = movable[rng.gen_range(0..movable.len())].clone();
        let taken = plan(&world, &robot, &params, &full(&first, &Arm::BOTH)).unwrap();
        // A grasp without removals, so that the rest of the world is as perceived.
        if taken.infeasible.is_some() || taken.steps.len() != 1 {
            continue;
        }
        let step = &taken.steps[0];
        let (holding, _) = holding_after(&world, step);
        let others: Vec<String> = holding.objects().iter().filter(|o| o.movable).map(|o| o.id.clone()).collect();
        if others.is_empty() {
            continue;
        }
        let second = &others[rng.gen_range(0..others.len())];
        let answer = plan(&holding, &robot, &params, &full(second, &Arm::BOTH)).unwrap();
        let free = vec![step.arm.other()];
        let validator = Validator { world: &holding, robot: &robot, params: &params, arms: free, heuristic: false };
        validator.validate(&plan_to_msg(&answer, "p", 0)).unwrap_or_else(|e| panic!("seed {seed}, scene {scene}, {first} held, then {second}: {e}"));
        if answer.infeasible.is_none() {
            planned += 1;
        } else {
            infeasible += 1;
        }
    }
    (planned, infeasible)
}

/// [`answers_with_a_hand_full`] at length, by hand: `SWEEP_SEED` (default 1) and
/// `SWEEP_SCENES` (default 3000), e.g.
/// `SWEEP_SEED=2 cargo test --release -p clearway-daemon --test plan_holding -- --ignored --nocapture`.
#[test]
#[ignore = "a long sweep, run by hand"]
fn sweep_random_scenes_with_a_hand_full() {
    let (seed, scenes) = sweep_knobs(3000);
    let (planned, infeasible) = answers_with_a_hand_full(seed, scenes);
    println!("seed {seed}, {scenes} scenes, a hand full: {planned} planned, {infeasible} infeasible, all valid");
}
