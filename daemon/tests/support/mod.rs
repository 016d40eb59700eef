//! What the planner's integration tests share: Justin from the embedded URDF, and the scene
//! fixtures of `tests/fixtures/scenes/` as worlds.
//!
//! Each test file is its own crate and uses a part of this module, so the rest is dead code
//! there.
#![allow(dead_code)]

use clearway::convert::world_from_scene;
use clearway::defaults::JUSTIN_URDF;
use clearway::planner::arm::Arm;
use clearway::planner::collision::CollisionParams;
use clearway::planner::kinematics::IkParams;
use clearway::planner::plan::{Checks, PlanRequest, Step, WaypointKind};
use clearway::planner::random_scene::SceneSpec;
use clearway::planner::robot_model::RobotModel;
use clearway::planner::robot_spec::RobotSpec;
use clearway::planner::urdf_robot::UrdfRobot;
use clearway::planner::world::{HeldObject, Table, World};
use clearway_proto::SceneMsg;
use rand::Rng;
use serde_json::Value;

/// Justin as the planner sees it, with the default IK and collision parameters.
pub fn justin() -> UrdfRobot {
    justin_with(IkParams::default())
}

/// Justin with other IK parameters.
pub fn justin_with(ik: IkParams) -> UrdfRobot {
    UrdfRobot::new(JUSTIN_URDF, &RobotSpec::default(), ik, &CollisionParams::default()).unwrap()
}

/// Justin's kinematic tree alone.
pub fn justin_model() -> RobotModel {
    RobotModel::from_urdf_str(JUSTIN_URDF).unwrap()
}

/// A configuration drawn uniformly within the joint limits.
pub fn random_q(model: &RobotModel, rng: &mut impl Rng) -> Vec<f64> {
    model.variables.iter().map(|v| rng.gen_range(v.limits[0]..=v.limits[1])).collect()
}

/// The path of fixture `name` (`paper-exp1`, `clutter-20`, ...).
pub fn fixture_path(name: &str) -> String {
    format!("{}/../tests/fixtures/scenes/{name}.json", env!("CARGO_MANIFEST_DIR"))
}

/// Fixture `name` as JSON: its scene, request and references.
pub fn fixture(name: &str) -> Value {
    serde_json::from_str(&std::fs::read_to_string(fixture_path(name)).unwrap()).unwrap()
}

/// The world of a fixture's scene, on the default table.
pub fn world_of(f: &Value) -> World {
    let scene: SceneMsg = serde_json::from_value(f["scene"].clone()).unwrap();
    world_from_scene(&scene, &Table::default()).unwrap()
}

/// Fixture `name`'s world and the fixture itself.
pub fn fixture_world(name: &str) -> (World, Value) {
    let f = fixture(name);
    (world_of(&f), f)
}

/// An arm as a fixture names it ("right", "left").
pub fn arm(v: &Value) -> Arm {
    match v.as_str().unwrap() {
        "right" => Arm::Right,
        "left" => Arm::Left,
        other => panic!("unknown arm {other}"),
    }
}

/// The arms a fixture's request allows.
pub fn arms_of(f: &Value) -> Vec<Arm> {
    f["request"]["arms"].as_array().unwrap().iter().map(arm).collect()
}

/// A fixture's request (its target and arms) with `checks`.
pub fn request_of(f: &Value, checks: Checks) -> PlanRequest {
    PlanRequest { target: f["request"]["target"].as_str().unwrap().to_owned(), arms: arms_of(f), checks }
}

/// `world` with the object that `step` grasps in its arm's hand, where the step leaves it:
/// the arm at the lift's configuration, the object raised as the lift raised the hand.
pub fn holding_after(world: &World, step: &Step) -> (World, HeldObject) {
    let at = |kind| step.waypoints.iter().find(|w| w.kind == kind).expect("a grasp step has grasp and lift waypoints");
    let (grasped, lifted) = (at(WaypointKind::Grasp), at(WaypointKind::Lift));
    let mut object = world.object(&step.object).expect("the step's object is in the world").clone();
    let rise = lifted.tcp.translation.vector - grasped.tcp.translation.vector;
    for (c, d) in object.position.iter_mut().zip(rise.iter()) {
        *c += d;
    }
    let held = HeldObject { arm: step.arm, object, configuration: lifted.joints.clone().expect("full checks give joints") };
    (without(world, &step.object).holding(vec![held.clone()]).unwrap(), held)
}

/// `world` without the object `id`.
pub fn without(world: &World, id: &str) -> World {
    World::new(*world.table(), world.objects().iter().filter(|o| o.id != id).cloned().collect()).unwrap()
}

/// A random scene of random density: 0 to `most_others` obstacles within 0.1 to 0.45 m of the
/// target, up to `most_fixed` of them fixed in place, boxes and cylinders, gaps of 0 to 2 cm.
pub fn random_spec(rng: &mut impl Rng, most_others: usize, most_fixed: f64) -> SceneSpec {
    SceneSpec {
        others: rng.gen_range(0..most_others),
        spread: rng.gen_range(0.1..0.45),
        unmovable_share: rng.gen_range(0.0..most_fixed),
        box_share: rng.gen_range(0.0..0.6),
        min_gap: rng.gen_range(0.0..0.02),
    }
}

/// A long sweep's knobs, from the environment: `SWEEP_SEED` (default 1) and `SWEEP_SCENES`
/// (default `scenes`). Panics on a value that is not a number.
pub fn sweep_knobs(scenes: usize) -> (u64, usize) {
    let number = |name: &str| std::env::var(name).ok().map(|v| v.parse().unwrap_or_else(|_| panic!("{name}={v:?} is not a number")));
    (number("SWEEP_SEED").unwrap_or(1), number("SWEEP_SCENES").map_or(scenes, |n| n as usize))
}
