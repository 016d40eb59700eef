//! justin.urdf against robot.md: the forward kinematics of the URDF, through
//! `RobotModel::link_poses` and `Chain::tip_pose`, equals robot.md's modified-DH table written
//! out independently here, for 1000 random in-limit configurations, every link frame within
//! 1e-9 m (positions) and 1e-9 (rotation matrix entries).

use std::f64::consts::{FRAC_PI_2, PI};

use clearway::defaults::JUSTIN_URDF;
use clearway::planner::kinematics::Chain;
use clearway::planner::robot_model::RobotModel;
use nalgebra::{Matrix3, Matrix4, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn rot_x(a: f64) -> Matrix4<f64> {
    let (s, c) = a.sin_cos();
    Matrix4::new(1.0, 0.0, 0.0, 0.0, 0.0, c, -s, 0.0, 0.0, s, c, 0.0, 0.0, 0.0, 0.0, 1.0)
}
fn rot_z(a: f64) -> Matrix4<f64> {
    let (s, c) = a.sin_cos();
    Matrix4::new(c, -s, 0.0, 0.0, s, c, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0)
}
fn trans(x: f64, y: f64, z: f64) -> Matrix4<f64> {
    let mut m = Matrix4::identity();
    m[(0, 3)] = x;
    m[(1, 3)] = y;
    m[(2, 3)] = z;
    m
}
/// Craig's modified DH: T = RotX(alpha) TransX(a) RotZ(theta + q) TransZ(d); row [d, theta, a, alpha].
fn dh(row: [f64; 4], q: f64) -> Matrix4<f64> {
    let [d, theta, a, alpha] = row;
    rot_x(alpha) * trans(a, 0.0, 0.0) * rot_z(theta + q) * trans(0.0, 0.0, d)
}
fn homogeneous(r: [[f64; 3]; 3], t: [f64; 3]) -> Matrix4<f64> {
    let mut m = Matrix4::identity();
    for i in 0..3 {
        for j in 0..3 {
            m[(i, j)] = r[i][j];
        }
        m[(i, 3)] = t[i];
    }
    m
}

const TORSO: [[f64; 4]; 4] =
    [[0.1055, 0.0, 0.0, 0.0], [0.0, -FRAC_PI_2, 0.0, -FRAC_PI_2], [0.0, 0.0, 0.3, 0.0], [0.0, 0.0, 0.3, 0.0]];
const RIGHT: [[f64; 4]; 7] = [
    [0.0, 0.0, 0.0, 0.0],
    [0.0, 0.0, 0.0, FRAC_PI_2],
    [0.4, -FRAC_PI_2, 0.0, -FRAC_PI_2],
    [0.0, 0.0, 0.0, FRAC_PI_2],
    [0.39, -PI, 0.0, -FRAC_PI_2],
    [0.0, FRAC_PI_2, 0.0, FRAC_PI_2],
    [0.0, -FRAC_PI_2, 0.0, FRAC_PI_2],
];
const LEFT: [[f64; 4]; 7] = [
    [0.0, 0.0, 0.0, PI],
    [0.0, 0.0, 0.0, FRAC_PI_2],
    [-0.4, -FRAC_PI_2, 0.0, -FRAC_PI_2],
    [0.0, 0.0, 0.0, FRAC_PI_2],
    [-0.39, 0.0, 0.0, -FRAC_PI_2],
    [0.0, FRAC_PI_2, 0.0, -FRAC_PI_2],
    [0.0, -FRAC_PI_2, 0.0, -FRAC_PI_2],
];
/// The TCP turn about its z axis documented in justin.urdf: +90 deg right, -90 deg left.
const TCP_TURN: [f64; 2] = [FRAC_PI_2, -FRAC_PI_2];

/// Every named frame of robot.md for one configuration, as (link name, world pose).
fn reference_frames(q: &dyn Fn(&str) -> f64) -> Vec<(String, Matrix4<f64>)> {
    let c30 = (PI / 6.0).cos();
    let mut out = Vec::new();
    let base_plate = trans(0.0, 0.0, -1.0);
    out.push(("base_plate".to_owned(), base_plate));
    let mut t = base_plate * trans(0.0, 0.0, 0.5884);
    out.push(("torso_base".to_owned(), t));
    let q4 = -q("torso_joint2") - q("torso_joint3");
    let torso_q = [q("torso_joint1"), q("torso_joint2"), q("torso_joint3"), q4];
    let torso_names = ["torso_link1", "torso_link2", "torso_link3", "torso_link4"];
    for i in 0..4 {
        t *= dh(TORSO[i], torso_q[i]);
        out.push((torso_names[i].to_owned(), t));
    }
    let chest = t;
    let mounts = [
        homogeneous([[-c30, 0.0, 0.5], [0.0, 1.0, 0.0], [-0.5, 0.0, -c30]], [0.190, 0.088, -0.256]),
        homogeneous([[c30, 0.0, 0.5], [0.0, 1.0, 0.0], [-0.5, 0.0, c30]], [0.190, 0.088, 0.256]),
    ];
    for (s, side) in ["right", "left"].into_iter().enumerate() {
        let rows = if s == 0 { &RIGHT } else { &LEFT };
        let mut t = chest * mounts[s];
        out.push((format!("{side}_arm_mount"), t));
        for (i, row) in rows.iter().enumerate() {
            t *= dh(*row, q(&format!("{side}_arm_joint{}", i + 1)));
            out.push((format!("{side}_arm_link{}", i + 1), t));
        }
        out.push((format!("{side}_hand"), t));
        let tcp = homogeneous([[-1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, 1.0, 0.0]], [0.0, 0.118, 0.0]);
        out.push((format!("{side}_tcp"), t * tcp * rot_z(TCP_TURN[s])));
    }
    out
}

fn assert_close(name: &str, got: &nalgebra::Isometry3<f64>, want: &Matrix4<f64>) {
    let g = got.to_homogeneous();
    let diff = (g - want).abs().max();
    assert!(diff < 1e-9, "{name}: URDF frame differs from the DH table by {diff:e}\n{g}\n{want}");
}

#[test]
fn shoulder_centres_at_zero_match_robot_md() {
    let model = RobotModel::from_urdf_str(JUSTIN_URDF).unwrap();
    let poses = model.link_poses(&vec![0.0; model.variables.len()]);
    let plate = poses[model.link_id("base_plate").unwrap()].translation.vector;
    for (link, y) in [("right_arm_link1", -0.256), ("left_arm_link1", 0.256)] {
        let p = poses[model.link_id(link).unwrap()].translation.vector - plate;
        assert!((p - Vector3::new(0.088, y, 1.4839)).norm() < 1e-12, "{link} at {p}");
    }
}

#[test]
fn urdf_forward_kinematics_equals_the_dh_table() {
    let model = RobotModel::from_urdf_str(JUSTIN_URDF).unwrap();
    assert_eq!(model.variables.len(), 17, "3 torso + 2 x 7 arm variables");
    let right = Chain::new(&model, "world", "right_tcp", &[] as &[&str]).unwrap();
    let left = Chain::new(&model, "world", "left_tcp", &[] as &[&str]).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(20_061_009);
    for _ in 0..1000 {
        let q: Vec<f64> = model.variables.iter().map(|v| rng.gen_range(v.limits[0]..=v.limits[1])).collect();
        let value = |name: &str| q[model.variable_id(name).unwrap()];
        let poses = model.link_poses(&q);
        for (name, want) in reference_frames(&value) {
            let id = model.link_id(&name).unwrap_or_else(|| panic!("justin.urdf has no link {name}"));
            assert_close(&name, &poses[id], &want);
            if name == "right_tcp" {
                assert_close("right chain tip", &right.tip_pose(&q), &want);
            }
            if name == "left_tcp" {
                assert_close("left chain tip", &left.tip_pose(&q), &want);
            }
        }
    }
}

#[test]
fn every_revolute_limit_is_robot_md_s() {
    let model = RobotModel::from_urdf_str(JUSTIN_URDF).unwrap();
    let deg = PI / 180.0;
    let arm = [(-170.0, 170.0), (-120.0, 120.0), (-170.0, 170.0), (-120.0, 120.0), (-170.0, 170.0), (-45.1, 80.0), (-45.0, 135.0)];
    for side in ["right", "left"] {
        for (i, (lo, hi)) in arm.iter().enumerate() {
            let v = &model.variables[model.variable_id(&format!("{side}_arm_joint{}", i + 1)).unwrap()];
            assert!((v.limits[0] - lo * deg).abs() < 1e-12 && (v.limits[1] - hi * deg).abs() < 1e-12, "{}", v.name);
        }
    }
    let torso = [(-120.0, 120.0), (-90.0, 90.0), (0.0, 135.0)];
    for (i, (lo, hi)) in torso.iter().enumerate() {
        let v = &model.variables[model.variable_id(&format!("torso_joint{}", i + 1)).unwrap()];
        assert!((v.limits[0] - lo * deg).abs() < 1e-12 && (v.limits[1] - hi * deg).abs() < 1e-12, "{}", v.name);
    }
    // The TCP frame's rotation is robot.md's, turned about z: check the z axis is link 7's y axis.
    let poses = model.link_poses(&vec![0.3; model.variables.len()]);
    for side in ["right", "left"] {
        let l7 = poses[model.link_id(&format!("{side}_arm_link7")).unwrap()];
        let tcp = poses[model.link_id(&format!("{side}_tcp")).unwrap()];
        let rel: Matrix3<f64> = (l7.inverse() * tcp).rotation.to_rotation_matrix().into_inner();
        assert!((rel.column(2) - Vector3::y()).norm() < 1e-12);
    }
}
