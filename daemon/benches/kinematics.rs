//! Benchmarks of the kinematics hot paths on Justin's right arm (torso locked): chain FK,
//! FK + Jacobian, and one IK solve on random reachable targets from the limit midpoints.

use clearway::defaults::JUSTIN_URDF;
use clearway::planner::kinematics::{Chain, IkParams, IkSolver};
use clearway::planner::robot_model::RobotModel;
use criterion::{black_box, criterion_main, Criterion};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn kinematics(c: &mut Criterion) {
    let model = RobotModel::from_urdf_str(JUSTIN_URDF).expect("justin.urdf loads");
    let chain = Chain::new(&model, "world", "right_tcp", &["torso_joint1", "torso_joint2", "torso_joint3"])
        .expect("right arm chain");
    let mut seed = model.mid_configuration();
    for joint in ["torso_joint1", "torso_joint2", "torso_joint3"] {
        seed[model.variable_id(joint).expect("torso joint")] = 0.0;
    }
    let mut rng = ChaCha8Rng::seed_from_u64(2006);
    let configurations: Vec<Vec<f64>> = (0..256)
        .map(|_| {
            let mut q = seed.clone();
            for (k, &v) in chain.variables().iter().enumerate() {
                q[v] = rng.gen_range(chain.lower_limits()[k]..=chain.upper_limits()[k]);
            }
            q
        })
        .collect();
    let targets: Vec<_> = configurations.iter().map(|q| chain.tip_pose(q)).collect();

    let mut i = 0;
    c.bench_function("fk_right_arm", |b| {
        b.iter(|| {
            i = (i + 1) % configurations.len();
            black_box(chain.tip_pose(black_box(&configurations[i])))
        })
    });
    let mut scratch = chain.scratch();
    c.bench_function("fk_and_jacobian_right_arm", |b| {
        b.iter(|| {
            i = (i + 1) % configurations.len();
            black_box(chain.pose_and_jacobian_into(black_box(&configurations[i]), &mut scratch))
        })
    });
    let solver = IkSolver::new(IkParams::default());
    c.bench_function("ik_solve_right_arm_random_reachable", |b| {
        b.iter(|| {
            i = (i + 1) % targets.len();
            let mut rng = ChaCha8Rng::seed_from_u64(i as u64);
            black_box(solver.solve(&chain, &targets[i], &seed, None, &mut rng).expect("lengths match"))
        })
    });
}

mod group {
    //! The benchmark group (criterion's macro defines an undocumented public function).
    #![allow(missing_docs)]
    criterion::criterion_group!(benches, super::kinematics);
}

criterion_main!(group::benches);
