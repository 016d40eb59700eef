//! Chains, Jacobians, IK and their error paths on justin.urdf and small hand-written URDFs.

mod support;

use clearway::defaults::JUSTIN_URDF;
use clearway::planner::arm::Arm;
use clearway::planner::kinematics::{Chain, IkOutcome, IkParams, IkSolver, KinematicsError};
use clearway::planner::robot_model::{RobotModel, RobotModelError};
use clearway::planner::robot_spec::RobotSpec;
use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3, Vector6};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use support::{justin_model as justin, random_q};

const TORSO: [&str; 3] = ["torso_joint1", "torso_joint2", "torso_joint3"];

/// The Jacobian column by central differences of the tip pose (linear; angular from the
/// rotation vector of R(q + h) R(q - h)^T).
fn numeric_column(chain: &Chain, q: &[f64], variable: usize) -> Vector6<f64> {
    let h = 1e-6;
    let (mut qp, mut qm) = (q.to_vec(), q.to_vec());
    qp[variable] += h;
    qm[variable] -= h;
    let (tp, tm) = (chain.tip_pose(&qp), chain.tip_pose(&qm));
    let lin = (tp.translation.vector - tm.translation.vector) / (2.0 * h);
    let ang = (tp.rotation * tm.rotation.inverse()).scaled_axis() / (2.0 * h);
    Vector6::new(lin.x, lin.y, lin.z, ang.x, ang.y, ang.z)
}

#[test]
fn arm_chain_variables_and_tip_match_the_tree() {
    let model = justin();
    let chain = Chain::new(&model, "world", "right_tcp", &TORSO).unwrap();
    let names: Vec<String> = (1..=7).map(|i| format!("right_arm_joint{i}")).collect();
    assert_eq!(chain.variable_names(), names.as_slice());
    for (k, &v) in chain.variables().iter().enumerate() {
        assert_eq!(model.variables[v].name, names[k]);
    }
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    for _ in 0..100 {
        let q = random_q(&model, &mut rng);
        let tip = chain.tip_pose(&q);
        let tree = model.link_poses(&q)[model.link_id("right_tcp").unwrap()];
        assert!((tip.to_homogeneous() - tree.to_homogeneous()).abs().max() < 1e-12);
    }
}

#[test]
fn jacobian_equals_finite_differences_with_and_without_the_torso() {
    let model = justin();
    let mut rng = ChaCha8Rng::seed_from_u64(2);
    for locked in [&TORSO[..], &[][..]] {
        for tip in ["right_tcp", "left_tcp"] {
            let chain = Chain::new(&model, "world", tip, locked).unwrap();
            assert_eq!(chain.variables().len(), 7 + 3 * usize::from(locked.is_empty()));
            for _ in 0..50 {
                let q = random_q(&model, &mut rng);
                let (pose, jac) = chain.jacobian(&q);
                assert_eq!(pose, chain.tip_pose(&q));
                for (c, &v) in chain.variables().iter().enumerate() {
                    let numeric = numeric_column(&chain, &q, v);
                    let diff = (jac.column(c) - numeric).abs().max();
                    assert!(diff < 1e-6, "{tip} column {c}: {diff:e}");
                }
            }
        }
    }
}

#[test]
fn mimic_joints_add_into_their_leader_column() {
    // torso_joint4a = -torso_joint2, torso_joint4b = -torso_joint3: the chest stays upright,
    // so the torso's pitch joints move the shoulders without turning them.
    let model = justin();
    let chain = Chain::new(&model, "world", "right_arm_mount", &[] as &[&str]).unwrap();
    let names: Vec<&str> = chain.variable_names().iter().map(String::as_str).collect();
    assert_eq!(names, TORSO);
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    for _ in 0..20 {
        let q = random_q(&model, &mut rng);
        let (_, jac) = chain.jacobian(&q);
        for c in 1..3 {
            assert!(jac.fixed_view::<3, 1>(3, c).norm() < 1e-12, "pitch column {c} has an angular part");
            assert!(jac.fixed_view::<3, 1>(0, c).norm() > 0.1);
        }
    }
}

fn solve(chain: &Chain, target: &Isometry3<f64>, seed: &[f64], preferred: Option<&[f64]>, rng_seed: u64) -> IkOutcome {
    IkSolver::new(IkParams::default())
        .solve(chain, target, seed, preferred, &mut ChaCha8Rng::seed_from_u64(rng_seed))
        .unwrap()
}

#[test]
fn ik_reaches_random_reachable_targets_and_only_moves_chain_variables() {
    let model = justin();
    let params = IkParams::default();
    let mut rng = ChaCha8Rng::seed_from_u64(4);
    for (tip, locked) in [("right_tcp", &TORSO[..]), ("left_tcp", &TORSO[..]), ("right_tcp", &[][..])] {
        let chain = Chain::new(&model, "world", tip, locked).unwrap();
        let seed = random_q(&model, &mut rng);
        let mut solved = 0;
        for _ in 0..200 {
            let mut q = seed.clone();
            for (k, &v) in chain.variables().iter().enumerate() {
                q[v] = rng.gen_range(chain.lower_limits()[k]..=chain.upper_limits()[k]);
            }
            let target = chain.tip_pose(&q);
            if let IkOutcome::Solved(s) = solve(&chain, &target, &seed, None, 9) {
                solved += 1;
                let reached = chain.tip_pose(&s.q);
                assert!((reached.translation.vector - target.translation.vector).norm() < params.position_tolerance);
                assert!(reached.rotation.angle_to(&target.rotation) < params.orientation_tolerance);
                for (i, v) in model.variables.iter().enumerate() {
                    match chain.variables().iter().position(|&c| c == i) {
                        Some(_) => assert!(s.q[i] >= v.limits[0] && s.q[i] <= v.limits[1], "{} out of limits", v.name),
                        None => assert_eq!(s.q[i], seed[i], "{} is not a chain variable but moved", v.name),
                    }
                }
            }
        }
        assert!(solved >= 199, "{tip} with {} locked: solved {solved} of 200", locked.len());
    }
}

#[test]
fn ik_is_a_pure_function_of_its_inputs() {
    let model = justin();
    let chain = Chain::new(&model, "world", "left_tcp", &TORSO).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let seed = model.mid_configuration();
    for _ in 0..20 {
        let target = chain.tip_pose(&random_q(&model, &mut rng));
        let a = solve(&chain, &target, &seed, Some(&seed), 11);
        let b = solve(&chain, &target, &seed, Some(&seed), 11);
        assert_eq!(a, b);
    }
}

#[test]
fn unreachable_pose_reports_the_best_residual() {
    let model = justin();
    let chain = Chain::new(&model, "world", "right_tcp", &TORSO).unwrap();
    let far = Isometry3::from_parts(Translation3::new(2.0, -0.3, 0.1), UnitQuaternion::identity());
    // The torso stays at its seed value: upright.
    let mut seed = model.mid_configuration();
    for joint in TORSO {
        seed[model.variable_id(joint).unwrap()] = 0.0;
    }
    // With the closed-form sweep the pose is known unreachable after the seed's attempt;
    // without it every random restart is spent.
    for (sweep, restarts) in [(171, 0), (0, 3)] {
        let params = IkParams { max_restarts: 3, free_joint_samples: sweep, ..IkParams::default() };
        let outcome = IkSolver::new(params.clone())
            .solve(&chain, &far, &seed, None, &mut ChaCha8Rng::seed_from_u64(1))
            .unwrap();
        let IkOutcome::NotReachable(failure) = &outcome else { panic!("a point 1.9 m from the shoulder was reached") };
        // The arm is 0.908 m long from the shoulder at (0.088, -0.256, 0.484) to the TCP.
        let shoulder = Vector3::new(0.088, -0.256, 0.484);
        let gap = (Vector3::new(2.0, -0.3, 0.1) - shoulder).norm() - (0.4 + 0.39 + 0.118);
        assert!(failure.position_error >= gap - 1e-9 && failure.position_error < gap + 0.05, "{}", failure.position_error);
        assert_eq!(failure.restarts, restarts);
        assert!(failure.iterations <= (restarts + 1) * params.max_iterations);
        assert!(matches!(outcome.into_result(), Err(KinematicsError::Unreachable { .. })));
    }
}

#[test]
fn chain_errors_are_typed() {
    let model = justin();
    assert!(matches!(
        Chain::new(&model, "world", "nowhere", &TORSO),
        Err(KinematicsError::UnknownLink { role: "tip", .. })
    ));
    assert!(matches!(
        Chain::new(&model, "nowhere", "right_tcp", &TORSO),
        Err(KinematicsError::UnknownLink { role: "base", .. })
    ));
    assert!(matches!(
        Chain::new(&model, "right_tcp", "world", &TORSO),
        Err(KinematicsError::TipNotBelowBase { .. })
    ));
    assert!(matches!(
        Chain::new(&model, "left_tcp", "right_tcp", &TORSO),
        Err(KinematicsError::TipNotBelowBase { .. })
    ));
    assert!(matches!(
        Chain::new(&model, "world", "right_tcp", &["torso_joint4a"]),
        Err(KinematicsError::UnknownJoint { .. })
    ));
    assert!(matches!(Chain::new(&model, "world", "base_plate", &TORSO), Err(KinematicsError::NoVariables { .. })));
    let chain = Chain::new(&model, "world", "right_tcp", &TORSO).unwrap();
    let solver = IkSolver::new(IkParams::default());
    let err = solver.solve(&chain, &Isometry3::identity(), &[0.0; 3], None, &mut ChaCha8Rng::seed_from_u64(0));
    assert_eq!(err, Err(KinematicsError::ConfigurationLength { got: 3, expected: 17 }));

    // URDF-level errors come through as KinematicsError::Model.
    let malformed = RobotModel::from_urdf_str("<robot name='x'><link name='a'>").map_err(KinematicsError::from);
    assert!(matches!(malformed, Err(KinematicsError::Model(RobotModelError::Malformed { .. }))));
    let looped = JUSTIN_URDF.replace(
        r#"<parent link="world"/><child link="base_plate"/>"#,
        r#"<parent link="right_tcp"/><child link="base_plate"/>"#,
    );
    assert_ne!(looped, JUSTIN_URDF);
    let err = RobotModel::from_urdf_str(&looped).map_err(KinematicsError::from).unwrap_err();
    assert!(matches!(err, KinematicsError::Model(RobotModelError::NotATree { .. })), "{err}");
}

#[test]
fn robot_spec_default_is_justin_and_its_postures_are_within_limits() {
    let model = justin();
    let spec = RobotSpec::default();
    assert_eq!(spec.locked_joints(), TORSO.map(String::from).as_slice());
    for arm in Arm::BOTH {
        let a = spec.arm(arm);
        let chain = spec.chain(&model, arm).unwrap();
        assert_eq!(chain.tip(), format!("{arm}_tcp"));
        assert_eq!(a.hand_links, vec![format!("{arm}_hand")]);
        for posture in [&a.rest, &a.preferred] {
            assert_eq!(posture.len(), 7);
            for (name, value) in posture {
                let v = &model.variables[model.variable_id(name).unwrap()];
                assert!(*value > v.limits[0] && *value < v.limits[1], "{name} = {value}");
            }
        }
    }
    // Config may omit anything; unknown fields are refused.
    let parsed: RobotSpec = serde_json::from_str(r#"{"torso": {"in_chain": true}}"#).unwrap();
    assert!(parsed.torso.in_chain && parsed.torso.joints.len() == 3 && parsed.right == spec.right);
    assert!(serde_json::from_str::<RobotSpec>(r#"{"torsoo": {}}"#).is_err());
    let params: IkParams = serde_json::from_str(r#"{"max_restarts": 5}"#).unwrap();
    assert_eq!(params, IkParams { max_restarts: 5, ..IkParams::default() });
    assert!(serde_json::from_str::<IkParams>(r#"{"tolerance": 1}"#).is_err());
}

#[test]
fn rest_postures_hang_beside_the_torso_below_the_table_and_mirror_each_other() {
    let model = justin();
    let spec = RobotSpec::default();
    let q = spec.rest_configuration(&model).unwrap();
    let preferred = spec.preferred_configuration(&model, Arm::Left).unwrap();
    for (i, v) in model.variables.iter().enumerate() {
        if v.name.starts_with("left_arm") {
            assert_eq!(preferred[i], spec.left.preferred[&v.name]);
        } else {
            assert_eq!(preferred[i], q[i], "{}", v.name);
        }
    }
    let mut broken = spec.clone();
    broken.right.rest.insert("right_arm_joint8".into(), 0.0);
    assert!(matches!(broken.rest_configuration(&model), Err(KinematicsError::UnknownJoint { .. })));
    let poses = model.link_poses(&q);
    for link in ["arm_link3", "arm_link5", "hand", "tcp"] {
        let r = poses[model.link_id(&format!("right_{link}")).unwrap()].translation.vector;
        let l = poses[model.link_id(&format!("left_{link}")).unwrap()].translation.vector;
        assert!((r - Vector3::new(l.x, -l.y, l.z)).norm() < 1e-12, "{link} not mirrored");
        assert!(r.y < -0.25, "right {link} at {r} is not beside the torso");
    }
    // Wrist and hand below the table top (z < -0.05) and behind its front edge (x < 0.30).
    for link in ["right_arm_link5", "right_tcp"] {
        let p = poses[model.link_id(link).unwrap()].translation.vector;
        assert!(p.z < -0.15 && p.x < 0.30, "{link} at {p}");
    }
}

#[test]
fn link_poses_near_a_reference_and_single_link_poses_equal_link_poses_bit_for_bit() {
    let model = justin();
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let right: Vec<usize> = (1..=7).map(|i| model.variable_id(&format!("right_arm_joint{i}")).unwrap()).collect();
    for trial in 0..200 {
        let reference = random_q(&model, &mut rng);
        let reference_poses = model.link_poses(&reference);
        let other = random_q(&model, &mut rng);
        // One arm moved (what the planner asks), the torso moved (everything below it), or
        // nothing moved.
        let mut q = reference.clone();
        match trial % 3 {
            0 => right.iter().for_each(|&v| q[v] = other[v]),
            1 => q[model.variable_id("torso_joint2").unwrap()] = other[model.variable_id("torso_joint2").unwrap()],
            _ => {}
        }
        let near = model.link_poses_near(&q, &reference, &reference_poses);
        let full = model.link_poses(&q);
        for (l, (a, b)) in near.iter().zip(&full).enumerate() {
            assert_eq!(a.to_homogeneous(), b.to_homogeneous(), "trial {trial}: link {}", model.links[l].name);
            // One link alone, composed down its own path, is the same pose too.
            assert_eq!(model.link_pose(&q, l).to_homogeneous(), b.to_homogeneous(), "trial {trial}: link {} alone", model.links[l].name);
        }
    }
}
