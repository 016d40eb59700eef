//! The robot's collision bodies: one parry shape per URDF collision element, grouped by link,
//! and the narrow-phase pair tests between posed bodies.

use std::ops::Range;

use nalgebra::{Isometry3, Point3};
use parry3d_f64::query::{self, ClosestPoints};
use parry3d_f64::shape::SharedShape;

use super::broad_phase::{sphere_aabb_gap, sphere_sphere_gap, BoundingSphere};
use super::environment::EnvBody;
use super::error::CollisionError;
use super::shapes::{shape_of_geometry, MeshLoader};
use crate::planner::robot_model::{LinkId, RobotModel};

/// One collision element of a link, prebuilt.
#[derive(Clone)]
pub struct RobotBody {
    /// The link it belongs to.
    pub link: LinkId,
    /// The parry shape, centred on its own frame.
    pub shape: SharedShape,
    /// The shape's pose in the link frame.
    pub local: Isometry3<f64>,
    /// Centre of its bounding sphere in the shape's frame.
    pub sphere_center: Point3<f64>,
    /// Radius of its bounding sphere.
    pub sphere_radius: f64,
}

/// Every collision body of a robot, by link. A "slot" is the index of a link that has
/// collision geometry among such links, in link order.
#[derive(Clone)]
pub struct RobotBodies {
    /// All bodies, grouped by link (each link's bodies contiguous).
    pub bodies: Vec<RobotBody>,
    /// The link of every slot.
    pub slot_links: Vec<LinkId>,
    /// The bodies of every slot.
    pub slot_bodies: Vec<Range<usize>>,
    /// The slot of every link, `None` for links without geometry.
    pub link_slots: Vec<Option<usize>>,
}

/// The robot's bodies posed by one configuration.
#[derive(Debug, Clone, Default)]
pub struct PosedBodies {
    /// World pose of every body's shape.
    pub poses: Vec<Isometry3<f64>>,
    /// World bounding sphere of every body.
    pub spheres: Vec<BoundingSphere>,
}

/// The distance between two shapes that overlap or touch: parry reports 0.
const TOUCHING: f64 = 0.0;

impl RobotBodies {
    /// Builds the shapes of every collision element of `model`.
    pub fn new(model: &RobotModel, meshes: Option<&dyn MeshLoader>) -> Result<Self, CollisionError> {
        let mut bodies = Vec::new();
        let mut slot_links = Vec::new();
        let mut slot_bodies = Vec::new();
        let mut link_slots = vec![None; model.links.len()];
        for (link_id, link) in model.links.iter().enumerate() {
            if link.collisions.is_empty() {
                continue;
            }
            let start = bodies.len();
            for element in &link.collisions {
                let placed = shape_of_geometry(&link.name, &element.origin, &element.geometry, meshes)?;
                let sphere = placed.shape.compute_local_bounding_sphere();
                bodies.push(RobotBody {
                    link: link_id,
                    shape: placed.shape,
                    local: placed.pose,
                    sphere_center: *sphere.center(),
                    sphere_radius: sphere.radius(),
                });
            }
            link_slots[link_id] = Some(slot_links.len());
            slot_links.push(link_id);
            slot_bodies.push(start..bodies.len());
        }
        Ok(Self { bodies, slot_links, slot_bodies, link_slots })
    }

    /// Poses every body from the world poses of the links (`RobotModel::link_poses`).
    pub fn pose(&self, link_poses: &[Isometry3<f64>], out: &mut PosedBodies) {
        out.poses.clear();
        out.spheres.clear();
        for b in &self.bodies {
            let pose = link_poses[b.link] * b.local;
            out.spheres.push(BoundingSphere { center: pose * b.sphere_center, radius: b.sphere_radius });
            out.poses.push(pose);
        }
    }

    /// The distance of two slots when it is below `margin` (the smallest over their bodies),
    /// `None` when the pair keeps the margin. `first_hit` stops at the first body pair found
    /// within the margin instead of looking for the smallest distance.
    pub fn slot_pair_within(&self, posed: &PosedBodies, a: usize, b: usize, margin: f64, first_hit: bool) -> Option<f64> {
        let mut best: Option<f64> = None;
        for i in self.slot_bodies[a].clone() {
            for j in self.slot_bodies[b].clone() {
                if sphere_sphere_gap(&posed.spheres[i], &posed.spheres[j]) >= margin {
                    continue;
                }
                let d = within(&posed.poses[i], &self.bodies[i].shape, &posed.poses[j], &self.bodies[j].shape, margin);
                if let Some(d) = d {
                    if first_hit {
                        return Some(d);
                    }
                    best = Some(best.map_or(d, |x: f64| x.min(d)));
                }
            }
        }
        best
    }

    /// The distance of a slot to an environment body when it is below `margin`.
    pub fn slot_env_within(&self, posed: &PosedBodies, a: usize, env: &EnvBody, margin: f64, first_hit: bool) -> Option<f64> {
        let mut best: Option<f64> = None;
        for i in self.slot_bodies[a].clone() {
            if sphere_aabb_gap(&posed.spheres[i], &env.aabb) >= margin {
                continue;
            }
            if let Some(d) = within(&posed.poses[i], &self.bodies[i].shape, &env.pose, &env.shape, margin) {
                if first_hit {
                    return Some(d);
                }
                best = Some(best.map_or(d, |x: f64| x.min(d)));
            }
        }
        best
    }

    /// The exact distance between two slots (the smallest over their bodies; 0 when they
    /// overlap).
    pub fn slot_pair_distance(&self, posed: &PosedBodies, a: usize, b: usize) -> f64 {
        let mut best = f64::INFINITY;
        for i in self.slot_bodies[a].clone() {
            for j in self.slot_bodies[b].clone() {
                let d = distance(&posed.poses[i], &self.bodies[i].shape, &posed.poses[j], &self.bodies[j].shape);
                best = best.min(d);
            }
        }
        best
    }

    /// The exact distance between a slot and an environment body.
    pub fn slot_env_distance(&self, posed: &PosedBodies, a: usize, env: &EnvBody) -> f64 {
        self.slot_bodies[a]
            .clone()
            .map(|i| distance(&posed.poses[i], &self.bodies[i].shape, &env.pose, &env.shape))
            .fold(f64::INFINITY, f64::min)
    }
}

/// The narrow phase with early exit: the distance when it is below `margin`, else `None`.
///
/// parry's `closest_points` with `max_dist = margin` stops GJK as soon as the shapes are proven
/// farther apart than the margin.
fn within(p1: &Isometry3<f64>, s1: &SharedShape, p2: &Isometry3<f64>, s2: &SharedShape, margin: f64) -> Option<f64> {
    match query::closest_points(p1, &**s1, p2, &**s2, margin) {
        Ok(ClosestPoints::Intersecting) => Some(TOUCHING),
        Ok(ClosestPoints::WithinMargin(a, b)) => {
            let d = (a - b).norm();
            (d < margin).then_some(d)
        }
        Ok(ClosestPoints::Disjoint) => None,
        // Every shape built here is convex and supported; were a pair ever unsupported, it
        // would count as touching rather than as free.
        Err(_) => Some(TOUCHING),
    }
}

/// The exact distance between two shapes (0 when they overlap).
///
/// Taken from the world-frame witness points of `closest_points` rather than from
/// `query::distance`: parry 0.25's `distance` for two cuboids transforms the second witness
/// point twice and reports wrong distances (a box 0.006 m from the table came out 0.18 m).
fn distance(p1: &Isometry3<f64>, s1: &SharedShape, p2: &Isometry3<f64>, s2: &SharedShape) -> f64 {
    match query::closest_points(p1, &**s1, p2, &**s2, f64::MAX) {
        Ok(ClosestPoints::WithinMargin(a, b)) => (a - b).norm(),
        Ok(ClosestPoints::Intersecting) => TOUCHING,
        Ok(ClosestPoints::Disjoint) | Err(_) => query::distance(p1, &**s1, p2, &**s2).unwrap_or(TOUCHING),
    }
}
