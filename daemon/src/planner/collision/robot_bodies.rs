//! The robot's collision bodies: one parry shape per URDF collision element, grouped by link,
//! and the narrow-phase pair tests between posed bodies.

use std::ops::Range;

use nalgebra::{Isometry3, Point3};
use parry3d_f64::query::{self, ClosestPoints};
use parry3d_f64::shape::SharedShape;

use parry3d_f64::bounding_volume::{Aabb, BoundingVolume};

use super::broad_phase::{aabb_aabb_gap, aabb_of, sphere_aabb_gap, sphere_sphere_gap, BoundingSphere};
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
#[derive(Debug, Clone, Default, PartialEq)]
pub struct PosedBodies {
    /// World pose of every body's shape.
    pub poses: Vec<Isometry3<f64>>,
    /// World bounding sphere of every body.
    pub spheres: Vec<BoundingSphere>,
    /// World AABB of every body. Computed with the poses (a few dozen operations per body), so
    /// that posed bodies can be shared by many queries without being changed.
    pub aabbs: Vec<Aabb>,
}

/// One slot's bodies posed by a link pose alone ([`RobotBodies::slot_posed_at`]).
#[derive(Debug, Clone, PartialEq)]
pub struct PosedSlot {
    slot: usize,
    bodies: PosedBodies,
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
        out.aabbs.clear();
        out.poses.reserve(self.bodies.len());
        out.spheres.reserve(self.bodies.len());
        out.aabbs.reserve(self.bodies.len());
        for b in &self.bodies {
            let pose = link_poses[b.link] * b.local;
            out.spheres.push(BoundingSphere { center: pose * b.sphere_center, radius: b.sphere_radius });
            out.aabbs.push(aabb_of(&b.shape, &pose));
            out.poses.push(pose);
        }
    }

    /// Re-poses, in `out` (the bodies posed at some configuration), the bodies of the links
    /// marked in `moved` from `link_poses`; the other bodies keep their poses and boxes.
    pub fn repose(&self, link_poses: &[Isometry3<f64>], moved: &[bool], out: &mut PosedBodies) {
        for (i, b) in self.bodies.iter().enumerate() {
            if moved[b.link] {
                let pose = link_poses[b.link] * b.local;
                out.spheres[i] = BoundingSphere { center: pose * b.sphere_center, radius: b.sphere_radius };
                out.poses[i] = pose;
                out.aabbs[i] = aabb_of(&b.shape, &pose);
            }
        }
    }

    /// The distance of two slots when it is below `margin` (the smallest over their bodies),
    /// `None` when the pair keeps the margin. Bounding spheres, then AABBs, prove most pairs
    /// free before the narrow phase. `first_hit` stops at the first body pair found
    /// within the margin instead of looking for the smallest distance.
    pub fn slot_pair_within(&self, posed: &PosedBodies, a: usize, b: usize, margin: f64, first_hit: bool) -> Option<f64> {
        let mut best: Option<f64> = None;
        for i in self.slot_bodies[a].clone() {
            for j in self.slot_bodies[b].clone() {
                if sphere_sphere_gap(&posed.spheres[i], &posed.spheres[j]) >= margin {
                    continue;
                }
                if aabb_aabb_gap(&posed.aabbs[i], &posed.aabbs[j]) >= margin {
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

    /// The box around every body of slot `a` (the union of their AABBs).
    ///
    /// A pass over the environment tests it against each body's box before the slot's bodies
    /// one by one, and a pass over the robot's own pairs tests two slots' boxes before their
    /// bodies' pairs: its gap to a box is at most every body's (each body's box lies inside
    /// it, and min, max, subtraction, squares and sqrt all round monotonically), so a gap at
    /// or above the margin skips exactly the pairs the per-body tests would, at the cost of
    /// one test instead of one or two per body or pair of bodies.
    pub fn slot_aabb(&self, posed: &PosedBodies, a: usize) -> Aabb {
        Self::union_of(&posed.aabbs[self.slot_bodies[a].clone()])
    }

    /// [`RobotBodies::slot_aabb`] for one slot posed alone.
    pub fn posed_slot_aabb(&self, posed: &PosedSlot) -> Aabb {
        Self::union_of(&posed.bodies.aabbs)
    }

    fn union_of(aabbs: &[Aabb]) -> Aabb {
        aabbs.iter().copied().reduce(|a, b| a.merged(&b)).expect("a slot has bodies")
    }

    /// Whether some body of slot `a` may come within `margin` of the box `aabb` (false proves
    /// every body inside the box farther than the margin).
    pub fn slot_near_box(&self, posed: &PosedBodies, a: usize, aabb: &Aabb, margin: f64) -> bool {
        self.near_box_with(posed, |i| i, a, aabb, margin)
    }

    /// The bodies of slot `a` posed with its link at `link_pose`: a link placed without a
    /// configuration (a hand posed from a TCP pose).
    pub fn slot_posed_at(&self, a: usize, link_pose: &Isometry3<f64>) -> PosedSlot {
        let count = self.slot_bodies[a].len();
        let mut bodies = PosedBodies { poses: Vec::with_capacity(count), spheres: Vec::with_capacity(count), aabbs: Vec::with_capacity(count) };
        for b in &self.bodies[self.slot_bodies[a].clone()] {
            let pose = link_pose * b.local;
            bodies.spheres.push(BoundingSphere { center: pose * b.sphere_center, radius: b.sphere_radius });
            bodies.aabbs.push(aabb_of(&b.shape, &pose));
            bodies.poses.push(pose);
        }
        PosedSlot { slot: a, bodies }
    }

    /// [`RobotBodies::slot_near_box`] for one slot posed alone.
    pub fn posed_slot_near_box(&self, posed: &PosedSlot, aabb: &Aabb, margin: f64) -> bool {
        let first = self.slot_bodies[posed.slot].start;
        self.near_box_with(&posed.bodies, |i| i - first, posed.slot, aabb, margin)
    }

    /// [`RobotBodies::slot_env_within`] (the first body found within the margin) for one
    /// slot posed alone.
    pub fn posed_slot_env_within(&self, posed: &PosedSlot, env: &EnvBody, margin: f64) -> Option<f64> {
        let first = self.slot_bodies[posed.slot].start;
        self.env_within_with(&posed.bodies, |i| i - first, posed.slot, env, margin, true)
    }

    /// How far from its link frame's origin the bodies of slot `a` reach: a point of them
    /// moves by at most the link's displacement plus its rotation angle times this.
    pub fn slot_extent(&self, a: usize) -> f64 {
        self.slot_bodies[a]
            .clone()
            .map(|i| (self.bodies[i].local * self.bodies[i].sphere_center).coords.norm() + self.bodies[i].sphere_radius)
            .fold(0.0, f64::max)
    }

    /// The distance of a slot to an environment body when it is below `margin`.
    pub fn slot_env_within(&self, posed: &PosedBodies, a: usize, env: &EnvBody, margin: f64, first_hit: bool) -> Option<f64> {
        self.env_within_with(posed, |i| i, a, env, margin, first_hit)
    }

    /// [`RobotBodies::slot_near_box`] with body `i` of slot `a` at `posed[at(i)]`.
    #[inline(always)]
    fn near_box_with(&self, posed: &PosedBodies, at: impl Fn(usize) -> usize, a: usize, aabb: &Aabb, margin: f64) -> bool {
        self.slot_bodies[a].clone().any(|i| sphere_aabb_gap(&posed.spheres[at(i)], aabb) < margin)
    }

    /// [`RobotBodies::slot_env_within`] with body `i` of slot `a` at `posed[at(i)]`: one
    /// body of code for bodies posed by a configuration and for a slot posed alone.
    #[inline(always)]
    fn env_within_with(&self, posed: &PosedBodies, at: impl Fn(usize) -> usize, a: usize, env: &EnvBody, margin: f64, first_hit: bool) -> Option<f64> {
        let mut best: Option<f64> = None;
        for i in self.slot_bodies[a].clone() {
            let n = at(i);
            if sphere_aabb_gap(&posed.spheres[n], &env.aabb) >= margin {
                continue;
            }
            if aabb_aabb_gap(&posed.aabbs[n], &env.aabb) >= margin {
                continue;
            }
            if let Some(d) = within(&posed.poses[n], &self.bodies[i].shape, &env.pose, &env.shape, margin) {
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
/// farther apart than the margin (that proof is a true lower bound). A distance it reports is
/// the length between two points of the shapes, an upper bound; when it lands just above the
/// margin it is refined (see [`distance`]) before the pair is called free.
fn within(p1: &Isometry3<f64>, s1: &SharedShape, p2: &Isometry3<f64>, s2: &SharedShape, margin: f64) -> Option<f64> {
    // Deep overlaps (a hand inside a neighbouring object) are common in clutter and cost GJK
    // the most; a shape's centre inside the other proves one with a point query.
    if s2.contains_point(p2, &Point3::from(p1.translation.vector)) || s1.contains_point(p1, &Point3::from(p2.translation.vector)) {
        return Some(TOUCHING);
    }
    match query::closest_points(p1, &**s1, p2, &**s2, margin) {
        Ok(ClosestPoints::Intersecting) => Some(TOUCHING),
        Ok(ClosestPoints::WithinMargin(a, b)) => {
            let mut d = (a - b).norm();
            if d >= margin && d < margin + REFINE_BAND {
                d = d.min(distance(p1, s1, p2, s2));
            }
            (d < margin).then_some(d)
        }
        Ok(ClosestPoints::Disjoint) => None,
        // Every shape built here is convex and supported; were a pair ever unsupported, it
        // would count as touching rather than as free.
        Err(_) => Some(TOUCHING),
    }
}

/// How far above the margin a first GJK estimate is refined before a pair is called free.
const REFINE_BAND: f64 = 1e-4;
/// Alternating-projection steps at most, in [`distance`].
const PROJECTION_STEPS: usize = 1000;

/// The exact distance between two shapes (0 when they overlap).
///
/// GJK (parry's `closest_points` without a distance cap) gives two witness points; they are
/// then polished by alternating projections (the closest point of one shape to the other's
/// witness, and back), which never lengthens the pair and converges to the closest pair of
/// two convex shapes. parry's GJK alone can stop early on a flat face against a cylinder's
/// rim (a box came out 2.4e-6 m too far from a cylinder); parry's `query::distance` is not
/// used because in 0.25 it transforms one witness point twice for two cuboids (a box 0.006 m
/// from the table came out 0.18 m).
fn distance(p1: &Isometry3<f64>, s1: &SharedShape, p2: &Isometry3<f64>, s2: &SharedShape) -> f64 {
    let mut a = match query::closest_points(p1, &**s1, p2, &**s2, f64::MAX) {
        Ok(ClosestPoints::WithinMargin(a, _)) => a,
        Ok(ClosestPoints::Intersecting) => return TOUCHING,
        // GJK gave up (parry stops after 100 iterations): start from the first shape's centre.
        Ok(ClosestPoints::Disjoint) | Err(_) => Point3::from(p1.translation.vector),
    };
    // Only projected pairs count: both points then lie on their shapes.
    let mut best = f64::INFINITY;
    for _ in 0..PROJECTION_STEPS {
        let b_next = project(p2, s2, &a);
        let a_next = project(p1, s1, &b_next);
        let d = (a_next - b_next).norm();
        let improved = d < best - 1e-15;
        best = best.min(d);
        if !improved {
            break;
        }
        a = a_next;
    }
    best
}

/// The closest point of the solid shape `shape` at `pose` to `point`, world frame.
///
/// Cylinders are projected by hand: a solid cylinder is a disk times a segment, so its
/// projection is the disk's and the segment's, exactly; parry projects onto a cylinder with
/// GJK, whose early stop is what this refinement must get past. Other shapes use parry's
/// projection (exact for balls, cuboids and capsules).
fn project(pose: &Isometry3<f64>, shape: &SharedShape, point: &Point3<f64>) -> Point3<f64> {
    match shape.as_cylinder() {
        Some(c) => {
            let local = pose.inverse_transform_point(point);
            let rho = local.x.hypot(local.z);
            let scale = if rho > c.radius { c.radius / rho } else { 1.0 };
            let y = local.y.clamp(-c.half_height, c.half_height);
            pose * Point3::new(local.x * scale, y, local.z * scale)
        }
        None => shape.project_point(pose, point, true).point,
    }
}
