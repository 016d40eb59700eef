//! parry3d shapes for the URDF's collision elements.
//!
//! URDF cylinders and capsules run along their frame's z axis, parry's along y: the shape's
//! local pose carries the quarter turn about x that maps parry's y onto URDF's z. Meshes become
//! their convex hull when a [`MeshLoader`] supplies their vertices; the core reads no files.

use nalgebra::{Isometry3, Point3, UnitQuaternion, Vector3};
use parry3d_f64::shape::SharedShape;

use super::error::CollisionError;
use crate::planner::robot_model::GeometryModel;

/// Supplies the vertices of a mesh collision element, so that the pure core never reads files.
pub trait MeshLoader {
    /// The vertices of the mesh file `filename` (as the URDF wrote it), in the mesh's own
    /// units before the URDF's scale, or why they cannot be given.
    fn vertices(&self, filename: &str) -> Result<Vec<Point3<f64>>, String>;
}

/// The rotation that turns parry's y-axis shapes (cylinders) so that they run along z.
pub fn y_to_z() -> UnitQuaternion<f64> {
    UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::FRAC_PI_2)
}

/// A parry shape and its pose in the frame it belongs to.
#[derive(Clone)]
pub struct PlacedShape {
    /// The shape.
    pub shape: SharedShape,
    /// Its pose in the owning frame (a link frame, or the world for world objects).
    pub pose: Isometry3<f64>,
}

impl std::fmt::Debug for PlacedShape {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("PlacedShape").field("shape", &self.shape.shape_type()).field("pose", &self.pose).finish()
    }
}

/// The parry shape of one URDF collision element whose origin is `origin` (link frame).
///
/// `link` names the link in errors. Without a loader (`meshes` is `None`) a mesh is refused
/// with [`CollisionError::MeshRefused`].
pub fn shape_of_geometry(
    link: &str,
    origin: &Isometry3<f64>,
    geometry: &GeometryModel,
    meshes: Option<&dyn MeshLoader>,
) -> Result<PlacedShape, CollisionError> {
    let along_z = || Isometry3::from_parts(origin.translation, origin.rotation * y_to_z());
    Ok(match geometry {
        GeometryModel::Box { size } => PlacedShape {
            shape: SharedShape::cuboid(size[0] / 2.0, size[1] / 2.0, size[2] / 2.0),
            pose: *origin,
        },
        GeometryModel::Cylinder { radius, length } => {
            PlacedShape { shape: SharedShape::cylinder(length / 2.0, *radius), pose: along_z() }
        }
        GeometryModel::Capsule { radius, length } => {
            PlacedShape { shape: SharedShape::capsule_z(length / 2.0, *radius), pose: *origin }
        }
        GeometryModel::Sphere { radius } => PlacedShape { shape: SharedShape::ball(*radius), pose: *origin },
        GeometryModel::Mesh { filename, scale } => {
            let Some(loader) = meshes else {
                return Err(CollisionError::MeshRefused { link: link.to_owned(), filename: filename.clone() });
            };
            let raw = loader.vertices(filename).map_err(|reason| CollisionError::MeshUnavailable {
                link: link.to_owned(),
                filename: filename.clone(),
                reason,
            })?;
            let degenerate =
                || CollisionError::DegenerateMesh { link: link.to_owned(), filename: filename.clone(), vertices: raw.len() };
            if raw.len() < 4 || raw.iter().any(|p| !p.coords.iter().all(|c| c.is_finite())) {
                return Err(degenerate());
            }
            let scaled: Vec<Point3<f64>> =
                raw.iter().map(|p| Point3::new(p.x * scale[0], p.y * scale[1], p.z * scale[2])).collect();
            let shape = SharedShape::convex_hull(&scaled).ok_or_else(degenerate)?;
            // A flat point set can yield a hull without volume; such a hull is no solid.
            let aabb = shape.compute_local_aabb();
            let extents = aabb.extents();
            if extents.iter().any(|e| *e <= 1e-12) {
                return Err(degenerate());
            }
            PlacedShape { shape, pose: *origin }
        }
    })
}
