//! The broad phase: cheap lower bounds on the distance between two bodies, from bounding
//! spheres (robot links), world-frame AABBs (table and objects, and robot links that pass
//! the sphere test).
//!
//! A bound at or above the margin proves the pair free without the narrow phase; a bound below
//! it proves nothing, and parry decides. The bounds are true lower bounds (the distance
//! between two sets is at least the distance between sets that contain them), so the broad
//! phase never hides a collision.

use nalgebra::{Isometry3, Point3, Vector3};
use parry3d_f64::bounding_volume::Aabb;
use parry3d_f64::shape::SharedShape;

/// A world-frame sphere that contains a body.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BoundingSphere {
    /// Centre, world frame.
    pub center: Point3<f64>,
    /// Radius, metres.
    pub radius: f64,
}

/// A lower bound on the distance between the bodies inside two spheres (negative when the
/// spheres overlap).
pub fn sphere_sphere_gap(a: &BoundingSphere, b: &BoundingSphere) -> f64 {
    (a.center - b.center).norm() - a.radius - b.radius
}

/// A lower bound on the distance between the body inside a sphere and the body inside a box
/// (negative when they overlap).
pub fn sphere_aabb_gap(sphere: &BoundingSphere, aabb: &Aabb) -> f64 {
    // Distance from a point to a box: the norm of the per-axis excess outside it.
    let c = sphere.center;
    let mut squared = 0.0;
    for i in 0..3 {
        let excess = (aabb.mins[i] - c[i]).max(c[i] - aabb.maxs[i]).max(0.0);
        squared += excess * excess;
    }
    squared.sqrt() - sphere.radius
}

/// A lower bound on the distance between the bodies inside two boxes: the norm of the
/// per-axis gaps, or, when the boxes overlap, minus their smallest per-axis overlap (so that
/// overlapping boxes never pass for free, even with a margin of 0).
pub fn aabb_aabb_gap(a: &Aabb, b: &Aabb) -> f64 {
    let mut squared = 0.0;
    let mut least_overlap = f64::INFINITY;
    for i in 0..3 {
        let gap = (a.mins[i] - b.maxs[i]).max(b.mins[i] - a.maxs[i]);
        if gap > 0.0 {
            squared += gap * gap;
        } else {
            least_overlap = least_overlap.min(-gap);
        }
    }
    if squared > 0.0 {
        squared.sqrt()
    } else {
        -least_overlap
    }
}

/// Slack added to a closed-form box on every side, so that rounding never makes it smaller
/// than the shape.
const BOX_SLACK: f64 = 1e-12;

/// The world-frame AABB of `shape` at `pose`. Cylinders get the closed form (parry 0.25
/// builds theirs from support points, several times the cost, and the broad phase asks for
/// one per body and query): along world axis i a cylinder of half height h and radius r,
/// with unit axis a, reaches h |a_i| + r sqrt(1 - a_i^2) from its centre. Other shapes use
/// parry's.
pub fn aabb_of(shape: &SharedShape, pose: &Isometry3<f64>) -> Aabb {
    match shape.as_cylinder() {
        Some(c) => {
            // parry's cylinders run along their local y.
            let a = pose.rotation * Vector3::y();
            let reach = |ai: f64| c.half_height * ai.abs() + c.radius * (1.0 - ai * ai).max(0.0).sqrt() + BOX_SLACK;
            let half = Vector3::new(reach(a.x), reach(a.y), reach(a.z));
            let centre = Point3::from(pose.translation.vector);
            Aabb::new(centre - half, centre + half)
        }
        None => shape.compute_aabb(pose),
    }
}
