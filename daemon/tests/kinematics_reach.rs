//! Can Justin's arms reach method.md's grasp poses? For objects of footprint radius 0.035 m on
//! a grid over x in [0.35, 0.80] (step 0.05), y in [-0.50, 0.50] (step 0.10), grasp heights
//! z_g in {0.05, 0.0875, 0.125} above the table and every sector of each arm's region G
//! (alpha = 5 deg), IK from the arm's preferred posture must find the side-grasp TCP pose
//! (TCP z = approach into the object, horizontal; TCP x = world up). The test prints the
//! reachable fractions (per arm; per arm and side of the table; objects with a reachable
//! sector) and asserts them against the values measured when justin.urdf's TCP turn was
//! chosen.

use clearway::defaults::JUSTIN_URDF;
use clearway::planner::arm::Arm;
use clearway::planner::kinematics::{Chain, IkParams, IkSolver};
use clearway::planner::robot_model::RobotModel;
use clearway::planner::robot_spec::RobotSpec;
use nalgebra::{Isometry3, Rotation3, Translation3, UnitQuaternion, Vector2, Vector3};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// method.md's grasp pose for sector angle `phi` of `arm` at an object centred at `c`.
fn grasp_pose(c: Vector2<f64>, radius: f64, phi: f64, z: f64, arm: Arm) -> Isometry3<f64> {
    let y_hat = c.normalize();
    let x_hat = Vector2::new(y_hat.y, -y_hat.x);
    let u = match arm {
        Arm::Right => x_hat * phi.cos() - y_hat * phi.sin(),
        Arm::Left => -x_hat * phi.cos() - y_hat * phi.sin(),
    };
    let p = c + u * (radius + 0.02);
    let z_axis = Vector3::new(-u.x, -u.y, 0.0);
    let x_axis = Vector3::z();
    let y_axis = z_axis.cross(&x_axis);
    let rotation = Rotation3::from_basis_unchecked(&[x_axis, y_axis, z_axis]);
    Isometry3::from_parts(Translation3::new(p.x, p.y, z), UnitQuaternion::from_rotation_matrix(&rotation))
}

#[test]
fn arms_reach_the_side_grasps_over_the_table() {
    let model = RobotModel::from_urdf_str(JUSTIN_URDF).unwrap();
    let spec = RobotSpec::default();
    let solver = IkSolver::new(IkParams::default());
    let xs: Vec<f64> = (0..10).map(|i| 0.35 + 0.05 * i as f64).collect();
    let ys: Vec<f64> = (0..11).map(|i| -0.50 + 0.10 * i as f64).collect();
    let heights = [0.05, 0.0875, 0.125];
    let mut object_reached = vec![false; xs.len() * ys.len()];
    let mut fractions = Vec::new();
    for arm in Arm::BOTH {
        let a = spec.arm(arm);
        let chain = Chain::new(&model, &a.base_link, &a.tip_link, spec.locked_joints()).unwrap();
        let mut preferred = vec![0.0; model.variables.len()];
        for (name, value) in &a.preferred {
            preferred[model.variable_id(name).unwrap()] = *value;
        }
        let (mut total, mut reached) = (0usize, 0usize);
        let (mut own_total, mut own_reached) = (0usize, 0usize);
        for (ix, &x) in xs.iter().enumerate() {
            for (iy, &y) in ys.iter().enumerate() {
                let own_side = match arm {
                    Arm::Right => y <= 0.0,
                    Arm::Left => y >= 0.0,
                };
                for &z in &heights {
                    for i in 0..18 {
                        let phi = (2.5 + 5.0 * i as f64).to_radians();
                        let target = grasp_pose(Vector2::new(x, y), 0.035, phi, z, arm);
                        let mut rng = ChaCha8Rng::seed_from_u64(i as u64);
                        let ok = solver.solve(&chain, &target, &preferred, Some(&preferred), &mut rng).unwrap().solution().is_some();
                        total += 1;
                        reached += usize::from(ok);
                        if own_side {
                            own_total += 1;
                            own_reached += usize::from(ok);
                        }
                        if ok {
                            object_reached[ix * ys.len() + iy] = true;
                        }
                    }
                }
            }
        }
        let all = reached as f64 / total as f64;
        let own = own_reached as f64 / own_total as f64;
        println!("{arm} arm: {reached}/{total} grasp poses reachable ({all:.3}); on its own side of the table {own_reached}/{own_total} ({own:.3})");
        fractions.push((all, own));
    }
    let objects = object_reached.iter().filter(|r| **r).count() as f64 / object_reached.len() as f64;
    println!("objects with a reachable sector for some arm: {objects:.3}");
    for (all, own) in fractions {
        assert!(all > 0.70 && own > 0.80, "reachable fractions {all:.3} / {own:.3}");
    }
    assert!(objects > 0.95, "{objects}");
}
