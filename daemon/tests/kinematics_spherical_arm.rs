//! The closed-form S-R-S sweep on justin.urdf: which chains it recognises, that its solutions
//! are exact and within limits, how rarely it misses a reachable pose, and that the solver
//! built on it still solves what it did.

mod support;

use clearway::defaults::JUSTIN_URDF;
use clearway::planner::kinematics::{Chain, IkOutcome, IkParams, IkSolver, SphericalArm};
use clearway::planner::robot_model::RobotModel;
use nalgebra::{Isometry3, Translation3, UnitQuaternion};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use support::{justin_model as justin, random_q};

const TORSO: [&str; 3] = ["torso_joint1", "torso_joint2", "torso_joint3"];

fn chain_values(chain: &Chain, q: &[f64]) -> [f64; 7] {
    let mut out = [0.0; 7];
    for (c, &v) in chain.variables().iter().enumerate() {
        out[c] = q[v];
    }
    out
}

fn pose_gap(a: &Isometry3<f64>, b: &Isometry3<f64>) -> (f64, f64) {
    ((a.translation.vector - b.translation.vector).norm(), (a.rotation * b.rotation.inverse()).angle())
}

#[test]
fn justins_arms_are_s_r_s_and_other_chains_are_not() {
    let model = justin();
    let q = model.mid_configuration();
    for tip in ["right_tcp", "left_tcp"] {
        let arm = Chain::new(&model, "world", tip, &TORSO).unwrap();
        assert!(SphericalArm::of(&arm, &q).is_some(), "{tip}");
        // With the torso free the chain has ten variables: no closed form.
        let with_torso = Chain::new(&model, "world", tip, &[] as &[&str]).unwrap();
        assert!(SphericalArm::of(&with_torso, &q).is_none(), "{tip} with the torso");
    }
    let toy = std::fs::read_to_string(format!("{}/../tests/fixtures/robots/toy.urdf", env!("CARGO_MANIFEST_DIR"))).unwrap();
    let toy = RobotModel::from_urdf_str(&toy).unwrap();
    let chain = Chain::new(&toy, "world", "right_tcp", &[] as &[&str]).unwrap();
    assert!(SphericalArm::of(&chain, &toy.mid_configuration()).is_none());
}

#[test]
fn sweep_solutions_are_exact_within_limits_and_rarely_miss() {
    let model = justin();
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let mut missed = 0;
    let trials = 2000;
    for (i, tip) in ["right_tcp", "left_tcp"].iter().cycle().take(trials).enumerate() {
        let chain = Chain::new(&model, "world", tip, &TORSO).unwrap();
        let mut q = random_q(&model, &mut rng);
        for t in TORSO {
            q[model.variable_id(t).unwrap()] = 0.0;
        }
        let target = chain.tip_pose(&q);
        let arm = SphericalArm::of(&chain, &q).unwrap();
        // Start near a different configuration, as the planner does.
        let near = chain_values(&chain, &random_q(&model, &mut rng));
        let sweep = arm.solutions(&target, &near, 171);
        assert!(!sweep.is_empty(), "trial {i}: a reachable pose has not even a near miss");
        for m in &sweep.near_misses {
            let mut full = q.clone();
            for (c, &v) in chain.variables().iter().enumerate() {
                full[v] = m[c];
            }
            let (dp, dr) = pose_gap(&chain.tip_pose(&full), &target);
            assert!(dp < 1e-9 && dr < 1e-9, "trial {i}: near miss residual {dp} m, {dr} rad");
        }
        let solutions = sweep.solutions;
        if solutions.is_empty() {
            missed += 1;
            continue;
        }
        for s in &solutions {
            let mut full = q.clone();
            for (c, &v) in chain.variables().iter().enumerate() {
                assert!(s[c] >= chain.lower_limits()[c] && s[c] <= chain.upper_limits()[c], "trial {i}: {s:?}");
                full[v] = s[c];
            }
            let (dp, dr) = pose_gap(&chain.tip_pose(&full), &target);
            assert!(dp < 1e-9 && dr < 1e-9, "trial {i}: residual {dp} m, {dr} rad");
        }
        // Nearest `near` first.
        let d = |s: &[f64; 7]| s.iter().zip(&near).map(|(a, b)| (a - b).powi(2)).sum::<f64>();
        assert!(solutions.windows(2).all(|w| d(&w[0]) <= d(&w[1])));
    }
    // A miss is a pose reachable only within one 2-degree step of joint 3.
    let rate = missed as f64 / trials as f64;
    println!("sweep missed {missed} of {trials} reachable poses");
    assert!(rate <= 0.005, "missed {missed} of {trials}");
}

#[test]
fn poses_beyond_the_elbow_range_have_no_solution() {
    let model = justin();
    let q = model.mid_configuration();
    let chain = Chain::new(&model, "world", "right_tcp", &TORSO).unwrap();
    let arm = SphericalArm::of(&chain, &q).unwrap();
    let near = chain_values(&chain, &q);
    // The shoulder is at (0.088, -0.256, 0.484): 1.5 m away is out of reach, and so is a pose
    // whose wrist centre sits on the shoulder (the elbow cannot fold flat).
    let far = Isometry3::from_parts(Translation3::new(1.5, -0.3, 0.1), UnitQuaternion::identity());
    assert!(arm.solutions(&far, &near, 171).is_empty());
    let folded = chain.tip_pose(&q);
    let home_wrist_offset = folded.translation.vector - {
        let axes = chain.joint_axes(&q);
        axes.iter().filter(|a| a.column.is_some()).nth(5).unwrap().point
    };
    let on_shoulder = Isometry3::from_parts(Translation3::from(nalgebra::Vector3::new(0.088, -0.256, 0.484) + home_wrist_offset), folded.rotation);
    assert!(arm.solutions(&on_shoulder, &near, 171).is_empty());
}

#[test]
fn solver_with_the_sweep_solves_random_targets_and_says_unreachable_fast() {
    let model = justin();
    let chain = Chain::new(&model, "world", "right_tcp", &TORSO).unwrap();
    let solver = IkSolver::new(IkParams::default());
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let mut solved = 0;
    let trials = 1000;
    for _ in 0..trials {
        let mut goal = random_q(&model, &mut rng);
        let mut seed = random_q(&model, &mut rng);
        for t in TORSO {
            goal[model.variable_id(t).unwrap()] = 0.0;
            seed[model.variable_id(t).unwrap()] = 0.0;
        }
        let target = chain.tip_pose(&goal);
        match solver.solve(&chain, &target, &seed, None, &mut rng).unwrap() {
            IkOutcome::Solved(s) => {
                let (dp, dr) = pose_gap(&chain.tip_pose(&s.q), &target);
                assert!(dp < 1e-4 && dr < 1e-3);
                solved += 1;
            }
            IkOutcome::NotReachable(_) => {}
        }
    }
    assert!(solved as f64 >= 0.999 * trials as f64, "solved {solved} of {trials}");
}

#[test]
fn a_continuous_third_joint_is_swept_over_one_turn() {
    let urdf = JUSTIN_URDF.replace(r#"<joint name="right_arm_joint3" type="revolute">"#, r#"<joint name="right_arm_joint3" type="continuous">"#);
    assert_ne!(urdf, JUSTIN_URDF);
    let model = RobotModel::from_urdf_str(&urdf).unwrap();
    let chain = Chain::new(&model, "world", "right_tcp", &TORSO).unwrap();
    let j3 = chain.variable_names().iter().position(|n| n == "right_arm_joint3").unwrap();
    assert!(chain.lower_limits()[j3].is_infinite());
    let mut rng = ChaCha8Rng::seed_from_u64(13);
    for _ in 0..200 {
        let mut q: Vec<f64> = model.variables.iter().map(|v| if v.limits[0].is_finite() { rng.gen_range(v.limits[0]..=v.limits[1]) } else { rng.gen_range(-3.0..3.0) }).collect();
        for t in TORSO {
            q[model.variable_id(t).unwrap()] = 0.0;
        }
        let target = chain.tip_pose(&q);
        let arm = SphericalArm::of(&chain, &q).unwrap();
        let sweep = arm.solutions(&target, &chain_values(&chain, &q), 171);
        assert!(!sweep.is_empty());
        for s in sweep.solutions.iter().chain(&sweep.near_misses) {
            assert!(s.iter().all(|v| v.is_finite()));
            let mut full = q.clone();
            for (c, &v) in chain.variables().iter().enumerate() {
                full[v] = s[c];
            }
            let (dp, dr) = pose_gap(&chain.tip_pose(&full), &target);
            assert!(dp < 1e-9 && dr < 1e-9);
        }
    }
}
