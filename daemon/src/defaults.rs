//! Defaults embedded in the binary, so that `clearwayd --demo` runs with no files around it.

/// The Justin-like robot of `config/robots/justin.urdf`.
pub const JUSTIN_URDF: &str = include_str!("../../config/robots/justin.urdf");
