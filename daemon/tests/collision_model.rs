//! Collision checking on small robots written here: shapes and poses, margins, allowed
//! contacts, the allowed-pairs matrix, the broad phase against the narrow phase, scopes and
//! every error path.

/// A two-arm toy robot: boxes, cylinders (rotated origins), spheres and a mimic joint.
const TOY_URDF: &str = include_str!("../../tests/fixtures/robots/toy.urdf");

use clearway::planner::collision::{
    aabb_aabb_gap, aabb_of, random_configuration, sphere_aabb_gap, sphere_sphere_gap, AllowReason, AllowedContacts, BodyRef, BoundingSphere,
    CollisionError, CollisionParams, EnvObject, Environment, MeshLoader, ObjectShape, RobotCollisionModel, TableBox,
};
use clearway::planner::robot_model::RobotModel;
use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use parry3d_f64::query;
use parry3d_f64::shape::SharedShape;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

const EPS: f64 = 1e-9;

fn model_of(urdf: &str, samples: usize) -> (RobotModel, RobotCollisionModel) {
    let robot = RobotModel::from_urdf_str(urdf).unwrap();
    let params = CollisionParams { matrix_samples: samples, ..Default::default() };
    let collision = RobotCollisionModel::new(&robot, &params, &mut ChaCha8Rng::seed_from_u64(7)).unwrap();
    (robot, collision)
}

fn cylinder_object(id: &str, x: f64, y: f64, z: f64, radius: f64, height: f64) -> EnvObject {
    EnvObject { id: id.to_owned(), shape: ObjectShape::Cylinder { radius, height }, position: [x, y, z] }
}

fn box_object(id: &str, position: [f64; 3], size: [f64; 3], yaw: f64) -> EnvObject {
    EnvObject { id: id.to_owned(), shape: ObjectShape::Box { size, yaw }, position }
}

/// One link: a URDF cylinder of radius 0.05 and length 1.0 along the link's z axis.
const ONE_CYLINDER: &str = r#"<robot name="c"><link name="rod"><collision>
  <geometry><cylinder radius="0.05" length="1.0"/></geometry></collision></link></robot>"#;

fn distance_to(collision: &RobotCollisionModel, robot: &RobotModel, env: &Environment, name: &str) -> f64 {
    let poses = robot.link_poses(&vec![0.0; robot.variables.len()]);
    let all = collision.distances(&poses, env, &AllowedContacts::none());
    all.iter().find(|p| p.b_name == name).unwrap_or_else(|| panic!("no pair with {name}")).distance
}

#[test]
fn urdf_cylinder_runs_along_z() {
    let (robot, collision) = model_of(ONE_CYLINDER, 0);
    // Cubes of 0.02: one 0.1 above the rod's top end (z = 0.5), one 0.14 beside its surface.
    let env = Environment::new(
        None,
        &[box_object("above", [0.0, 0.0, 0.6], [0.02; 3], 0.0), box_object("beside", [0.2, 0.0, -0.01], [0.02; 3], 0.0)],
    )
    .unwrap();
    assert!((distance_to(&collision, &robot, &env, "above") - 0.1).abs() < 1e-7);
    assert!((distance_to(&collision, &robot, &env, "beside") - 0.14).abs() < 1e-7);
    // Along y the rod is only 0.05 thick: a cube 0.3 out on y is 0.24 away (0.3 - 0.01 - 0.05).
    let env = Environment::new(None, &[box_object("side_y", [0.0, 0.3, -0.01], [0.02; 3], 0.0)]).unwrap();
    assert!((distance_to(&collision, &robot, &env, "side_y") - 0.24).abs() < 1e-7);
}

#[test]
fn objects_stand_on_their_base_and_boxes_turn_by_yaw() {
    let sphere = r#"<robot name="s"><link name="ball"><collision><origin xyz="0 0 0.5"/>
      <geometry><sphere radius="0.1"/></geometry></collision></link></robot>"#;
    let (robot, collision) = model_of(sphere, 0);
    // A cylinder 0.2 high on z = 0: its top is 0.2, the ball's bottom 0.4.
    let env = Environment::new(None, &[cylinder_object("can", 0.0, 0.0, 0.0, 0.05, 0.2)]).unwrap();
    assert!((distance_to(&collision, &robot, &env, "can") - 0.2).abs() < 1e-7);
    // Beside it: 0.3 - 0.05 - 0.1.
    let env = Environment::new(None, &[cylinder_object("can", 0.3, 0.0, 0.3, 0.05, 0.4)]).unwrap();
    assert!((distance_to(&collision, &robot, &env, "can") - 0.15).abs() < 1e-7);
    // A long thin box at x = 0.4 pointing along y: 0.4 - 0.01 - 0.1 = 0.29 away; turned by
    // 90 degrees it points at the ball: 0.4 - 0.3 - 0.1 = 0.0 (touching).
    let long = |yaw| Environment::new(None, &[box_object("plank", [0.4, 0.0, 0.45], [0.02, 0.6, 0.1], yaw)]).unwrap();
    assert!((distance_to(&collision, &robot, &long(0.0), "plank") - 0.29).abs() < 1e-7);
    assert!(distance_to(&collision, &robot, &long(std::f64::consts::FRAC_PI_2), "plank") < 1e-7);
}

#[test]
fn table_top_is_z_zero_over_its_extent() {
    let sphere = r#"<robot name="s"><link name="ball"><collision><origin xyz="0.7 0.1 0.25"/>
      <geometry><sphere radius="0.05"/></geometry></collision></link></robot>"#;
    let (robot, collision) = model_of(sphere, 0);
    let env = Environment::new(Some(TableBox::default()), &[]).unwrap();
    assert!((distance_to(&collision, &robot, &env, "table") - 0.2).abs() < 1e-7);
    // Outside the extent (x < 0.30) the distance is to the table's edge.
    let narrow = TableBox { x: [1.0, 1.1], y: [-0.8, 0.8], thickness: 0.05 };
    let env = Environment::new(Some(narrow), &[]).unwrap();
    let expect = ((0.3f64).powi(2) + (0.25f64).powi(2)).sqrt() - 0.05;
    assert!((distance_to(&collision, &robot, &env, "table") - expect).abs() < 1e-7);
}

#[test]
fn capsules_run_along_z() {
    let capsule = r#"<robot name="c"><link name="pill"><collision>
      <geometry><capsule radius="0.05" length="0.4"/></geometry></collision></link></robot>"#;
    let (robot, collision) = model_of(capsule, 0);
    // The capsule's tip is at z = 0.2 + 0.05.
    let env = Environment::new(None, &[box_object("above", [0.0, 0.0, 0.35], [0.02; 3], 0.0)]).unwrap();
    assert!((distance_to(&collision, &robot, &env, "above") - 0.1).abs() < 1e-7);
}

#[test]
fn margin_is_strict_and_distance_is_reported() {
    let (robot, collision) = model_of(ONE_CYLINDER, 0);
    let poses = robot.link_poses(&[]);
    let env = Environment::new(None, &[box_object("above", [0.0, 0.0, 0.6], [0.02; 3], 0.0)]).unwrap();
    let none = AllowedContacts::none();
    assert!(collision.is_free(&poses, &env, 0.099, &none));
    assert!(collision.collisions(&poses, &env, 0.099, &none).is_empty());
    assert!(!collision.is_free(&poses, &env, 0.101, &none));
    let pairs = collision.collisions(&poses, &env, 0.101, &none);
    assert_eq!(pairs.len(), 1);
    assert_eq!((pairs[0].a_name.as_str(), pairs[0].b_name.as_str()), ("rod", "above"));
    assert_eq!(pairs[0].b, BodyRef::Env(0));
    assert!((pairs[0].distance - 0.1).abs() < 1e-7);
    // Overlapping bodies are at distance 0 and collide even with margin 0.
    let env = Environment::new(None, &[box_object("inside", [0.0, 0.0, 0.4], [0.02; 3], 0.0)]).unwrap();
    assert!(!collision.is_free(&poses, &env, 0.0, &none));
    assert_eq!(collision.collisions(&poses, &env, 0.0, &none)[0].distance, 0.0);
}

#[test]
fn allowed_contacts_exempt_only_the_named_pairs() {
    let (robot, collision) = model_of(TOY_URDF, 0);
    let q = vec![0.0; robot.variables.len()];
    let poses = robot.link_poses(&q);
    let hand = robot.link_id("right_hand").unwrap();
    let hand_centre = poses[hand] * Point3::new(0.0, 0.0, -0.085);
    let target = cylinder_object("target", hand_centre.x, hand_centre.y, hand_centre.z - 0.05, 0.03, 0.04);
    let env = Environment::new(None, &[target]).unwrap();
    let target_id = env.object("target").unwrap();
    assert!(!collision.is_free(&poses, &env, 0.01, &AllowedContacts::none()));
    let mut allowed = AllowedContacts::none();
    allowed.allow_env(hand, target_id);
    assert!(collision.is_free(&poses, &env, 0.01, &allowed));
    // The same allowance does not cover the other hand.
    let left = robot.link_id("left_hand").unwrap();
    let left_centre = poses[left] * Point3::new(0.0, 0.0, -0.085);
    let other = cylinder_object("other", left_centre.x, left_centre.y, left_centre.z - 0.05, 0.03, 0.04);
    let env2 = Environment::new(None, &[cylinder_object("target", hand_centre.x, hand_centre.y, hand_centre.z - 0.05, 0.03, 0.04), other]).unwrap();
    let pairs = collision.collisions(&poses, &env2, 0.01, &allowed);
    assert_eq!(pairs.len(), 1);
    assert_eq!((pairs[0].a_name.as_str(), pairs[0].b_name.as_str()), ("left_hand", "other"));
    // Link pairs can be allowed too: swing the right arm across the chest.
    let mut q2 = q.clone();
    q2[robot.variable_id("right_arm_joint2").unwrap()] = 1.2;
    let poses2 = robot.link_poses(&q2);
    let robot_pairs: Vec<_> = collision
        .collisions(&poses2, &Environment::empty(), 0.01, &AllowedContacts::none())
        .into_iter()
        .filter(|p| matches!(p.b, BodyRef::Link(_)))
        .collect();
    assert!(!robot_pairs.is_empty());
    let mut links = AllowedContacts::none();
    for p in &robot_pairs {
        if let (BodyRef::Link(a), BodyRef::Link(b)) = (p.a, p.b) {
            links.allow_links(b, a);
        }
    }
    assert!(collision.is_free(&poses2, &Environment::empty(), 0.01, &links));
}

/// A root sphere with five children turning about z at its centre, and a rigid child.
const MATRIX_URDF: &str = r#"<robot name="m">
  <link name="root"><collision><geometry><sphere radius="0.05"/></geometry></collision></link>
  <link name="big_a"><collision><geometry><sphere radius="0.3"/></geometry></collision></link>
  <link name="big_b"><collision><geometry><sphere radius="0.3"/></geometry></collision></link>
  <link name="far"><collision><origin xyz="0 0 5"/><geometry><sphere radius="0.1"/></geometry></collision></link>
  <link name="swing_a"><collision><origin xyz="0.5 0 1"/><geometry><sphere radius="0.1"/></geometry></collision></link>
  <link name="swing_b"><collision><origin xyz="0.5 0 1"/><geometry><sphere radius="0.1"/></geometry></collision></link>
  <link name="empty"/>
  <link name="through"><collision><origin xyz="0 0 -3"/><geometry><sphere radius="0.1"/></geometry></collision></link>
  <link name="rigid"><collision><origin xyz="0 0 -2"/><geometry><sphere radius="0.1"/></geometry></collision></link>
  <joint name="ja" type="revolute"><parent link="root"/><child link="big_a"/><axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <joint name="jb" type="revolute"><parent link="root"/><child link="big_b"/><axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <joint name="jf" type="revolute"><parent link="root"/><child link="far"/><axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <joint name="jsa" type="revolute"><parent link="root"/><child link="swing_a"/><axis xyz="0 0 1"/><limit lower="-3.14" upper="3.14" effort="1" velocity="1"/></joint>
  <joint name="jsb" type="revolute"><parent link="root"/><child link="swing_b"/><axis xyz="0 0 1"/><limit lower="-3.14" upper="3.14" effort="1" velocity="1"/></joint>
  <joint name="je" type="revolute"><parent link="root"/><child link="empty"/><axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <joint name="jt" type="revolute"><parent link="empty"/><child link="through"/><axis xyz="1 0 0"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <joint name="jr" type="fixed"><parent link="far"/><child link="rigid"/></joint>
</robot>"#;

#[test]
fn matrix_allows_adjacent_rigid_always_and_never_pairs_and_checks_the_rest() {
    let (robot, collision) = model_of(MATRIX_URDF, 500);
    let id = |n: &str| robot.link_id(n).unwrap();
    let m = collision.matrix();
    assert_eq!(m.reason(id("root"), id("big_a")), Some(AllowReason::Adjacent));
    assert_eq!(m.reason(id("far"), id("rigid")), Some(AllowReason::Rigid));
    // Through a link without geometry, as MoveIt does.
    assert_eq!(m.reason(id("root"), id("through")), Some(AllowReason::Adjacent));
    // Two concentric spheres always overlap; a sphere 5 m up never meets them.
    assert_eq!(m.reason(id("big_a"), id("big_b")), Some(AllowReason::Always));
    assert_eq!(m.reason(id("big_a"), id("far")), Some(AllowReason::Never));
    // Two spheres swinging on the same circle sometimes meet: checked.
    assert_eq!(m.reason(id("swing_a"), id("swing_b")), None);
    assert!(collision.self_pairs().contains(&(id("swing_a"), id("swing_b"))));
    assert!(!collision.self_pairs().contains(&(id("big_a"), id("big_b"))));
    let printed = m.to_string();
    assert!(printed.contains("big_a big_b always") && printed.contains("swing_a swing_b checked"), "{printed}");
    // Without sampling only adjacency allows pairs.
    let (_, plain) = model_of(MATRIX_URDF, 0);
    assert_eq!(plain.matrix().reason(id("big_a"), id("big_b")), None);
    assert_eq!(plain.matrix().reason(id("root"), id("big_a")), Some(AllowReason::Adjacent));
    // The same seed gives the same matrix.
    let (_, again) = model_of(MATRIX_URDF, 500);
    assert_eq!(again.matrix(), collision.matrix());
}

#[test]
fn configured_pairs_are_allowed_and_unknown_names_refused() {
    let robot = RobotModel::from_urdf_str(MATRIX_URDF).unwrap();
    let params = CollisionParams {
        matrix_samples: 0,
        allowed_pairs: vec![["swing_a".into(), "swing_b".into()]],
        ..Default::default()
    };
    let c = RobotCollisionModel::from_params(&robot, &params).unwrap();
    assert_eq!(
        c.matrix().reason(robot.link_id("swing_a").unwrap(), robot.link_id("swing_b").unwrap()),
        Some(AllowReason::Configured)
    );
    let params = CollisionParams { allowed_pairs: vec![["swing_a".into(), "nope".into()]], ..Default::default() };
    assert_eq!(
        RobotCollisionModel::from_params(&robot, &params).unwrap_err(),
        CollisionError::UnknownLink { name: "nope".into() }
    );
}

#[test]
fn toy_matrix_keeps_arm_versus_arm_and_arm_versus_torso_checked() {
    let (robot, collision) = model_of(TOY_URDF, 1000);
    let id = |n: &str| robot.link_id(n).unwrap();
    let m = collision.matrix();
    assert_eq!(m.reason(id("right_upper_arm"), id("right_forearm")), Some(AllowReason::Adjacent));
    assert_eq!(m.reason(id("chest"), id("right_shoulder")), Some(AllowReason::Adjacent));
    for (a, b) in [("right_hand", "left_hand"), ("right_hand", "torso1"), ("right_forearm", "left_forearm")] {
        assert_eq!(m.reason(id(a), id(b)), None, "{a} {b}");
    }
}

#[test]
fn broad_phase_never_hides_a_narrow_phase_collision() {
    let (robot, collision) = model_of(TOY_URDF, 300);
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let mut hits = 0;
    let mut frees = 0;
    for _ in 0..300 {
        let q = random_configuration(&robot, &mut rng);
        let poses = robot.link_poses(&q);
        let objects: Vec<EnvObject> = (0..rng.gen_range(3..12))
            .map(|i| {
                let p = [rng.gen_range(0.3..0.9), rng.gen_range(-0.6..0.6), 0.0];
                if rng.gen_bool(0.5) {
                    cylinder_object(&format!("o{i}"), p[0], p[1], p[2], rng.gen_range(0.02..0.08), rng.gen_range(0.05..0.3))
                } else {
                    box_object(&format!("o{i}"), p, [rng.gen_range(0.03..0.2), rng.gen_range(0.03..0.2), rng.gen_range(0.05..0.3)], rng.gen_range(-3.0..3.0))
                }
            })
            .collect();
        let env = Environment::new(Some(TableBox::default()), &objects).unwrap();
        let margin = 0.01;
        let none = AllowedContacts::none();
        let exact = collision.distances(&poses, &env, &none);
        if exact.iter().any(|p| (p.distance - margin).abs() < 1e-7) {
            continue;
        }
        let expected: Vec<(String, String)> =
            exact.iter().filter(|p| p.distance < margin).map(|p| (p.a_name.clone(), p.b_name.clone())).collect();
        let found: Vec<(String, String)> =
            collision.collisions(&poses, &env, margin, &none).into_iter().map(|p| (p.a_name, p.b_name)).collect();
        assert_eq!(found, expected);
        let free = collision.is_free(&poses, &env, margin, &none);
        assert_eq!(free, expected.is_empty());
        if free {
            frees += 1;
        } else {
            hits += 1;
        }
    }
    assert!(hits > 30 && frees > 5, "hits {hits} frees {frees}");
}

#[test]
fn broad_phase_bounds_are_lower_bounds() {
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    for _ in 0..500 {
        let mut pose = || {
            Isometry3::from_parts(
                Translation3::new(rng.gen_range(-1.0..1.0), rng.gen_range(-1.0..1.0), rng.gen_range(-1.0..1.0)),
                UnitQuaternion::from_euler_angles(rng.gen_range(-3.0..3.0), rng.gen_range(-3.0..3.0), rng.gen_range(-3.0..3.0)),
            )
        };
        let (p1, p2) = (pose(), pose());
        let a = SharedShape::cylinder(0.3, 0.1);
        let b = SharedShape::cuboid(0.2, 0.1, 0.3);
        let d = query::distance(&p1, &*a, &p2, &*b).unwrap();
        let sa = a.compute_local_bounding_sphere();
        let sb = b.compute_local_bounding_sphere();
        let ba = BoundingSphere { center: p1 * sa.center(), radius: sa.radius() };
        let bb = BoundingSphere { center: p2 * sb.center(), radius: sb.radius() };
        assert!(sphere_sphere_gap(&ba, &bb) <= d + EPS);
        assert!(sphere_aabb_gap(&ba, &b.compute_aabb(&p2)) <= d + EPS);
        let boxes = aabb_aabb_gap(&a.compute_aabb(&p1), &b.compute_aabb(&p2));
        assert!(boxes <= d + EPS);
        // Overlapping bodies have overlapping boxes, which must not pass a margin of 0.
        if d == 0.0 {
            assert!(boxes <= 0.0);
        }
    }
}

#[test]
fn overlapping_boxes_have_a_negative_gap_and_the_object_box_holds_every_object() {
    let unit = |c: f64| parry3d_f64::bounding_volume::Aabb::new(Point3::new(c, 0.0, 0.0), Point3::new(c + 1.0, 1.0, 1.0));
    assert!((aabb_aabb_gap(&unit(0.0), &unit(0.5)) + 0.5).abs() < 1e-12);
    assert!((aabb_aabb_gap(&unit(0.0), &unit(1.25)) - 0.25).abs() < 1e-12);
    let table = TableBox { x: [0.3, 1.1], y: [-0.8, 0.8], thickness: 0.05 };
    let env = Environment::new(
        Some(table),
        &[box_object("a", [0.5, 0.2, 0.0], [0.05, 0.05, 0.1], 0.3), box_object("b", [0.7, -0.3, 0.0], [0.04, 0.06, 0.2], 0.0)],
    )
    .unwrap();
    let all = env.objects_aabb().unwrap();
    for id in 0..2 {
        assert!(env.is_object(id));
        let b = &env.bodies[id].aabb;
        assert!((0..3).all(|i| all.mins[i] <= b.mins[i] && all.maxs[i] >= b.maxs[i]));
    }
    // The table is not an object and stays outside the objects' box.
    assert!(!env.is_object(env.table().unwrap()));
    assert!(all.mins.z >= 0.0);
}

#[test]
fn moving_scope_checks_only_what_an_arm_can_change() {
    let (robot, collision) = model_of(TOY_URDF, 300);
    let right_joints: Vec<usize> =
        (1..=4).map(|i| robot.joint_id(&format!("right_arm_joint{i}")).unwrap()).collect();
    let scope = collision.scope_moving(&robot, &right_joints);
    let full = collision.full_scope();
    assert!(scope.self_pair_count() < full.self_pair_count());
    // Right arm: shoulder, upper arm, forearm, hand.
    assert_eq!(scope.env_link_count(), 4);
    // Left arm down onto a box on the table: the full check fails, the right arm's passes.
    let mut q = vec![0.0; robot.variables.len()];
    let poses = robot.link_poses(&q);
    let left = robot.link_id("left_hand").unwrap();
    let c = poses[left] * Point3::new(0.0, 0.0, -0.085);
    let env = Environment::new(None, &[box_object("block", [c.x, c.y, c.z - 0.1], [0.1, 0.1, 0.2], 0.0)]).unwrap();
    let none = AllowedContacts::none();
    assert!(!collision.is_free(&poses, &env, 0.01, &none));
    assert!(collision.is_free_in(&scope, &poses, &env, 0.01, &none));
    // The right arm folded into the left forearm's region is caught by the scope.
    q[robot.variable_id("right_arm_joint2").unwrap()] = 2.0;
    q[robot.variable_id("right_arm_joint3").unwrap()] = 0.0;
    let poses = robot.link_poses(&q);
    let full_hits = collision.collisions(&poses, &Environment::empty(), 0.01, &none);
    let scoped_hits = collision.collisions_in(&scope, &poses, &Environment::empty(), 0.01, &none);
    let right: Vec<_> = full_hits
        .iter()
        .filter(|p| p.a_name.starts_with("right") || p.b_name.starts_with("right"))
        .cloned()
        .collect();
    assert_eq!(scoped_hits, right);
}

struct Meshes;

impl MeshLoader for Meshes {
    fn vertices(&self, filename: &str) -> Result<Vec<Point3<f64>>, String> {
        match filename {
            "package://cube.stl" => Ok((0..8)
                .map(|i| Point3::new(if i & 1 == 0 { -0.5 } else { 0.5 }, if i & 2 == 0 { -0.5 } else { 0.5 }, if i & 4 == 0 { -0.5 } else { 0.5 }))
                .collect()),
            "package://flat.stl" => Ok(vec![
                Point3::new(0.0, 0.0, 0.0),
                Point3::new(1.0, 0.0, 0.0),
                Point3::new(0.0, 1.0, 0.0),
                Point3::new(1.0, 1.0, 0.0),
            ]),
            other => Err(format!("{other} not found")),
        }
    }
}

fn mesh_urdf(file: &str) -> String {
    format!(
        r#"<robot name="m"><link name="body"><collision><geometry><mesh filename="{file}" scale="0.2 0.2 0.2"/></geometry></collision></link></robot>"#
    )
}

#[test]
fn meshes_become_convex_hulls_or_are_refused_by_name() {
    let robot = RobotModel::from_urdf_str(&mesh_urdf("package://cube.stl")).unwrap();
    let params = CollisionParams::default();
    let err = RobotCollisionModel::from_params(&robot, &params).unwrap_err();
    assert_eq!(err, CollisionError::MeshRefused { link: "body".into(), filename: "package://cube.stl".into() });
    assert!(err.to_string().contains("package://cube.stl"));
    let mut rng = ChaCha8Rng::seed_from_u64(0);
    let c = RobotCollisionModel::with_meshes(&robot, &params, &Meshes, &mut rng).unwrap();
    // The scaled cube spans [-0.1, 0.1]^3: a cube of 0.02 at x = 0.3 is 0.19 away.
    let env = Environment::new(None, &[box_object("x", [0.3, 0.0, -0.01], [0.02; 3], 0.0)]).unwrap();
    assert!((distance_to(&c, &robot, &env, "x") - 0.19).abs() < 1e-7);
    let flat = RobotModel::from_urdf_str(&mesh_urdf("package://flat.stl")).unwrap();
    assert!(matches!(
        RobotCollisionModel::with_meshes(&flat, &params, &Meshes, &mut rng),
        Err(CollisionError::DegenerateMesh { vertices: 4, .. })
    ));
    let missing = RobotModel::from_urdf_str(&mesh_urdf("package://gone.stl")).unwrap();
    assert!(matches!(
        RobotCollisionModel::with_meshes(&missing, &params, &Meshes, &mut rng),
        Err(CollisionError::MeshUnavailable { ref filename, .. }) if filename == "package://gone.stl"
    ));
}

#[test]
fn bad_numbers_are_refused() {
    let bad = |o: EnvObject| Environment::new(None, &[o]).unwrap_err();
    assert!(matches!(bad(cylinder_object("a", 0.5, 0.0, 0.0, -0.1, 0.2)), CollisionError::BadNumber { ref what, .. } if what == "object a radius"));
    assert!(matches!(bad(cylinder_object("a", 0.5, 0.0, 0.0, 0.1, f64::NAN)), CollisionError::BadNumber { .. }));
    assert!(matches!(bad(cylinder_object("a", f64::INFINITY, 0.0, 0.0, 0.1, 0.1)), CollisionError::BadNumber { .. }));
    assert!(matches!(bad(box_object("b", [0.5, 0.0, 0.0], [0.1, 0.0, 0.1], 0.0)), CollisionError::BadNumber { ref what, .. } if what == "object b size y"));
    assert!(matches!(bad(box_object("b", [0.5, 0.0, 0.0], [0.1, 0.1, 0.1], f64::NAN)), CollisionError::BadNumber { .. }));
    let twice = [cylinder_object("a", 0.5, 0.0, 0.0, 0.1, 0.1), cylinder_object("a", 0.6, 0.0, 0.0, 0.1, 0.1)];
    assert_eq!(Environment::new(None, &twice).unwrap_err(), CollisionError::DuplicateObject { id: "a".into() });
    let table = TableBox { x: [1.0, 0.5], ..TableBox::default() };
    assert!(matches!(Environment::new(Some(table), &[]), Err(CollisionError::BadTableExtent { axis: "x", .. })));
    let table = TableBox { thickness: 0.0, ..TableBox::default() };
    assert!(matches!(Environment::new(Some(table), &[]), Err(CollisionError::BadNumber { .. })));
    let robot = RobotModel::from_urdf_str(ONE_CYLINDER).unwrap();
    for margin in [-0.01, f64::NAN] {
        let params = CollisionParams { margin, ..Default::default() };
        assert!(matches!(RobotCollisionModel::from_params(&robot, &params), Err(CollisionError::BadNumber { .. })));
    }
}

#[test]
fn params_have_documented_defaults_and_refuse_unknown_fields() {
    let p: CollisionParams = serde_json::from_str("{}").unwrap();
    assert_eq!(p, CollisionParams::default());
    assert_eq!((p.margin, p.matrix_samples, p.seed), (0.01, 2000, 0));
    let p: CollisionParams =
        serde_json::from_str(r#"{"margin": 0.02, "allowed_pairs": [["a", "b"]]}"#).unwrap();
    assert_eq!(p.margin, 0.02);
    assert_eq!(p.allowed_pairs, vec![["a".to_string(), "b".to_string()]]);
    assert!(serde_json::from_str::<CollisionParams>(r#"{"margn": 0.02}"#).is_err());
}

#[test]
fn environment_bodies_follow_set_pose() {
    let (robot, collision) = model_of(ONE_CYLINDER, 0);
    let mut env = Environment::new(Some(TableBox::default()), &[box_object("cup", [2.0, 0.0, 0.0], [0.02; 3], 0.0)]).unwrap();
    assert_eq!(env.table(), Some(1));
    assert_eq!(env.object("cup"), Some(0));
    assert_eq!(env.object("table"), None);
    let poses = robot.link_poses(&[]);
    assert!(collision.is_free(&poses, &env, 0.01, &AllowedContacts::none()) || {
        // The rod reaches z = -0.5: it pierces the table only if the table is under it (it is not).
        false
    });
    env.set_pose(0, Isometry3::translation(0.0, 0.0, 0.3));
    assert!(!collision.is_free(&poses, &env, 0.01, &AllowedContacts::none()));
    let _ = Vector3::<f64>::zeros();
}

#[test]
fn closed_form_cylinder_boxes_hold_the_cylinder_and_match_parry() {
    let mut rng = ChaCha8Rng::seed_from_u64(4);
    for _ in 0..500 {
        let pose = Isometry3::from_parts(
            Translation3::new(rng.gen_range(-1.0..1.0), rng.gen_range(-1.0..1.0), rng.gen_range(-1.0..1.0)),
            UnitQuaternion::from_euler_angles(rng.gen_range(-3.0..3.0), rng.gen_range(-3.0..3.0), rng.gen_range(-3.0..3.0)),
        );
        let shape = SharedShape::cylinder(rng.gen_range(0.01..0.5), rng.gen_range(0.01..0.3));
        let ours = aabb_of(&shape, &pose);
        let parry = shape.compute_aabb(&pose);
        for i in 0..3 {
            // parry's box is tight: ours holds it, and is no larger than rounding.
            assert!(ours.mins[i] <= parry.mins[i] && ours.maxs[i] >= parry.maxs[i], "axis {i}: {ours:?} vs {parry:?}");
            assert!((ours.mins[i] - parry.mins[i]).abs() < 1e-9 && (ours.maxs[i] - parry.maxs[i]).abs() < 1e-9, "axis {i}");
        }
    }
    // Other shapes keep parry's box.
    let cuboid = SharedShape::cuboid(0.1, 0.2, 0.3);
    let pose = Isometry3::translation(0.1, 0.2, 0.3);
    assert_eq!(aabb_of(&cuboid, &pose), cuboid.compute_aabb(&pose));
}

#[test]
fn a_replaced_object_is_the_body_a_fresh_environment_would_build() {
    let table = TableBox::default();
    let objects = [cylinder_object("cup", 0.5, 0.1, 0.0, 0.03, 0.1), box_object("box", [0.6, -0.2, 0.0], [0.05, 0.06, 0.1], 0.4)];
    let mut env = Environment::new(Some(table), &objects).unwrap();
    let moved = cylinder_object("cup", 0.9, -0.3, 0.0, 0.03, 0.1);
    env.replace_object(0, &moved).unwrap();
    let fresh = Environment::new(Some(table), &[moved.clone(), objects[1].clone()]).unwrap();
    for (a, b) in env.bodies.iter().zip(&fresh.bodies) {
        assert_eq!((&a.name, a.pose, a.aabb), (&b.name, b.pose, b.aabb));
    }
    let (ours, theirs) = (env.objects_aabb().unwrap(), fresh.objects_aabb().unwrap());
    assert_eq!((ours.mins, ours.maxs), (theirs.mins, theirs.maxs));
    // The table is not an object, and ids stay unique.
    let table_id = env.table().unwrap();
    assert!(matches!(env.replace_object(table_id, &moved), Err(CollisionError::NotAnObject { index, objects: 2 }) if index == table_id));
    assert!(matches!(env.replace_object(0, &box_object("box", [0.7, 0.0, 0.0], [0.05; 3], 0.0)), Err(CollisionError::DuplicateObject { .. })));
    // A bad object is refused like `Environment::new` refuses it.
    assert!(matches!(env.replace_object(0, &cylinder_object("cup", 0.9, -0.3, 0.0, -0.03, 0.1)), Err(CollisionError::BadNumber { .. })));
}
