//! `RobotOracle::hand_contacts_at` proves contacts before IK: every contact it reports for a
//! TCP pose must be a contact of every configuration IK can return for that pose. Checked on
//! clutter-20 at the grasp poses of approaches all around each object, both arms: against the
//! hand posed at the TCP pose moved within the IK's tolerances (the full margin), and against
//! the full check of the configurations IK returns.

mod support;

use clearway::planner::arm::Arm;
use clearway::planner::grasp_poses::grasp_poses;
use clearway::planner::kinematics::IkParams;
use clearway::planner::params::PlannerParams;
use clearway::planner::robot_oracle::{Obstacle, ObstacleScene, RobotOracle};
use clearway::planner::world::World;
use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector2, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use support::{fixture, justin, justin_with, world_of};

/// The TCP poses of side grasps of every object from 24 directions: pre-grasp, grasp, lift.
fn grasp_tcp_poses(world: &World, params: &PlannerParams) -> Vec<Isometry3<f64>> {
    let mut poses = Vec::new();
    for object in world.objects() {
        for s in 0..24 {
            let angle = s as f64 * std::f64::consts::TAU / 24.0;
            let g = grasp_poses(params, object, &Vector2::new(angle.cos(), angle.sin()));
            poses.extend([g.pregrasp, g.grasp, g.lift]);
        }
    }
    poses
}

/// `pose` moved by less than `position` metres and turned by less than `angle` radians.
fn perturbed(pose: &Isometry3<f64>, position: f64, angle: f64, rng: &mut ChaCha8Rng) -> Isometry3<f64> {
    let direction = |rng: &mut ChaCha8Rng| Vector3::new(rng.gen_range(-1.0..1.0), rng.gen_range(-1.0..1.0), rng.gen_range(-1.0..1.0)).normalize();
    let shift = direction(rng) * position * rng.gen_range(0.9..0.999);
    let turn = UnitQuaternion::from_scaled_axis(direction(rng) * angle * rng.gen_range(0.9..0.999));
    Isometry3::from_parts(Translation3::from(pose.translation.vector + shift), turn * pose.rotation)
}

#[test]
fn proven_hand_contacts_hold_within_the_ik_tolerances_and_at_ik_solutions() {
    let ik = IkParams::default();
    let robot = justin_with(ik.clone());
    let world = world_of(&fixture("clutter-20"));
    let params = PlannerParams::default();
    let margin = params.collision_margin;
    let scene = robot.prepare(&ObstacleScene::new(Some(*world.table()), world.objects().to_vec()));
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let (mut proven, mut solved) = (0, 0);
    for tcp in grasp_tcp_poses(&world, &params) {
        for arm in Arm::BOTH {
            let contacts = robot.hand_contacts_at(arm, &tcp, &scene, margin, None).expect("Justin's hands hang rigidly from the TCP");
            if contacts.is_empty() {
                continue;
            }
            proven += contacts.len();
            // The hand anywhere the IK's tolerances allow keeps every proven contact.
            for _ in 0..8 {
                let moved = perturbed(&tcp, ik.position_tolerance, ik.orientation_tolerance, &mut rng);
                let slack = robot.hand_slack(arm).unwrap();
                let there = robot.hand_contacts_at(arm, &moved, &scene, margin + slack, None).unwrap();
                for c in &contacts {
                    assert!(there.contains(c), "{c:?} proven at {tcp:?} but not within the tolerances");
                }
            }
            // And so does the full check of the configuration IK finds, when it finds one.
            if let Some(q) = robot.solve_ik(arm, &tcp, &robot.rest_configuration()) {
                solved += 1;
                let full = robot.collisions(&q, &ObstacleScene::new(Some(*world.table()), world.objects().to_vec()), margin);
                for c in &contacts {
                    assert!(full.contains(c), "{c:?} proven for {arm:?} at {tcp:?}, missing from the full check {full:?}");
                }
            }
        }
    }
    assert!(proven > 300 && solved > 50, "only {proven} proven contacts, {solved} solved poses");
}

#[test]
fn the_hand_touching_the_table_is_proven_and_a_far_hand_proves_nothing() {
    let robot = justin();
    let world = world_of(&fixture("clutter-20"));
    let table = *world.table();
    let scene = robot.prepare(&ObstacleScene::new(Some(table), world.objects().to_vec()));
    let down = UnitQuaternion::from_axis_angle(&Vector3::y_axis(), std::f64::consts::FRAC_PI_2);
    let centre = |z: f64| Isometry3::from_parts(Translation3::new(0.5 * (table.x[0] + table.x[1]), 0.5 * (table.y[0] + table.y[1]), z), down);
    let inside = robot.hand_contacts_at(Arm::Right, &centre(0.0), &scene, 0.01, None).unwrap();
    assert!(inside.iter().any(|c| c.obstacle == Obstacle::Table), "{inside:?}");
    let above = robot.hand_contacts_at(Arm::Right, &centre(2.0), &scene, 0.01, None).unwrap();
    assert!(above.is_empty(), "{above:?}");
    // A margin the slack eats up entirely proves nothing.
    assert!(robot.hand_contacts_at(Arm::Right, &centre(0.0), &scene, 1e-5, None).unwrap().is_empty());
}
