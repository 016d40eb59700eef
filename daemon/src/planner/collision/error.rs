//! Why collision geometry could not be built or a query could not be answered.

use thiserror::Error;

/// Every way the collision module refuses its input.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum CollisionError {
    /// A link's collision element is a mesh and no loader was given (the core reads no files).
    #[error("link {link:?} has a mesh collision element {filename:?} and no mesh loader was supplied")]
    MeshRefused {
        /// The link.
        link: String,
        /// The URDF's filename attribute.
        filename: String,
    },
    /// The mesh loader could not produce the vertices of a mesh.
    #[error("mesh {filename:?} of link {link:?} could not be loaded: {reason}")]
    MeshUnavailable {
        /// The link.
        link: String,
        /// The URDF's filename attribute.
        filename: String,
        /// The loader's explanation.
        reason: String,
    },
    /// The mesh's vertices span no volume (fewer than four points, or all on a plane), or are
    /// not finite, so they have no convex hull.
    #[error("mesh {filename:?} of link {link:?} has no convex hull ({vertices} vertices, flat or not finite)")]
    DegenerateMesh {
        /// The link.
        link: String,
        /// The URDF's filename attribute.
        filename: String,
        /// How many vertices the loader gave.
        vertices: usize,
    },
    /// A size, position, margin or angle that is not a finite number, or a size that is not
    /// positive.
    #[error("{what} must be {requirement}, got {value}")]
    BadNumber {
        /// What the number is ("object cup_1 radius", "margin").
        what: String,
        /// What it must be ("finite and > 0").
        requirement: &'static str,
        /// The value given.
        value: f64,
    },
    /// A table whose extent is empty (min >= max), not finite or beyond 10 km.
    #[error("table extent {axis} = {range:?} is empty, not finite or beyond 10 km")]
    BadTableExtent {
        /// "x" or "y".
        axis: &'static str,
        /// The [min, max] given.
        range: [f64; 2],
    },
    /// Two world objects share an id.
    #[error("two world objects have the id {id:?}")]
    DuplicateObject {
        /// The repeated id.
        id: String,
    },
    /// An environment body index that is not one of its objects.
    #[error("environment body {index} is not an object (the environment has {objects} objects)")]
    NotAnObject {
        /// The index given.
        index: usize,
        /// How many objects there are.
        objects: usize,
    },
    /// A link name that the robot does not have (in the configured allowed pairs).
    #[error("unknown link {name:?}")]
    UnknownLink {
        /// The name given.
        name: String,
    },
    /// A configuration whose length is not the robot's number of variables, or link poses
    /// whose count is not the robot's number of links.
    #[error("expected {expected} {what}, got {got}")]
    WrongLength {
        /// "joint values" or "link poses".
        what: &'static str,
        /// The robot's count.
        expected: usize,
        /// The count given.
        got: usize,
    },
}
