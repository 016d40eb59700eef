//! Wire messages of clearway: what travels over Zenoh between the daemon, perception,
//! commanders and executors.
//!
//! Every type here is plain serde data in SI units (metres, radians). The planner has its own
//! domain types; the daemon converts at one boundary. JSON Schemas of these types are generated
//! with `schemars` and committed under `proto/schema/`.

pub mod cancel;
pub mod command;
pub mod error;
pub mod explain;
pub mod feedback;
pub mod keys;
pub mod plan;
pub mod scene;
pub mod schema;
pub mod world;

pub use cancel::*;
pub use command::*;
pub use error::*;
pub use explain::*;
pub use feedback::*;
pub use keys::*;
pub use plan::*;
pub use scene::*;
pub use world::*;
