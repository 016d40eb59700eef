//! Collision checking on the project's Justin URDF: the matrix keeps the pairs the method
//! needs checked, the rest postures are free at the table, a hand pushed into the table or an
//! object is caught, and only the hand-target contact is exempted by the grasp allowance.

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
