//! The whole plan of `clutter-20` (three removals in heuristic mode, five with Justin in full
//! mode), full and heuristic checks, single thread.
//! Goal: median at most 10 ms in full mode. Run with `cargo bench --bench plan`.

// criterion's macros generate undocumented items.
#![allow(missing_docs)]

use clearway::convert::world_from_scene;
use clearway::defaults::JUSTIN_URDF;
use clearway::planner::arm::Arm;
use clearway::planner::collision::CollisionParams;
use clearway::planner::kinematics::IkParams;
use clearway::planner::robot_spec::RobotSpec;
use clearway::planner::urdf_robot::UrdfRobot;
use clearway::planner::params::PlannerParams;
use clearway::planner::plan::{Checks, PlanRequest};
use clearway::planner::planning::plan;
use clearway::planner::reach_sphere_robot::ReachSphereRobot;
use clearway::planner::robot_oracle::RobotOracle;
use clearway::planner::world::{Table, World};
use clearway_proto::SceneMsg;
use criterion::{criterion_group, criterion_main, Criterion};

fn clutter_20() -> World {
    let path = format!("{}/../tests/fixtures/scenes/clutter-20.json", env!("CARGO_MANIFEST_DIR"));
    let f: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    let scene: SceneMsg = serde_json::from_value(f["scene"].clone()).unwrap();
    world_from_scene(&scene, &Table::default()).unwrap()
}

fn bench_robot(c: &mut Criterion, name: &str, robot: &dyn RobotOracle) {
    let world = clutter_20();
    let params = PlannerParams::default();
    for checks in [Checks::Full, Checks::Heuristic] {
        let request = PlanRequest { target: "bottle_1".into(), arms: vec![Arm::Right, Arm::Left], checks };
        let label = format!("clutter-20/{name}/{}", if checks == Checks::Full { "full" } else { "heuristic" });
        c.bench_function(&label, |b| b.iter(|| plan(&world, robot, &params, &request).unwrap()));
    }
}

fn benches(c: &mut Criterion) {
    let justin = UrdfRobot::new(JUSTIN_URDF, &RobotSpec::default(), IkParams::default(), &CollisionParams::default()).unwrap();
    bench_robot(c, "justin", &justin);
    // The same robot with a planning IK budget of 4 random restarts instead of the default: an
    // unreachable pose is what costs, and most sectors' poses are unreachable.
    let budget = IkParams { max_restarts: 4, ..IkParams::default() };
    let justin_fast = UrdfRobot::new(JUSTIN_URDF, &RobotSpec::default(), budget, &CollisionParams::default()).unwrap();
    bench_robot(c, "justin-4-restarts", &justin_fast);
    bench_robot(c, "reach-sphere", &ReachSphereRobot::default());
}

criterion_group!(plan_benches, benches);
criterion_main!(plan_benches);
