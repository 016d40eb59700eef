//! The whole plan of `clutter-20` (three removals in heuristic mode, five with Justin in full
//! mode), full and heuristic checks, single thread; Justin with the search on two threads;
//! and Justin without the IK's closed-form sweep, for comparison.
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
use clearway::planner::planning::{plan, plan_with_threads};
use clearway::planner::reach_sphere_robot::ReachSphereRobot;
use clearway::planner::robot_oracle::RobotOracle;
use clearway::planner::world::{Table, World};
use clearway_proto::SceneMsg;
use criterion::{criterion_group, criterion_main, Criterion};

/// The daemon's allocator (see `main.rs`), so that these figures are the daemon's.
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;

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
    {
        let world = clutter_20();
        let params = PlannerParams::default();
        for checks in [Checks::Full, Checks::Heuristic] {
            let request = PlanRequest { target: "bottle_1".into(), arms: vec![Arm::Right, Arm::Left], checks };
            let label = format!("clutter-20/justin-2-threads/{}", if checks == Checks::Full { "full" } else { "heuristic" });
            c.bench_function(&label, |b| b.iter(|| plan_with_threads(&world, &justin, &params, &request, 2).unwrap()));
        }
    }
    bench_robot(c, "reach-sphere", &ReachSphereRobot::default());
    // The same robot without the closed-form sweep: an unreachable pose then costs the whole
    // random-restart budget, which is what the sweep saves. Few samples: it is slow.
    let no_sweep = IkParams { free_joint_samples: 0, ..IkParams::default() };
    let justin_no_sweep = UrdfRobot::new(JUSTIN_URDF, &RobotSpec::default(), no_sweep, &CollisionParams::default()).unwrap();
    let world = clutter_20();
    let params = PlannerParams::default();
    let request = PlanRequest { target: "bottle_1".into(), arms: vec![Arm::Right, Arm::Left], checks: Checks::Full };
    let mut group = c.benchmark_group("clutter-20/justin-without-sweep");
    group.sample_size(10);
    group.bench_function("full", |b| b.iter(|| plan(&world, &justin_no_sweep, &params, &request).unwrap()));
    group.finish();
}

criterion_group!(plan_benches, benches);
criterion_main!(plan_benches);
