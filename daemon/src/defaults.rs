//! Defaults embedded in the binary, so that `clearwayd --demo` runs with no files around it.

/// The Justin-like robot of `config/robots/justin.urdf`.
pub const JUSTIN_URDF: &str = include_str!("../../config/robots/justin.urdf");

/// The default configuration, `config/clearway.json5`: every option with its default.
pub const DEFAULT_CONFIG: &str = include_str!("../../config/clearway.json5");

/// The demo scene of `--demo`: the paper's experiment 1 (`config/scenes/paper-exp1.json`).
pub const DEMO_SCENE: &str = include_str!("../../config/scenes/paper-exp1.json");
