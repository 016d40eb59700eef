//! The URDF robot's shortcuts for the planner's collision queries give the answers of the
//! plain full check, contact for contact: the split into moving and fixed links (with the
//! fixed links' contacts memoised per prepared scene), the hand allowance applied inside the
//! query, a prepared scene with one object replaced, and the contacts read by index.

mod support;

use clearway::planner::arm::Arm;
use clearway::planner::grasp_poses::grasp_poses;
use clearway::planner::params::PlannerParams;
use clearway::planner::robot_oracle::{Contact, ContactIndices, Obstacle, ObstacleScene, PreparedConfig, RobotOracle};
use clearway::planner::urdf_robot::UrdfRobot;
use clearway::planner::world::{Object, Shape, World};
use nalgebra::Vector2;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use support::{fixture, justin, world_of};

/// Justin, clutter-20 and its scene with the table.
fn setup() -> (UrdfRobot, World, ObstacleScene) {
    let world = world_of(&fixture("clutter-20"));
    let scene = ObstacleScene::new(Some(*world.table()), world.objects().to_vec());
    (justin(), world, scene)
}

/// The rest posture with `arm`'s joints drawn within their limits.
fn arm_moved(robot: &UrdfRobot, arm: Arm, rng: &mut ChaCha8Rng) -> Vec<f64> {
    let mut q = robot.rest_configuration();
    let prefix = match arm {
        Arm::Right => "right_arm_joint",
        Arm::Left => "left_arm_joint",
    };
    for (v, variable) in robot.model().variables.iter().enumerate() {
        if variable.name.starts_with(prefix) {
            let [lo, hi] = variable.limits;
            q[v] = rng.gen_range(lo.max(-3.0)..=hi.min(3.0));
        }
    }
    q
}

fn without_allowed(mut contacts: Vec<Contact>, allow: Option<(Arm, &str)>) -> Vec<Contact> {
    contacts.retain(|c| !allow.is_some_and(|(arm, object)| c.is_allowed_hand_touch(arm, object)));
    contacts
}

#[test]
fn split_queries_equal_the_full_check_contact_for_contact() {
    let (robot, world, scene) = setup();
    let prepared = robot.prepare(&scene);
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let (mut with_objects, mut with_table, mut allowed_touches) = (0, 0, 0);
    for trial in 0..600 {
        let arm = if trial % 2 == 0 { Arm::Right } else { Arm::Left };
        let q = arm_moved(&robot, arm, &mut rng);
        // The planner's margin, and one past the clearance of the fixed pairs (the full path).
        let margin = if trial % 10 == 9 { 0.5 } else { 0.01 };
        let full = robot.collisions(&q, &scene, margin);
        let object = &world.objects()[trial % world.objects().len()].id;
        for allow in [None, Some((arm, object.as_str()))] {
            assert_eq!(robot.collisions_in(&q, &prepared, margin, allow), without_allowed(full.clone(), allow), "trial {trial}, allow {allow:?}");
        }
        let touches = full.iter().any(|c| !matches!(c.obstacle, Obstacle::RobotLink(_)));
        assert_eq!(robot.touches_scene(&q, &prepared, margin), touches, "trial {trial}");
        with_objects += usize::from(full.iter().any(|c| matches!(c.obstacle, Obstacle::Object(_))));
        with_table += usize::from(full.iter().any(|c| c.obstacle == Obstacle::Table));
        allowed_touches += usize::from(full.iter().any(|c| c.is_allowed_hand_touch(arm, object)));
    }
    // The draws reach the clutter and the table, so the comparison covers real contacts.
    assert!(with_objects >= 20 && with_table >= 50 && allowed_touches >= 1, "objects {with_objects}, table {with_table}, allowed {allowed_touches}");
}

#[test]
fn both_arms_moved_take_the_full_check() {
    let (robot, _, scene) = setup();
    let prepared = robot.prepare(&scene);
    let mut rng = ChaCha8Rng::seed_from_u64(12);
    for trial in 0..100 {
        let right = arm_moved(&robot, Arm::Right, &mut rng);
        let left = arm_moved(&robot, Arm::Left, &mut rng);
        let q: Vec<f64> = robot
            .model()
            .variables
            .iter()
            .enumerate()
            .map(|(v, variable)| if variable.name.starts_with("left_arm_joint") { left[v] } else { right[v] })
            .collect();
        assert_eq!(robot.collisions_in(&q, &prepared, 0.01, None), robot.collisions(&q, &scene, 0.01), "trial {trial}");
    }
}

#[test]
fn a_prepared_scene_with_one_object_replaced_answers_as_that_scene_prepared_afresh() {
    let (robot, world, scene) = setup();
    let prepared = robot.prepare(&scene);
    let mut rng = ChaCha8Rng::seed_from_u64(13);
    let mut differing = 0;
    for trial in 0..200 {
        let k = trial % world.objects().len();
        let moved = world.objects()[k].moved_to(rng.gen_range(0.35..0.75), rng.gen_range(-0.45..0.45));
        let mut replaced = scene.clone();
        replaced.objects[k] = moved.clone();
        let fresh = robot.prepare(&replaced);
        let shortcut = robot.prepare_replacing(&prepared, k, &moved);
        let arm = if trial % 2 == 0 { Arm::Right } else { Arm::Left };
        let q = arm_moved(&robot, arm, &mut rng);
        let expected = robot.collisions_in(&q, &fresh, 0.01, None);
        assert_eq!(robot.collisions_in(&q, &shortcut, 0.01, None), expected, "trial {trial}");
        assert_eq!(robot.touches_scene(&q, &shortcut, 0.01), robot.touches_scene(&q, &fresh, 0.01), "trial {trial}");
        differing += usize::from(expected != robot.collisions_in(&q, &prepared, 0.01, None));
    }
    // Some moves change the answer, so the replaced body is really where the object went.
    assert!(differing >= 1, "no move changed a contact");
}

/// (table or robot touched, the objects touched without repeats, in index order).
fn normalised(indices: ContactIndices) -> (bool, Vec<usize>) {
    let mut objects = indices.objects;
    objects.sort_unstable();
    objects.dedup();
    (indices.table_or_robot, objects)
}

/// The planner's summaries read contacts by index: those queries answer what the named
/// queries answer, read by index, with and without the hand's allowed touch and objects
/// already known to block left out; for configurations and for the hand alone at a pose.
#[test]
fn contacts_by_index_are_the_named_contacts() {
    let (robot, world, scene) = setup();
    let prepared = robot.prepare(&scene);
    let mut rng = ChaCha8Rng::seed_from_u64(14);
    let n = world.objects().len();
    let (mut with_objects, mut with_table, mut hands) = (0, 0, 0);
    let mut known: Vec<usize> = Vec::new();
    for trial in 0..600 {
        let arm = if trial % 2 == 0 { Arm::Right } else { Arm::Left };
        let config = PreparedConfig::plain(arm_moved(&robot, arm, &mut rng));
        let margin = if trial % 10 == 9 { 0.5 } else { 0.01 };
        let k = trial % n;
        for allow in [None, Some(k)] {
            let named = robot.collisions_prepared_except(&config, &prepared, margin, allow.map(|j| (arm, world.objects()[j].id.as_str())), &known);
            let expected = normalised(ContactIndices::of(&named, &scene.objects));
            let by_index = normalised(robot.contact_indices_prepared_except(&config, &prepared, margin, allow.map(|j| (arm, j)), &known));
            assert_eq!(by_index, expected, "trial {trial}, allow {allow:?}, known {known:?}");
            with_objects += usize::from(!expected.1.is_empty());
            with_table += usize::from(expected.0);
        }
        // The next trial leaves out some of the objects this one touched.
        known = robot.contact_indices_prepared_except(&config, &prepared, margin, None, &[]).objects.into_iter().step_by(2).collect();
    }
    let params = PlannerParams::default();
    for (at, object) in world.objects().iter().enumerate() {
        for s in 0..24 {
            let angle = s as f64 * std::f64::consts::TAU / 24.0;
            let poses = grasp_poses(&params, object, &Vector2::new(angle.cos(), angle.sin()));
            for (tcp, arm) in [(poses.pregrasp, Arm::Right), (poses.grasp, Arm::Left), (poses.lift, Arm::Right)] {
                for allow in [None, Some(at)] {
                    let named = robot.hand_contacts_at(arm, &tcp, &prepared, params.collision_margin, allow.map(|j| world.objects()[j].id.as_str()));
                    let expected = named.map(|c| normalised(ContactIndices::of(&c, &scene.objects)));
                    let by_index = robot.hand_contact_indices_at(arm, &tcp, &prepared, params.collision_margin, allow).map(normalised);
                    assert_eq!(by_index, expected, "{} from {s}, {arm:?}, allow {allow:?}", object.id);
                    hands += usize::from(expected.is_some_and(|(table, objects)| table || !objects.is_empty()));
                }
            }
        }
    }
    // The draws reach the clutter and the table, and hands stand in objects.
    assert!(with_objects >= 20 && with_table >= 50 && hands >= 100, "objects {with_objects}, table {with_table}, hands {hands}");
}

#[test]
fn a_robot_resting_where_an_arm_holds_answers_as_the_robot_itself() {
    let (robot, world, mut scene) = setup();
    let mut rng = ChaCha8Rng::seed_from_u64(23);
    // The right arm somewhere, free of itself, holding a can; the can floats where the left
    // hand will pass (only the answers matter here, not how the can got there).
    let start = loop {
        let q = arm_moved(&robot, Arm::Right, &mut rng);
        if robot.collisions(&q, &ObstacleScene::new(None, Vec::new()), 0.01).is_empty() {
            break q;
        }
    };
    let mut rng_left = rng.clone();
    let hand = robot.tcp_pose(Arm::Left, &arm_moved(&robot, Arm::Left, &mut rng_left)).translation.vector;
    let can = Object {
        id: "can_held".into(),
        label: "can".into(),
        attributes: Default::default(),
        movable: true,
        position: [hand.x, hand.y, hand.z - 0.04],
        shape: Shape::Cylinder { radius: 0.03, height: 0.08 },
    };
    scene.held = vec![(Arm::Right, can)];
    let rebased = robot.resting_at(&start).unwrap();
    assert_eq!(rebased.rest_configuration(), start);
    let prepared = rebased.prepare(&scene);
    let mut held_hits = 0;
    for trial in 0..300 {
        let mut q = arm_moved(&robot, Arm::Left, &mut rng);
        for v in robot.arm_variables(Arm::Right) {
            q[v] = start[v];
        }
        let full = robot.collisions(&q, &scene, 0.01);
        assert!(!full.iter().any(|c| c.obstacle == Obstacle::Held("can_held".into()) && c.link.starts_with("right")), "the holding arm may touch its can");
        let object = &world.objects()[trial % world.objects().len()].id;
        for allow in [None, Some((Arm::Left, object.as_str()))] {
            assert_eq!(rebased.collisions_in(&q, &prepared, 0.01, allow), without_allowed(full.clone(), allow), "trial {trial}");
        }
        let config = PreparedConfig::plain(q.clone());
        assert_eq!(rebased.contact_indices_prepared_except(&config, &prepared, 0.01, None, &[]), ContactIndices::of(&full, world.objects()), "trial {trial}");
        held_hits += usize::from(full.iter().any(|c| matches!(c.obstacle, Obstacle::Held(_))));
    }
    assert!(held_hits > 0, "some configurations reach the held can");
    let mut torso_moved = start.clone();
    let torso = (0..start.len()).find(|&v| robot.model().variables[v].name.starts_with("torso")).unwrap();
    torso_moved[torso] += 0.1;
    assert!(robot.resting_at(&torso_moved).is_none(), "only the arms may stand elsewhere");
}
