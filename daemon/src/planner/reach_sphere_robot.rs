//! A simple robot behind [`RobotOracle`], for tests and benchmarks of the planning core: each
//! arm is a free-floating hand whose TCP may be anywhere within a reach sphere around its
//! shoulder, joined to the shoulder by a forearm capsule.
//!
//! Its configuration is, per arm, the TCP position and rotation vector (six variables), so
//! inverse kinematics is exact and forward kinematics is its inverse; collision distances are
//! parry's, between the hand ball, the forearm capsule, the table box and upright cylinders
//! (a box object is taken as its footprint's circumscribed cylinder). It is deliberately not
//! the URDF robot: it lets the core's logic be tested on a robot whose every answer can be
//! checked by hand.

use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use parry3d_f64::query::distance;
use parry3d_f64::shape::{Ball, Capsule, Cuboid, Cylinder, Shape as ParryShape};

use super::arm::Arm;
use super::robot_oracle::{Contact, Obstacle, ObstacleScene, RobotOracle};

/// The reach-sphere robot's dimensions.
#[derive(Debug, Clone, PartialEq)]
pub struct ReachSphereRobot {
    /// Shoulder centres (right, left), world frame.
    pub shoulders: [Vector3<f64>; 2],
    /// Largest shoulder-to-TCP distance, metres.
    pub reach: f64,
    /// Radius of the hand ball centred on the TCP.
    pub hand_radius: f64,
    /// Radius of the forearm capsule from the shoulder to the wrist.
    pub forearm_radius: f64,
    /// Wrist distance behind the TCP, against the TCP z axis.
    pub wrist_offset: f64,
    /// Rest TCP poses (right, left).
    pub rest: [Isometry3<f64>; 2],
    names: Vec<String>,
}

impl Default for ReachSphereRobot {
    /// Shoulders 0.48 m above the table at y = -+0.25, reach 0.85 m, hand r 0.03, forearm r
    /// 0.03, rests beside the torso behind the table edge.
    fn default() -> Self {
        let names = ["right", "left"]
            .iter()
            .flat_map(|arm| ["x", "y", "z", "rx", "ry", "rz"].iter().map(move |v| format!("{arm}_tcp_{v}")))
            .collect();
        Self {
            shoulders: [Vector3::new(0.0, -0.25, 0.48), Vector3::new(0.0, 0.25, 0.48)],
            reach: 0.85,
            hand_radius: 0.03,
            forearm_radius: 0.03,
            wrist_offset: 0.12,
            rest: [
                Isometry3::from_parts(Translation3::new(0.05, -0.6, 0.3), UnitQuaternion::identity()),
                Isometry3::from_parts(Translation3::new(0.05, 0.6, 0.3), UnitQuaternion::identity()),
            ],
            names,
        }
    }
}

/// Bounds of every position variable, metres.
const POSITION_LIMIT: f64 = 2.0;
/// Bounds of every rotation-vector variable, radians.
const ROTATION_LIMIT: f64 = 4.0;

fn slot(arm: Arm) -> usize {
    match arm {
        Arm::Right => 0,
        Arm::Left => 1,
    }
}

/// A link of the simple arm: (name, is hand, pose, shape).
type Link = (String, bool, Isometry3<f64>, Box<dyn ParryShape>);

impl ReachSphereRobot {
    fn write_pose(q: &mut [f64], arm: Arm, pose: &Isometry3<f64>) {
        let o = 6 * slot(arm);
        let t = pose.translation.vector;
        let r = pose.rotation.scaled_axis();
        q[o..o + 6].copy_from_slice(&[t.x, t.y, t.z, r.x, r.y, r.z]);
    }

    fn read_pose(q: &[f64], arm: Arm) -> Isometry3<f64> {
        let o = 6 * slot(arm);
        Isometry3::from_parts(
            Translation3::new(q[o], q[o + 1], q[o + 2]),
            UnitQuaternion::from_scaled_axis(Vector3::new(q[o + 3], q[o + 4], q[o + 5])),
        )
    }

    /// The arm's links at `q`: (name, is hand, pose, shape).
    fn links(&self, q: &[f64], arm: Arm) -> [Link; 2] {
        let tcp = Self::read_pose(q, arm);
        let wrist = tcp.translation.vector - tcp.rotation * Vector3::z() * self.wrist_offset;
        let shoulder = self.shoulders[slot(arm)];
        [
            (format!("{arm}_hand"), true, Isometry3::from_parts(tcp.translation, UnitQuaternion::identity()), Box::new(Ball::new(self.hand_radius))),
            (
                format!("{arm}_forearm"),
                false,
                Isometry3::identity(),
                Box::new(Capsule::new(Point3::from(shoulder), Point3::from(wrist), self.forearm_radius)),
            ),
        ]
    }
}

fn upright_cylinder(o: &super::world::Object) -> (Isometry3<f64>, Cylinder) {
    let h = o.shape.height();
    // parry's cylinder runs along its y axis: turn it upright.
    let pose = Isometry3::from_parts(
        Translation3::new(o.position[0], o.position[1], o.position[2] + 0.5 * h),
        UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::FRAC_PI_2),
    );
    (pose, Cylinder::new(0.5 * h, o.footprint_radius()))
}

impl RobotOracle for ReachSphereRobot {
    fn variable_names(&self) -> &[String] {
        &self.names
    }

    fn rest_configuration(&self) -> Vec<f64> {
        let mut q = vec![0.0; 12];
        for arm in Arm::BOTH {
            Self::write_pose(&mut q, arm, &self.rest[slot(arm)]);
        }
        q
    }

    fn arm_variables(&self, arm: Arm) -> Vec<usize> {
        let o = 6 * slot(arm);
        (o..o + 6).collect()
    }

    fn solve_ik(&self, arm: Arm, tcp: &Isometry3<f64>, seed: &[f64]) -> Option<Vec<f64>> {
        if seed.len() != 12 || (tcp.translation.vector - self.shoulders[slot(arm)]).norm() > self.reach {
            return None;
        }
        let mut q = seed.to_vec();
        Self::write_pose(&mut q, arm, tcp);
        Some(q)
    }

    fn tcp_pose(&self, arm: Arm, q: &[f64]) -> Isometry3<f64> {
        Self::read_pose(q, arm)
    }

    fn within_limits(&self, q: &[f64]) -> bool {
        q.len() == 12
            && q.chunks(6).all(|c| c[..3].iter().all(|v| v.abs() <= POSITION_LIMIT) && c[3..].iter().all(|v| v.abs() <= ROTATION_LIMIT))
    }

    fn collisions(&self, q: &[f64], scene: &ObstacleScene, margin: f64) -> Vec<Contact> {
        let mut contacts = Vec::new();
        let arms = [self.links(q, Arm::Right), self.links(q, Arm::Left)];
        // Broad phase: bounding spheres, which never hide a contact; then parry's distance.
        let near = |p1: &Isometry3<f64>, s1: &dyn ParryShape, p2: &Isometry3<f64>, s2: &dyn ParryShape| {
            let (b1, b2) = (s1.compute_bounding_sphere(p1), s2.compute_bounding_sphere(p2));
            if (b1.center - b2.center).norm() - b1.radius - b2.radius >= margin {
                return false;
            }
            distance(p1, s1, p2, s2).map(|d| d < margin).unwrap_or(true)
        };
        for (a, links) in Arm::BOTH.iter().zip(&arms) {
            for (name, hand, pose, shape) in links {
                let contact = |obstacle| Contact { link: name.clone(), hand_of: hand.then_some(*a), obstacle };
                if let Some(t) = &scene.table {
                    let half = Vector3::new(0.5 * (t.x[1] - t.x[0]), 0.5 * (t.y[1] - t.y[0]), 0.5 * t.thickness);
                    let centre = Isometry3::translation(0.5 * (t.x[0] + t.x[1]), 0.5 * (t.y[0] + t.y[1]), -0.5 * t.thickness);
                    if near(pose, shape.as_ref(), &centre, &Cuboid::new(half)) {
                        contacts.push(contact(Obstacle::Table));
                    }
                }
                // The objects, and what the other hand holds (the holding arm holds its own).
                let on_table = scene.objects.iter().map(|o| (o, Obstacle::Object as fn(String) -> Obstacle));
                let held = scene.held.iter().filter(|(holder, _)| holder != a).map(|(_, o)| (o, Obstacle::Held as fn(String) -> Obstacle));
                for (o, obstacle) in on_table.chain(held) {
                    let (op, oc) = upright_cylinder(o);
                    if near(pose, shape.as_ref(), &op, &oc) {
                        contacts.push(contact(obstacle(o.id.clone())));
                    }
                }
            }
        }
        // The two arms against each other.
        for (n1, _, p1, s1) in &arms[0] {
            for (n2, _, p2, s2) in &arms[1] {
                if near(p1, s1.as_ref(), p2, s2.as_ref()) {
                    contacts.push(Contact { link: n1.clone(), hand_of: None, obstacle: Obstacle::RobotLink(n2.clone()) });
                }
            }
        }
        contacts.sort();
        contacts.dedup();
        contacts
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::planner::world::{Object, Shape, Table};
    use std::collections::BTreeMap;

    #[test]
    fn ik_is_exact_inside_the_reach_and_refused_outside() {
        let r = ReachSphereRobot::default();
        let rest = r.rest_configuration();
        let pose = Isometry3::from_parts(Translation3::new(0.5, -0.3, 0.1), UnitQuaternion::from_euler_angles(0.1, 0.2, 0.3));
        let q = r.solve_ik(Arm::Right, &pose, &rest).unwrap();
        assert!(r.within_limits(&q));
        assert_eq!(q[6..], rest[6..]);
        let back = r.tcp_pose(Arm::Right, &q);
        assert!((back.translation.vector - pose.translation.vector).norm() < 1e-12);
        assert!(back.rotation.angle_to(&pose.rotation) < 1e-12);
        let far = Isometry3::translation(1.2, -0.3, 0.1);
        assert!(r.solve_ik(Arm::Right, &far, &rest).is_none());
    }

    #[test]
    fn rest_is_free_and_the_hand_touches_a_near_cylinder() {
        let r = ReachSphereRobot::default();
        let rest = r.rest_configuration();
        let cup = Object {
            id: "cup".into(),
            label: "cup".into(),
            attributes: BTreeMap::new(),
            movable: true,
            position: [0.5, -0.3, 0.0],
            shape: Shape::Cylinder { radius: 0.04, height: 0.1 },
        };
        let scene = ObstacleScene::new(Some(Table::default()), vec![cup]);
        assert!(r.collisions(&rest, &scene, 0.01).is_empty());
        // TCP 0.02 m off the cup's side: the hand ball (r 0.03) reaches into it.
        let side = Isometry3::from_parts(Translation3::new(0.5, -0.36, 0.05), UnitQuaternion::identity());
        let q = r.solve_ik(Arm::Right, &side, &rest).unwrap();
        let c = r.collisions(&q, &scene, 0.01);
        assert!(c.iter().any(|c| c.is_allowed_hand_touch(Arm::Right, "cup")), "{c:?}");
        assert!(r.is_free(&q, &scene, 0.01, Some((Arm::Right, "cup"))) || c.iter().any(|c| c.hand_of.is_none()));
    }
}
