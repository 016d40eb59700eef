//! Collision geometry and queries for the robot, the table and the world objects.
//!
//! - [`RobotCollisionModel`]: parry3d shapes for every URDF collision element (built once),
//!   the [`AllowedMatrix`] of link pairs self-collision checking skips (adjacency plus the
//!   never/always analysis over sampled configurations), and the queries:
//!   [`RobotCollisionModel::is_free`] (early exit), [`RobotCollisionModel::collisions`] (every
//!   pair within the margin) and [`RobotCollisionModel::distances`] (every checked pair).
//! - [`Environment`]: the table and the objects as bodies, built once per world snapshot.
//! - [`AllowedContacts`]: pairs allowed for one query (hand and grasp target).
//! - [`CheckScope`]: all pairs, or only those that one arm's motion can change.
//!
//! A pair collides when its distance is below the margin (method.md: 0.01 m). Every query
//! runs a broad phase (bounding spheres of the robot's bodies, AABBs of the environment's)
//! before parry's narrow phase; the broad phase's bounds are lower bounds on the distance, so
//! it never hides a collision.
//!
//! Pairs checked: every link with geometry against every environment body, and every pair of
//! links with geometry that the matrix does not allow. World objects are not checked against
//! each other or the table.

mod allowed_contacts;
mod allowed_matrix;
mod broad_phase;
mod check_scope;
mod environment;
mod error;
mod params;
mod robot_bodies;
mod robot_collision_model;
mod shapes;

pub use allowed_contacts::AllowedContacts;
pub use allowed_matrix::{random_configuration, AllowReason, AllowedMatrix};
pub use broad_phase::{aabb_aabb_gap, aabb_of, sphere_aabb_gap, sphere_sphere_gap, BoundingSphere};
pub use check_scope::{links_moved_by, CheckScope};
pub use environment::{object_body, table_body, EnvBody, EnvBodyId, EnvObject, Environment, ObjectShape, TableBox, TABLE_NAME};
pub use error::CollisionError;
pub use params::{check_margin, CollisionParams, DEFAULT_MARGIN, DEFAULT_MATRIX_SAMPLES, DEFAULT_SEED};
pub use robot_bodies::{PosedBodies, PosedSlot, RobotBodies, RobotBody};
pub use robot_collision_model::{check_configuration, BodyRef, CollisionPair, RobotCollisionModel};
pub use shapes::{shape_of_geometry, y_to_z, MeshLoader, PlacedShape};
