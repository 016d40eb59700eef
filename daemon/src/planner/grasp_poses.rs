//! The TCP poses of a grasp and of a placement (method.md, "Feasible sectors" and "Placement").
//!
//! A side grasp from outward direction u: the TCP stands r + tcp_standoff from the footprint
//! centre along u, at z_g = min(fraction * height, height - clearance) above the base, with
//! TCP z = -u (into the object), TCP x = world up and y = z cross x.

use nalgebra::{Isometry3, Matrix3, Rotation3, Translation3, UnitQuaternion, Vector2, Vector3};

use super::params::PlannerParams;
use super::world::Object;

/// The three poses of a grasp, in the order the arm passes them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GraspPoses {
    /// Backed off by pregrasp_distance along +u.
    pub pregrasp: Isometry3<f64>,
    /// The hand around the object.
    pub grasp: Isometry3<f64>,
    /// Raised by lift_height.
    pub lift: Isometry3<f64>,
}

/// The three poses of putting an object down.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlacePoses {
    /// place_above_height above the place pose.
    pub place_above: Isometry3<f64>,
    /// The grasp pose translated by the object's displacement.
    pub place: Isometry3<f64>,
    /// The place pose backed off by pregrasp_distance along +u.
    pub retreat: Isometry3<f64>,
}

/// The TCP orientation of a side grasp from outward horizontal direction `u`.
pub fn grasp_orientation(u: &Vector2<f64>) -> UnitQuaternion<f64> {
    let z = Vector3::new(-u.x, -u.y, 0.0);
    let x = Vector3::z();
    let y = z.cross(&x);
    let m = Matrix3::from_columns(&[x, y, z]);
    UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(m))
}

/// The grasp height above the object's base: min(fraction * height, height - clearance).
pub fn grasp_height(params: &PlannerParams, object: &Object) -> f64 {
    let h = object.shape.height();
    (params.grasp_height_fraction * h).min(h - params.grasp_top_clearance)
}

/// The grasp, pre-grasp and lift poses of `object` approached from outward direction `u`.
pub fn grasp_poses(params: &PlannerParams, object: &Object, u: &Vector2<f64>) -> GraspPoses {
    let c = object.centre();
    let reach = object.footprint_radius() + params.tcp_standoff;
    let at = c + u * reach;
    let z = object.position[2] + grasp_height(params, object);
    let rotation = grasp_orientation(u);
    let grasp = Isometry3::from_parts(Translation3::new(at.x, at.y, z), rotation);
    let back = u * params.pregrasp_distance;
    let pregrasp = Isometry3::from_parts(Translation3::new(at.x + back.x, at.y + back.y, z), rotation);
    let lift = Isometry3::from_parts(Translation3::new(at.x, at.y, z + params.lift_height), rotation);
    GraspPoses { pregrasp, grasp, lift }
}

/// The place-above, place and retreat poses for putting `object` (grasped from `u`) down with
/// its footprint centre at `spot`: the hand keeps its world orientation.
pub fn place_poses(params: &PlannerParams, object: &Object, u: &Vector2<f64>, spot: &Vector2<f64>) -> PlacePoses {
    let grasp = grasp_poses(params, object, u).grasp;
    let shift = spot - object.centre();
    let mut place = grasp;
    place.translation.vector += Vector3::new(shift.x, shift.y, 0.0);
    let mut place_above = place;
    place_above.translation.vector.z += params.place_above_height;
    let mut retreat = place;
    retreat.translation.vector += Vector3::new(u.x, u.y, 0.0) * params.pregrasp_distance;
    PlacePoses { place_above, place, retreat }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::planner::world::Shape;
    use std::collections::BTreeMap;

    fn bottle() -> Object {
        Object {
            id: "b".into(),
            label: "bottle".into(),
            attributes: BTreeMap::new(),
            movable: true,
            position: [0.6, -0.1, 0.0],
            shape: Shape::Cylinder { radius: 0.035, height: 0.25 },
        }
    }

    #[test]
    fn grasp_frame_axes_follow_method_md() {
        let params = PlannerParams::default();
        let u = Vector2::new(0.6f64.cos(), 0.6f64.sin());
        let poses = grasp_poses(&params, &bottle(), &u);
        let r = poses.grasp.rotation;
        assert!((r * Vector3::z() - Vector3::new(-u.x, -u.y, 0.0)).norm() < 1e-12);
        assert!((r * Vector3::x() - Vector3::z()).norm() < 1e-12);
        let p = poses.grasp.translation.vector;
        assert!((p.x - (0.6 + 0.055 * u.x)).abs() < 1e-12 && (p.z - 0.125).abs() < 1e-12);
        assert!((poses.pregrasp.translation.vector - p - Vector3::new(u.x, u.y, 0.0) * 0.1).norm() < 1e-12);
        assert!((poses.lift.translation.vector.z - 0.175).abs() < 1e-12);
        let spot = Vector2::new(0.4, -0.5);
        let place = place_poses(&params, &bottle(), &u, &spot);
        assert!((place.place.translation.vector.x - (p.x - 0.2)).abs() < 1e-12);
        assert!((place.place_above.translation.vector.z - 0.175).abs() < 1e-12);
        assert_eq!(place.retreat.rotation, r);
    }

    #[test]
    fn short_objects_are_grasped_below_the_top() {
        let params = PlannerParams::default();
        let mut o = bottle();
        o.shape = Shape::Cylinder { radius: 0.03, height: 0.03 };
        assert!((grasp_height(&params, &o) - 0.01).abs() < 1e-15);
    }
}
