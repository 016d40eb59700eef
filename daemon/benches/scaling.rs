//! Scaling of the planner with the number of objects, and the brute-force reachability
//! baseline against the heuristic region. Prints a table; run with
//! `cargo bench --bench scaling`.
//!
//! For n = 5, 10, 20, 40, 80 objects: seeded random scenes of the clutter-20 kind (constant
//! density: the obstacles lie within 0.3 sqrt(n / 20) m of the target), both arms; per mode the
//! median time per plan and the median number of tree nodes; and, per scene, the time of the
//! brute-force analysis of the target (72 approach directions per arm, IK and collision each)
//! against the time of its heuristic histograms, with the reachable directions and open
//! sectors found.
//!
//! Then the largest world the daemon accepts (`limits.max_objects`, 1000): pegs on a 27 mm
//! grid over the whole table, the target among them; the time of one plan per mode.

use std::collections::BTreeMap;
use std::time::Instant;

use clearway::defaults::JUSTIN_URDF;
use clearway::planner::arm::Arm;
use clearway::planner::collision::CollisionParams;
use clearway::planner::kinematics::IkParams;
use clearway::planner::robot_spec::RobotSpec;
use clearway::planner::urdf_robot::UrdfRobot;
use clearway::planner::params::PlannerParams;
use clearway::planner::plan::{Checks, PlanRequest};
use clearway::planner::feasibility::{Evaluator, State};
use clearway::planner::planning::plan;
use clearway::planner::random_scene::{random_scene, SceneSpec, TARGET_ID};
use clearway::planner::reach_sphere_robot::ReachSphereRobot;
use clearway::planner::world::{Object, Shape, Table, World};
use clearway::planner::robot_oracle::RobotOracle;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// The daemon's allocator (see `main.rs`), so that these figures are the daemon's.
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;

const SCENES_PER_SIZE: u64 = 10;

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(|a, b| a.partial_cmp(b).unwrap());
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

fn table(name: &str, robot: &dyn RobotOracle) {
    let params = PlannerParams::default();
    println!("robot: {name}; {SCENES_PER_SIZE} scenes per size, medians");
    println!(
        "{:>4} {:>8} | {:>10} {:>6} {:>5} | {:>10} {:>6} {:>5} | {:>12} {:>9} {:>11} {:>9}",
        "n", "objects", "heur ms", "nodes", "ok", "full ms", "nodes", "ok", "brute ms", "reach/144", "region ms", "open/36"
    );
    for n in [5usize, 10, 20, 40, 80] {
        let mut rows: [Vec<f64>; 9] = Default::default();
        let mut ok = [0usize; 2];
        for seed in 0..SCENES_PER_SIZE {
            let spec = SceneSpec { others: n - 1, spread: 0.3 * (n as f64 / 20.0).sqrt(), ..SceneSpec::default() };
            let world = random_scene(&mut ChaCha8Rng::seed_from_u64(1000 * n as u64 + seed), &spec);
            rows[0].push(world.objects().len() as f64);
            for (m, checks) in [Checks::Heuristic, Checks::Full].into_iter().enumerate() {
                let request = PlanRequest { target: TARGET_ID.into(), arms: vec![Arm::Right, Arm::Left], checks };
                let start = Instant::now();
                let p = plan(&world, robot, &params, &request).unwrap();
                rows[1 + 2 * m].push(start.elapsed().as_secs_f64() * 1e3);
                rows[2 + 2 * m].push(p.tree.nodes.len() as f64);
                ok[m] += p.infeasible.is_none() as usize;
            }
            let k = world.index_of(TARGET_ID).unwrap();
            let ev = Evaluator::new(&world, &params, robot, Checks::Full);
            let t0 = Instant::now();
            let reach: usize = Arm::BOTH
                .iter()
                .map(|&arm| ev.brute_force_reachability(k, arm).samples.iter().filter(|s| s.ik && s.collision_free).count())
                .sum();
            let ev_time = t0.elapsed().as_secs_f64() * 1e3;
            rows[5].push(ev_time);
            rows[6].push(reach as f64);
            let t0 = Instant::now();
            let mut ev = Evaluator::new(&world, &params, robot, Checks::Heuristic);
            let state = State::perceived(world.objects().len());
            let open: usize =
                Arm::BOTH.iter().map(|&arm| ev.histogram(&state, k, arm).iter().filter(|&&p| p < params.threshold).count()).sum();
            rows[7].push(t0.elapsed().as_secs_f64() * 1e3);
            rows[8].push(open as f64);
        }
        let m: Vec<f64> = rows.into_iter().map(median).collect();
        println!(
            "{:>4} {:>8.0} | {:>10.3} {:>6.0} {:>2}/{:<2} | {:>10.3} {:>6.0} {:>2}/{:<2} | {:>12.3} {:>9.0} {:>11.4} {:>9.0}",
            n, m[0], m[1], m[2], ok[0], SCENES_PER_SIZE, m[3], m[4], ok[1], SCENES_PER_SIZE, m[5], m[6], m[7], m[8]
        );
    }
}

/// 1000 pegs (radius 8 mm) on a 27 mm grid over the default table, the target near the
/// middle: the densest world of the daemon's largest size.
fn peg_grid() -> World {
    let mut objects = Vec::new();
    let (mut x, step) = (0.33, 0.027);
    while x < 1.08 && objects.len() < 1000 {
        let mut y = -0.77;
        while y < 0.78 && objects.len() < 1000 {
            objects.push(Object {
                id: format!("peg_{}", objects.len()),
                label: "peg".into(),
                attributes: BTreeMap::new(),
                movable: true,
                position: [x, y, 0.0],
                shape: Shape::Cylinder { radius: 0.008, height: 0.12 },
            });
            y += step;
        }
        x += step;
    }
    let middle = objects.len() / 2;
    objects[middle].id = TARGET_ID.into();
    World::new(Table::default(), objects).unwrap()
}

fn largest_world(name: &str, robot: &dyn RobotOracle) {
    let params = PlannerParams::default();
    let world = peg_grid();
    for checks in [Checks::Heuristic, Checks::Full] {
        let request = PlanRequest { target: TARGET_ID.into(), arms: vec![Arm::Right, Arm::Left], checks };
        let start = Instant::now();
        let p = plan(&world, robot, &params, &request).unwrap();
        println!(
            "robot: {name}; {} objects, {checks:?}: {:.1} ms, {} nodes, {}",
            world.objects().len(),
            start.elapsed().as_secs_f64() * 1e3,
            p.tree.nodes.len(),
            if p.infeasible.is_none() { "feasible" } else { "infeasible" }
        );
    }
}

fn main() {
    // `cargo bench` passes `--bench`; `cargo test --benches` passes nothing: run small then.
    let quick = !std::env::args().any(|a| a == "--bench");
    if quick {
        println!("scaling: run with `cargo bench --bench scaling` for the table");
        return;
    }
    let justin = UrdfRobot::new(JUSTIN_URDF, &RobotSpec::default(), IkParams::default(), &CollisionParams::default()).unwrap();
    table("justin", &justin);
    table("reach-sphere", &ReachSphereRobot::default());
    largest_world("justin", &justin);
}
