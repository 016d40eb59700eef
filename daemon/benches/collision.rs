//! Collision queries on Justin against the 20-object scene of `clutter-20.json`: a free and a
//! colliding configuration (full check, one-arm scope, all pairs listed), FK included or not,
//! and the allowed-matrix build.

// criterion_group! generates an undocumented public function.
#![allow(missing_docs)]

use clearway::defaults::JUSTIN_URDF;
use clearway::planner::collision::{AllowedContacts, CollisionParams, EnvObject, Environment, RobotCollisionModel, TableBox};
use clearway::planner::robot_model::RobotModel;
use clearway::planner::robot_spec::RobotSpec;
use clearway::tools::collision_cli::env_object;
use clearway_proto::scene::SceneMsg;
use criterion::{black_box, criterion_group, criterion_main, Criterion};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn clutter() -> Vec<EnvObject> {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../tests/fixtures/scenes/clutter-20.json");
    let doc: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    let scene: SceneMsg = serde_json::from_value(doc["scene"].clone()).unwrap();
    scene.objects.iter().map(env_object).collect()
}

/// Right arm drawn at random in its limits, left arm at rest, torso locked: the first free
/// draw and the first that hits an object.
fn configurations(robot: &RobotModel, model: &RobotCollisionModel, env: &Environment) -> (Vec<f64>, Vec<f64>) {
    let spec = RobotSpec::default();
    let mut base = vec![0.0; robot.variables.len()];
    for (name, value) in spec.left.rest.iter().chain(spec.right.preferred.iter()) {
        base[robot.variable_id(name).unwrap()] = *value;
    }
    let right: Vec<usize> = (1..=7).map(|i| robot.variable_id(&format!("right_arm_joint{i}")).unwrap()).collect();
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let none = AllowedContacts::none();
    let (mut free, mut hit) = (None, None);
    while free.is_none() || hit.is_none() {
        let mut q = base.clone();
        for &v in &right {
            let [lo, hi] = robot.variables[v].limits;
            q[v] = rng.gen_range(lo..hi);
        }
        let poses = robot.link_poses(&q);
        let pairs = model.collisions(&poses, env, 0.01, &none);
        if pairs.is_empty() && free.is_none() {
            free = Some(q);
        } else if hit.is_none() && pairs.iter().any(|p| env.object(&p.b_name).is_some()) {
            hit = Some(q);
        }
    }
    (free.unwrap(), hit.unwrap())
}

fn bench(c: &mut Criterion) {
    let robot = RobotModel::from_urdf_str(JUSTIN_URDF).unwrap();
    let params = CollisionParams::default();
    let model = RobotCollisionModel::from_params(&robot, &params).unwrap();
    let env = Environment::new(Some(TableBox::default()), &clutter()).unwrap();
    let (free, hit) = configurations(&robot, &model, &env);
    let none = AllowedContacts::none();
    let right_joints: Vec<usize> = (1..=7).map(|i| robot.joint_id(&format!("right_arm_joint{i}")).unwrap()).collect();
    let scope = model.scope_moving(&robot, &right_joints);
    let free_poses = robot.link_poses(&free);
    let hit_poses = robot.link_poses(&hit);
    assert!(model.is_free(&free_poses, &env, 0.01, &none));
    assert!(!model.is_free(&hit_poses, &env, 0.01, &none));

    c.bench_function("is_free/free", |b| b.iter(|| model.is_free(black_box(&free_poses), &env, 0.01, &none)));
    c.bench_function("is_free/colliding", |b| b.iter(|| model.is_free(black_box(&hit_poses), &env, 0.01, &none)));
    c.bench_function("is_free_right_arm_scope/free", |b| {
        b.iter(|| model.is_free_in(&scope, black_box(&free_poses), &env, 0.01, &none))
    });
    c.bench_function("fk_and_is_free/free", |b| {
        b.iter(|| model.is_free(&robot.link_poses(black_box(&free)), &env, 0.01, &none))
    });
    c.bench_function("collisions/colliding", |b| b.iter(|| model.collisions(black_box(&hit_poses), &env, 0.01, &none)));
    c.bench_function("distances/free", |b| b.iter(|| model.distances(black_box(&free_poses), &env, &none)));
    c.bench_function("environment/clutter-20", |b| {
        let objects = clutter();
        b.iter(|| Environment::new(Some(TableBox::default()), black_box(&objects)).unwrap())
    });
    let mut group = c.benchmark_group("matrix");
    group.sample_size(10);
    group.bench_function("build/2000_samples", |b| b.iter(|| RobotCollisionModel::from_params(&robot, &params).unwrap()));
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
