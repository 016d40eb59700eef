//! The robot's surroundings as collision bodies: the table, the world objects and the objects
//! the hands hold.
//!
//! Built once per world snapshot and reused across every query of a plan. Each body keeps its
//! world pose and its world-frame AABB, the broad phase's bound.

use std::sync::Arc;

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use parry3d_f64::bounding_volume::{Aabb, BoundingVolume};
use parry3d_f64::shape::SharedShape;

use super::broad_phase::aabb_of;
use super::error::CollisionError;
use super::shapes::y_to_z;
use crate::planner::robot_model::LinkId;

/// Index of a body in [`Environment::bodies`]: the objects in the order given, then the held
/// objects, then the table when there is one.
pub type EnvBodyId = usize;

/// The name the table's body carries in reports.
pub const TABLE_NAME: &str = "table";

/// The table: the planner's own table type (an axis-aligned box whose top face is z = 0).
pub use crate::planner::world::Table as TableBox;

/// A world object's upright bounding shape (method.md): the planner's own shape type.
pub use crate::planner::world::Shape as ObjectShape;

/// A world object as the collision checker sees it.
#[derive(Debug, Clone, PartialEq)]
pub struct EnvObject {
    /// The object's id; reports name the object by it.
    pub id: String,
    /// Its bounding shape.
    pub shape: ObjectShape,
    /// x, y of the footprint centre and z of the base, world frame, metres.
    pub position: [f64; 3],
}

/// One body of the environment, posed in the world.
#[derive(Debug, Clone)]
pub struct EnvBody {
    /// The object's id, or [`TABLE_NAME`]; shared, since the planner copies a whole
    /// environment to move one object in it.
    pub name: Arc<str>,
    /// The parry shape, centred on its own frame.
    pub shape: SharedShape,
    /// The shape's world pose.
    pub pose: Isometry3<f64>,
    /// The world-frame bounding box, for the broad phase.
    pub aabb: Aabb,
}

/// The table, the objects and the held objects, ready for queries.
#[derive(Debug, Clone)]
pub struct Environment {
    /// Objects first (in the order given), then the held objects, then the table.
    pub bodies: Vec<EnvBody>,
    table: Option<EnvBodyId>,
    /// How many of the bodies are the scene's objects.
    objects: usize,
    /// Per held object (in body order after the objects): the robot links holding it, which
    /// may touch it in every query.
    holders: Vec<Vec<LinkId>>,
    /// The box around every object's box, none without objects: a robot body clear of it is
    /// clear of every object, with one test instead of one per object.
    objects_aabb: Option<Aabb>,
}

// The names of checked numbers are built only on failure: environments are built often (a
// scene per planning state checked), and formatting the names each time cost more than the
// shapes.
/// The largest coordinate or size of an environment body, metres. Beyond it the distance
/// queries (GJK in f64) lose every digit of a robot's millimetres: a cylinder of radius 1e300
/// came out "free" of a link inside it.
pub const MAX_EXTENT: f64 = 1e4;

fn finite(what: impl FnOnce() -> String, value: f64) -> Result<f64, CollisionError> {
    if value.is_finite() && value.abs() <= MAX_EXTENT {
        Ok(value)
    } else {
        Err(CollisionError::BadNumber { what: what(), requirement: "finite and within 10 km", value })
    }
}

fn positive(what: impl FnOnce() -> String, value: f64) -> Result<f64, CollisionError> {
    if value.is_finite() && value > 0.0 && value <= MAX_EXTENT {
        Ok(value)
    } else {
        Err(CollisionError::BadNumber { what: what(), requirement: "finite, > 0 and at most 10 km", value })
    }
}

fn body(name: &str, shape: SharedShape, pose: Isometry3<f64>) -> EnvBody {
    let name = Arc::from(name);
    let aabb = aabb_of(&shape, &pose);
    EnvBody { name, shape, pose, aabb }
}

/// The collision body of the table.
pub fn table_body(table: &TableBox) -> Result<EnvBody, CollisionError> {
    for (axis, range) in [("x", table.x), ("y", table.y)] {
        if !(range[0].is_finite() && range[1].is_finite() && range[0] < range[1] && range[0].abs().max(range[1].abs()) <= MAX_EXTENT) {
            return Err(CollisionError::BadTableExtent { axis, range });
        }
    }
    let t = positive(|| "table thickness".to_owned(), table.thickness)?;
    let half = Vector3::new((table.x[1] - table.x[0]) / 2.0, (table.y[1] - table.y[0]) / 2.0, t / 2.0);
    let centre = Translation3::new((table.x[0] + table.x[1]) / 2.0, (table.y[0] + table.y[1]) / 2.0, -t / 2.0);
    Ok(body(
        TABLE_NAME,
        SharedShape::cuboid(half.x, half.y, half.z),
        Isometry3::from_parts(centre, UnitQuaternion::identity()),
    ))
}

/// The collision body of a world object: its shape standing upright on `position`.
pub fn object_body(object: &EnvObject) -> Result<EnvBody, CollisionError> {
    let id = &object.id;
    let [x, y, z] = object.position;
    let (x, y, z) = (
        finite(|| format!("object {id} position x"), x)?,
        finite(|| format!("object {id} position y"), y)?,
        finite(|| format!("object {id} position z"), z)?,
    );
    Ok(match object.shape {
        ObjectShape::Cylinder { radius, height } => {
            let r = positive(|| format!("object {id} radius"), radius)?;
            let h = positive(|| format!("object {id} height"), height)?;
            // parry's cylinder runs along y; a quarter turn about x stands it up along z.
            let pose = Isometry3::from_parts(Translation3::new(x, y, z + h / 2.0), y_to_z());
            body(id, SharedShape::cylinder(h / 2.0, r), pose)
        }
        ObjectShape::Box { size, yaw } => {
            let sx = positive(|| format!("object {id} size x"), size[0])?;
            let sy = positive(|| format!("object {id} size y"), size[1])?;
            let sz = positive(|| format!("object {id} size z"), size[2])?;
            if !yaw.is_finite() {
                return Err(CollisionError::BadNumber { what: format!("object {id} yaw"), requirement: "finite", value: yaw });
            }
            let pose = Isometry3::from_parts(
                Translation3::new(x, y, z + sz / 2.0),
                UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw),
            );
            body(id, SharedShape::cuboid(sx / 2.0, sy / 2.0, sz / 2.0), pose)
        }
    })
}

impl Environment {
    /// Builds the bodies of the table (when given) and of the objects.
    ///
    /// Fails on a non-finite or non-positive size, a non-finite position or yaw, an empty
    /// table or two objects with the same id.
    pub fn new(table: Option<TableBox>, objects: &[EnvObject]) -> Result<Self, CollisionError> {
        Self::holding(table, objects, &[])
    }

    /// [`Environment::new`] with objects held in the robot's hands: each is an obstacle of
    /// every link but the ones given with it (the hand and arm holding it). Ids must differ
    /// from each other and from the objects'.
    pub fn holding(table: Option<TableBox>, objects: &[EnvObject], held: &[(EnvObject, Vec<LinkId>)]) -> Result<Self, CollisionError> {
        let mut bodies = Vec::with_capacity(objects.len() + held.len() + 1);
        let all = || objects.iter().chain(held.iter().map(|(o, _)| o));
        for (i, object) in all().enumerate() {
            if all().take(i).any(|o| o.id == object.id) {
                return Err(CollisionError::DuplicateObject { id: object.id.clone() });
            }
            bodies.push(object_body(object)?);
        }
        let table = match table {
            Some(t) => {
                bodies.push(table_body(&t)?);
                Some(bodies.len() - 1)
            }
            None => None,
        };
        let holders = held.iter().map(|(_, links)| links.clone()).collect();
        let mut env = Self { bodies, table, objects: objects.len(), holders, objects_aabb: None };
        env.bound_objects();
        Ok(env)
    }

    /// Whether `link` holds body `id` (a held object), so that their contact is allowed.
    #[inline]
    fn holds(&self, link: LinkId, id: EnvBodyId) -> bool {
        id >= self.objects && self.holders.get(id - self.objects).is_some_and(|links| links.contains(&link))
    }

    /// Whether body `id` is a held object.
    pub fn is_held(&self, id: EnvBodyId) -> bool {
        id >= self.objects && id - self.objects < self.holders.len()
    }

    fn bound_objects(&mut self) {
        let objects = self.table.unwrap_or(self.bodies.len());
        self.objects_aabb = self.bodies[..objects].iter().map(|b| b.aabb).reduce(|a, b| a.merged(&b));
    }

    /// The box around every object and held object (the table aside), none without any.
    pub fn objects_aabb(&self) -> Option<&Aabb> {
        self.objects_aabb.as_ref()
    }

    /// The bodies robot link `link` is checked against: all of them but the held objects it
    /// holds, or the table alone for a link clear of the box around the objects and held
    /// objects (they come first, the table last).
    #[inline]
    pub fn bodies_to_check(&self, link: LinkId, near_objects: bool) -> impl Iterator<Item = EnvBodyId> + '_ {
        let first = if near_objects { 0 } else { self.table.unwrap_or(self.bodies.len()) };
        (first..self.bodies.len()).filter(move |&e| !self.holds(link, e))
    }

    /// Whether body `id` is one of the scene's objects (not a held object, not the table).
    pub fn is_object(&self, id: EnvBodyId) -> bool {
        id < self.objects
    }

    /// An environment with nothing in it.
    pub fn empty() -> Self {
        Self { bodies: Vec::new(), table: None, objects: 0, holders: Vec::new(), objects_aabb: None }
    }

    /// The table's body, when there is a table.
    pub fn table(&self) -> Option<EnvBodyId> {
        self.table
    }

    /// The body of the object with id `id` (the scene's objects only, never a held object or
    /// the table).
    pub fn object(&self, id: &str) -> Option<EnvBodyId> {
        self.bodies[..self.objects].iter().position(|b| &*b.name == id)
    }

    /// Puts `object` in place of object body `id` (objects keep their order): one body is
    /// rebuilt instead of the whole environment. Fails as [`Environment::new`] would on the
    /// object, with [`CollisionError::NotAnObject`] when `id` is not an object's body and with
    /// [`CollisionError::DuplicateObject`] when another object has the new one's id.
    pub fn replace_object(&mut self, id: EnvBodyId, object: &EnvObject) -> Result<(), CollisionError> {
        let objects = self.objects;
        if id >= objects {
            return Err(CollisionError::NotAnObject { index: id, objects });
        }
        let named = self.table.unwrap_or(self.bodies.len());
        if (0..named).any(|i| i != id && *self.bodies[i].name == *object.id) {
            return Err(CollisionError::DuplicateObject { id: object.id.clone() });
        }
        self.bodies[id] = object_body(object)?;
        self.bound_objects();
        Ok(())
    }

    /// Moves body `id` to world pose `pose` (an object carried in the hand follows the hand).
    /// Does nothing for an id that does not exist.
    pub fn set_pose(&mut self, id: EnvBodyId, pose: Isometry3<f64>) {
        if let Some(b) = self.bodies.get_mut(id) {
            b.aabb = aabb_of(&b.shape, &pose);
            b.pose = pose;
            self.bound_objects();
        }
    }
}
