//! The daemon's configuration: JSON5, every key optional with the defaults of
//! `config/clearway.json5`, unknown keys refused, command-line flags applied on top.
//!
//! The sections `planner`, `ik` and `collision` (and `robot.spec`) are the planning core's own
//! parameter types, so that the core documents and defaults them once; this module only
//! checks the values that the service itself uses.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use thiserror::Error;

use crate::planner::collision::CollisionParams;
use crate::planner::kinematics::IkParams;
use crate::planner::params::PlannerParams;
use crate::planner::robot_spec::RobotSpec;

/// Why the configuration could not be loaded.
#[derive(Debug, Error)]
pub enum ConfigError {
    /// The file could not be read.
    #[error("cannot read config file {path}: {source}")]
    Read {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The text is not valid JSON5 or has an unknown key or a wrong type.
    #[error("invalid config {origin}: {message}")]
    Parse {
        /// The file, or `embedded defaults`.
        origin: String,
        /// What json5/serde said, naming the key.
        message: String,
    },
    /// A value is well-formed but unusable.
    #[error("invalid config value {key}: {message}")]
    Value {
        /// The dotted key.
        key: String,
        /// Why.
        message: String,
    },
}

/// The whole configuration file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Config {
    /// The robot: its name (the `{robot}` of every key), URDF and posture spec.
    pub robot: RobotSection,
    /// Planner parameters (method.md's constants).
    pub planner: PlannerParams,
    /// Inverse-kinematics parameters.
    pub ik: IkParams,
    /// Collision-model parameters (the allowed-pairs matrix).
    pub collision: CollisionParams,
    /// How the daemon joins the Zenoh network.
    pub zenoh: ZenohSection,
    /// Bounds on what the daemon accepts and how much it plans at once.
    pub limits: LimitsSection,
    /// When a waiting plan counts as invalidated by a world change.
    pub replan: ReplanSection,
    /// The `--demo` run.
    pub demo: DemoSection,
    /// Log output.
    pub logging: LoggingSection,
}

impl Default for Config {
    fn default() -> Self {
        Self {
            robot: RobotSection::default(),
            planner: PlannerParams::default(),
            ik: IkParams::default(),
            collision: CollisionParams::default(),
            zenoh: ZenohSection::default(),
            limits: LimitsSection::default(),
            replan: ReplanSection::default(),
            demo: DemoSection::default(),
            logging: LoggingSection::default(),
        }
    }
}

/// `robot`: which robot the daemon plans for.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RobotSection {
    /// The robot's name, the `{robot}` of `clearway/{robot}/...` (default `justin`).
    pub name: String,
    /// A URDF file; none (default) uses the embedded Justin URDF.
    pub urdf: Option<PathBuf>,
    /// Per-arm links and postures (default: Justin's).
    pub spec: RobotSpec,
}

impl Default for RobotSection {
    fn default() -> Self {
        Self { name: "justin".to_owned(), urdf: None, spec: RobotSpec::default() }
    }
}

/// The Zenoh session's role.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "snake_case")]
pub enum ZenohMode {
    /// A peer (default): talks to other peers directly.
    #[default]
    Peer,
    /// A client of a router.
    Client,
    /// A router.
    Router,
}

impl ZenohMode {
    /// The name Zenoh's config uses.
    pub fn as_str(self) -> &'static str {
        match self {
            ZenohMode::Peer => "peer",
            ZenohMode::Client => "client",
            ZenohMode::Router => "router",
        }
    }
}

/// `zenoh`: the session.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ZenohSection {
    /// peer (default), client or router.
    pub mode: ZenohMode,
    /// Endpoints to listen on, e.g. `tcp/127.0.0.1:7447` (default none: Zenoh's own default).
    pub listen: Vec<String>,
    /// Endpoints to connect to (default none).
    pub connect: Vec<String>,
    /// Multicast scouting (default false).
    pub multicast: bool,
    /// A Zenoh config file used untouched instead of the four keys above (default none).
    pub config_file: Option<PathBuf>,
}

/// `limits`: what the daemon accepts and how much it does at once.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LimitsSection {
    /// Largest payload accepted on any key, bytes (default 1 MiB).
    pub max_payload_bytes: usize,
    /// Most objects a world may hold (default 1000).
    pub max_objects: usize,
    /// Planning threads at the same time (default 2): up to this many plans at once, and a
    /// plan that starts while some are free searches on those too.
    pub planning_concurrency: usize,
    /// How long the start-up scene query waits for perception, milliseconds (default 1000).
    pub scene_query_timeout_ms: u64,
}

impl Default for LimitsSection {
    fn default() -> Self {
        Self {
            max_payload_bytes: 1 << 20,
            max_objects: 1000,
            planning_concurrency: 2,
            scene_query_timeout_ms: 1000,
        }
    }
}

/// `replan`: see `service::invalidation`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ReplanSection {
    /// A world change invalidates a waiting plan when an object changes within this distance,
    /// metres, of an object the plan touches or of a placement spot (default 0.25).
    pub invalidation_radius: f64,
}

impl Default for ReplanSection {
    fn default() -> Self {
        Self { invalidation_radius: 0.25 }
    }
}

/// `demo`: what `--demo` does.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DemoSection {
    /// Run the demo at start (default false; `--demo` sets it).
    pub enabled: bool,
    /// The command the daemon sends itself (default "grasp the green bottle with the right hand").
    pub command: String,
}

impl Default for DemoSection {
    fn default() -> Self {
        Self { enabled: false, command: "grasp the green bottle with the right hand".to_owned() }
    }
}

/// `logging`: the log filter when `RUST_LOG` is not set.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LoggingSection {
    /// A `tracing` filter directive (default `info`); `RUST_LOG` wins when set.
    pub level: String,
}

impl Default for LoggingSection {
    fn default() -> Self {
        Self { level: "info".to_owned() }
    }
}

/// Command-line flags that override the file; `None`/empty means "keep the file's value".
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Overrides {
    /// `--robot`.
    pub robot: Option<String>,
    /// `--mode`.
    pub mode: Option<ZenohMode>,
    /// `--listen` (repeatable; replaces the file's list).
    pub listen: Vec<String>,
    /// `--connect` (repeatable; replaces the file's list).
    pub connect: Vec<String>,
    /// `--zenoh-config`.
    pub zenoh_config: Option<PathBuf>,
    /// `--demo`.
    pub demo: bool,
}

impl Config {
    /// Parses JSON5 text; `origin` names it in errors.
    pub fn from_json5(text: &str, origin: &str) -> Result<Self, ConfigError> {
        let config: Config = json5::from_str(text)
            .map_err(|e| ConfigError::Parse { origin: origin.to_owned(), message: e.to_string() })?;
        config.validate()?;
        Ok(config)
    }

    /// Reads and parses a JSON5 file.
    pub fn from_file(path: &Path) -> Result<Self, ConfigError> {
        let text = std::fs::read_to_string(path)
            .map_err(|source| ConfigError::Read { path: path.to_owned(), source })?;
        Self::from_json5(&text, &path.display().to_string())
    }

    /// Applies command-line flags on top of the file.
    pub fn apply(&mut self, overrides: &Overrides) -> Result<(), ConfigError> {
        if let Some(robot) = &overrides.robot {
            self.robot.name = robot.clone();
        }
        if let Some(mode) = overrides.mode {
            self.zenoh.mode = mode;
        }
        if !overrides.listen.is_empty() {
            self.zenoh.listen = overrides.listen.clone();
        }
        if !overrides.connect.is_empty() {
            self.zenoh.connect = overrides.connect.clone();
        }
        if let Some(file) = &overrides.zenoh_config {
            self.zenoh.config_file = Some(file.clone());
        }
        if overrides.demo {
            self.demo.enabled = true;
        }
        self.validate()
    }

    /// Checks the values serde cannot: names usable in keys, positive limits.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let value = |key: &str, message: String| ConfigError::Value { key: key.to_owned(), message };
        clearway_proto::Keys::new(&self.robot.name).map_err(|e| value("robot.name", e.to_string()))?;
        if self.limits.max_payload_bytes == 0 {
            return Err(value("limits.max_payload_bytes", "must be at least 1".into()));
        }
        if self.limits.max_objects == 0 {
            return Err(value("limits.max_objects", "must be at least 1".into()));
        }
        if self.limits.planning_concurrency == 0 {
            return Err(value("limits.planning_concurrency", "must be at least 1".into()));
        }
        let radius = self.replan.invalidation_radius;
        if !radius.is_finite() || radius < 0.0 {
            return Err(value("replan.invalidation_radius", format!("{radius} is not a finite distance >= 0")));
        }
        self.planner.validate().map_err(|e| value("planner", e.to_string()))?;
        self.collision.validate().map_err(|e| value("collision", e.to_string()))?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::defaults::DEFAULT_CONFIG;

    #[test]
    fn empty_file_gives_the_documented_defaults() {
        let config = Config::from_json5("{}", "test").unwrap();
        assert_eq!(config, Config::default());
        assert_eq!(config.robot.name, "justin");
        assert_eq!(config.limits.max_payload_bytes, 1_048_576);
        assert_eq!(config.limits.max_objects, 1000);
        assert_eq!(config.limits.planning_concurrency, 2);
        assert_eq!(config.zenoh.mode, ZenohMode::Peer);
        assert!(!config.zenoh.multicast);
        assert!(!config.demo.enabled);
    }

    #[test]
    fn embedded_default_file_matches_the_defaults_of_our_sections() {
        let config = Config::from_json5(DEFAULT_CONFIG, "embedded").unwrap();
        let defaults = Config::default();
        assert_eq!(config.robot.name, defaults.robot.name);
        assert_eq!(config.robot.urdf, defaults.robot.urdf);
        assert_eq!(config.zenoh, defaults.zenoh);
        assert_eq!(config.limits, defaults.limits);
        assert_eq!(config.replan, defaults.replan);
        assert_eq!(config.demo, defaults.demo);
        assert_eq!(config.logging, defaults.logging);
        // The planning sections document the core's defaults, which are method.md's.
        assert_eq!(config.robot.spec, defaults.robot.spec);
        assert_eq!(config.planner, defaults.planner);
        assert_eq!(config.ik, defaults.ik);
        assert_eq!(config.collision, defaults.collision);
        assert_eq!(config, defaults);
        assert_eq!(config.planner.threshold, 0.04);
        assert_eq!(config.planner.max_nodes, 20000);
    }

    #[test]
    fn unknown_keys_are_refused_with_their_name() {
        let err = Config::from_json5("{limits: {max_objetcs: 3}}", "test").unwrap_err();
        assert!(err.to_string().contains("max_objetcs"), "{err}");
        let err = Config::from_json5("{zenhoh: {}}", "test").unwrap_err();
        assert!(err.to_string().contains("zenhoh"), "{err}");
    }

    #[test]
    fn wrong_types_and_bad_values_are_refused() {
        assert!(Config::from_json5("{limits: {max_objects: -1}}", "t").is_err());
        assert!(Config::from_json5("{limits: {planning_concurrency: 0}}", "t").is_err());
        let err = Config::from_json5("{robot: {name: 'a/b'}}", "t").unwrap_err();
        assert!(err.to_string().contains("robot.name"), "{err}");
        assert!(Config::from_json5("{planner: 3}", "t").is_err());
        let err = Config::from_json5("{planner: {treshold: 0.1}}", "t").unwrap_err();
        assert!(err.to_string().contains("treshold"), "{err}");
        assert!(Config::from_json5("{planner: {threshold: -1}}", "t").is_err());
        assert!(Config::from_json5("{zenoh: {mode: 'satellite'}}", "t").is_err());
    }

    #[test]
    fn command_line_overrides_the_file() {
        let mut config = Config::from_json5(
            "{robot: {name: 'rollin'}, zenoh: {mode: 'client', listen: ['tcp/127.0.0.1:1'], connect: ['tcp/127.0.0.1:2']}}",
            "t",
        )
        .unwrap();
        config
            .apply(&Overrides {
                robot: Some("justin2".into()),
                mode: Some(ZenohMode::Router),
                listen: vec!["tcp/127.0.0.1:3".into()],
                connect: vec![],
                zenoh_config: Some("z.json5".into()),
                demo: true,
            })
            .unwrap();
        assert_eq!(config.robot.name, "justin2");
        assert_eq!(config.zenoh.mode, ZenohMode::Router);
        assert_eq!(config.zenoh.listen, vec!["tcp/127.0.0.1:3".to_owned()]);
        assert_eq!(config.zenoh.connect, vec!["tcp/127.0.0.1:2".to_owned()], "empty flag keeps the file's list");
        assert_eq!(config.zenoh.config_file, Some(PathBuf::from("z.json5")));
        assert!(config.demo.enabled);
        assert!(config.apply(&Overrides { robot: Some("x*".into()), ..Overrides::default() }).is_err());
    }
}
