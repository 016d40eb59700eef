//! Collision checking on the project's Justin URDF: the matrix keeps the pairs the method
//! needs checked, the rest postures are free at the table, a hand pushed into the table or an
//! object is caught, only the hand-target contact is exempted by the grasp allowance, and
//! the robot's own contacts are those nearer than the margin.

use clearway::defaults::JUSTIN_URDF;
use clearway::planner::collision::{AllowReason, AllowedContacts, CollisionParams, EnvObject, Environment, ObjectShape, RobotCollisionModel, TableBox};
use clearway::planner::robot_model::RobotModel;
use clearway::planner::robot_spec::RobotSpec;
use nalgebra::Point3;

fn justin() -> (RobotModel, RobotCollisionModel) {
    let robot = RobotModel::from_urdf_str(JUSTIN_URDF).unwrap();
    let model = RobotCollisionModel::from_params(&robot, &CollisionParams::default()).unwrap();
    (robot, model)
}

fn rest(robot: &RobotModel) -> Vec<f64> {
    let spec = RobotSpec::default();
    let mut q = vec![0.0; robot.variables.len()];
    for (name, value) in spec.left.rest.iter().chain(spec.right.rest.iter()) {
        q[robot.variable_id(name).unwrap()] = *value;
    }
    q
}

#[test]
fn matrix_checks_hand_against_torso_and_other_arm() {
    let (robot, model) = justin();
    let id = |n: &str| robot.link_id(n).unwrap();
    let m = model.matrix();
    for (a, b) in [("right_hand", "left_hand"), ("right_hand", "torso_link3"), ("left_hand", "torso_base"), ("right_arm_link5", "left_arm_link5")] {
        assert_eq!(m.reason(id(a), id(b)), None, "{a} {b} must be checked");
    }
    assert_eq!(m.reason(id("right_arm_link3"), id("right_arm_link5")), Some(AllowReason::Adjacent));
    assert!(model.collision_links().contains(&id("right_hand")));
}

#[test]
fn rest_is_free_and_a_hand_in_the_table_or_an_object_is_not() {
    let (robot, model) = justin();
    let q = rest(&robot);
    let poses = robot.link_poses(&q);
    let none = AllowedContacts::none();
    let table = Environment::new(Some(TableBox::default()), &[]).unwrap();
    assert!(model.is_free(&poses, &table, 0.01, &none), "{:?}", model.collisions(&poses, &table, 0.01, &none));
    // A cup around the right hand: caught, and exempted by the grasp allowance alone.
    let hand = robot.link_id("right_hand").unwrap();
    let tcp = poses[robot.link_id("right_tcp").unwrap()] * Point3::origin();
    let cup = EnvObject { id: "cup".into(), shape: ObjectShape::Cylinder { radius: 0.03, height: 0.06 }, position: [tcp.x, tcp.y, tcp.z - 0.03] };
    let env = Environment::new(None, &[cup]).unwrap();
    let pairs = model.collisions(&poses, &env, 0.01, &none);
    assert!(pairs.iter().any(|p| p.a_name == "right_hand" && p.b_name == "cup"), "{pairs:?}");
    let mut grasp = AllowedContacts::none();
    grasp.allow_env(hand, env.object("cup").unwrap());
    let left: Vec<_> = model.collisions(&poses, &env, 0.01, &grasp);
    assert!(left.iter().all(|p| p.a_name != "right_hand"), "{left:?}");
    // Lower the robot until the TCP is on a small table under it: the hand hits the table.
    let high = TableBox { x: [tcp.x - 0.3, tcp.x + 0.3], y: [tcp.y - 0.3, tcp.y + 0.3], thickness: 0.05 };
    let raised = Environment::new(Some(high), &[]).unwrap();
    let shifted: Vec<_> = poses
        .iter()
        .map(|p| nalgebra::Isometry3::translation(0.0, 0.0, -tcp.z) * p)
        .collect();
    assert!(!model.is_free(&shifted, &raised, 0.01, &none));
    let hits = model.collisions(&shifted, &raised, 0.01, &none);
    assert!(hits.iter().any(|p| p.a_name == "right_hand" && p.b_name == "table" && p.distance == 0.0), "{hits:?}");
}

/// On Justin, with its arms flung about at random within their limits: the robot's own pairs
/// a query reports within the margin are those whose exact distance is below it (the slot
/// boxes and body bounds reject no pair that comes that close, and keep none that does not).
#[test]
fn self_contacts_are_the_pairs_nearer_than_the_margin() {
    use clearway::planner::collision::{random_configuration, BodyRef};
    use rand::SeedableRng;
    let (robot, model) = justin();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(21);
    let nothing = Environment::new(None, &[]).unwrap();
    let none = AllowedContacts::none();
    let (mut touching, mut clear) = (0, 0);
    for _ in 0..400 {
        let poses = robot.link_poses(&random_configuration(&robot, &mut rng));
        for margin in [0.005, 0.02, 0.08] {
            let exact = model.distances(&poses, &nothing, &none);
            if exact.iter().any(|p| (p.distance - margin).abs() < 1e-7) {
                continue;
            }
            let names = |pairs: Vec<clearway::planner::collision::CollisionPair>| -> Vec<(String, String)> {
                pairs.into_iter().filter(|p| matches!(p.b, BodyRef::Link(_))).map(|p| (p.a_name, p.b_name)).collect()
            };
            let expected = names(exact.into_iter().filter(|p| p.distance < margin).collect());
            let found = names(model.collisions(&poses, &nothing, margin, &none));
            assert_eq!(found, expected, "margin {margin}");
            assert_eq!(model.is_free(&poses, &nothing, margin, &none), expected.is_empty());
            if expected.is_empty() {
                clear += 1;
            } else {
                touching += 1;
            }
        }
    }
    // 552 queries with self contacts and 648 without when this was written.
    assert!(touching > 100 && clear > 100, "{touching} with self contacts, {clear} without");
}
