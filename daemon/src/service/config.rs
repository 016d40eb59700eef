//! The daemon's configuration: JSON5, every key optional with the defaults of
//! `config/clearway.json5`, unknown keys refused, command-line flags applied on top.
//!
//! The sections `planner`, `ik` and `collision` (and `robot.spec`) are the planning core's own
//! parameter types, so that the core documents and defaults them once; this module only
//! checks the values that the service itself uses.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use thiserror::Error;

use super::invalidation::Staleness;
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
    /// The text is not valid JSON5 or not an object, or has an unknown key, a key given
    /// twice, or a value of the wrong type or out of its type's range (a fraction or a
    /// negative number for a count, NaN).
    #[error("invalid config {origin}: {message}")]
    Parse {
        /// The file, or `embedded defaults`.
        origin: String,
        /// What was wrong, naming the key.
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
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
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
    /// How commands are read: the site's words for kinds of object.
    pub commands: CommandsSection,
    /// The `--demo` run.
    pub demo: DemoSection,
    /// Log output.
    pub logging: LoggingSection,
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
    /// A Zenoh config file used untouched instead of the four keys above (default none);
    /// those keys and the flags `--mode`, `--listen`, `--connect` are refused beside it.
    pub config_file: Option<PathBuf>,
}

/// The most plans at once, and threads of one plan's search: each is an OS thread, so a
/// value in the thousands would spawn thousands per command.
pub const MAX_PLANNING_CONCURRENCY: usize = 256;

/// The most `limits.max_pending_requests` may be: each pending request holds its query and
/// a task, a few kilobytes.
pub const MAX_PENDING_REQUESTS: usize = 100_000;

/// `limits`: what the daemon accepts and how much it does at once.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LimitsSection {
    /// Largest payload accepted on any key, bytes (default 1 MiB).
    pub max_payload_bytes: usize,
    /// Most objects a world may hold (default 1000).
    pub max_objects: usize,
    /// Planning threads at the same time (default 2, at most 256): up to this many plans at
    /// once, and a plan that starts while some are free searches on those too (on at most
    /// [`MAX_SEARCH_THREADS`](crate::planner::planning::MAX_SEARCH_THREADS) threads).
    pub planning_concurrency: usize,
    /// Commands and explain requests taken on at once, planned or waiting for a planning
    /// thread (default 64, at most [`MAX_PENDING_REQUESTS`]); more are refused (`unavailable`)
    /// until one is answered.
    pub max_pending_requests: usize,
    /// How long the start-up scene query waits for perception, milliseconds (default 1000).
    pub scene_query_timeout_ms: u64,
    /// For this long after start, milliseconds, a world that nothing has filled yet asks
    /// perception again every half second (default 10000; 0: ask once). Perception nodes
    /// that connect to the daemon reach a restarted one only when they reconnect.
    pub scene_refill_ms: u64,
}

impl Default for LimitsSection {
    fn default() -> Self {
        Self {
            max_payload_bytes: 1 << 20,
            max_objects: 1000,
            planning_concurrency: 2,
            max_pending_requests: 64,
            scene_query_timeout_ms: 1000,
            scene_refill_ms: 10_000,
        }
    }
}

/// `replan`: see `service::invalidation`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ReplanSection {
    /// A world change invalidates a waiting plan when the changed object's footprint comes
    /// within this distance, metres, of an object the plan touches or of a placement spot
    /// (default 0.25).
    pub invalidation_radius: f64,
    /// An object that moved by at most this distance, metres, since a waiting plan was made
    /// counts as unchanged for it (default 0.005): camera noise must not replan at every frame.
    pub position_tolerance: f64,
    /// A box turned by at most this angle, radians, counts as unchanged (default 0.02).
    pub yaw_tolerance: f64,
    /// A ready plan that no executor starts within this many seconds of its command fails with
    /// "not taken up" (default 600; 0 = waits for ever); a replacement made for a world change
    /// counts from its predecessor's command. A waiting plan is replanned at every nearby
    /// world change, so one that nobody will execute would cost planning time for ever.
    pub ready_timeout_s: u64,
    /// An executing plan with no executor feedback for this many seconds fails: its executor
    /// is taken as gone, and the arms and objects the plan held back are free for others
    /// (default 300; 0 = never).
    pub executor_silence_s: u64,
}

impl Default for ReplanSection {
    fn default() -> Self {
        Self { invalidation_radius: 0.25, position_tolerance: 0.005, yaw_tolerance: 0.02, ready_timeout_s: 600, executor_silence_s: 300 }
    }
}

impl ReplanSection {
    /// The rules that tell a waiting plan's world from the current one.
    pub fn staleness(&self) -> Staleness {
        Staleness { radius: self.invalidation_radius, position_tolerance: self.position_tolerance, yaw_tolerance: self.yaw_tolerance }
    }
}

/// `commands`: how natural-style commands are read.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CommandsSection {
    /// Head nouns (a label's last word, or the word before its complement) to add to a kind of
    /// object, by any of its names, or kinds of the site's own: `{"drink": ["flute"], "toy":
    /// ["duck", "ball"]}` (default none: the built-in kinds alone, see `service::categories`).
    pub kinds: std::collections::BTreeMap<String, Vec<String>>,
}

impl CommandsSection {
    /// The kinds commands are read with: the built-in ones with these words.
    pub fn kinds(&self) -> Result<crate::service::categories::Kinds, ConfigError> {
        crate::service::categories::Kinds::with_site_words(&self.kinds).map_err(|message| ConfigError::Value { key: "commands.kinds".into(), message })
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
        let config: Config = super::json5_value::from_object_text(text, "sections (robot, planner, limits, ...)")
            .map_err(|message| ConfigError::Parse { origin: origin.to_owned(), message })?;
        config.validate()?;
        Ok(config)
    }

    /// Reads and parses a JSON5 file. Relative paths in it (`robot.urdf`,
    /// `zenoh.config_file`) are taken from the file's own folder, as a config that travels
    /// with its URDF expects, not from wherever the daemon was started.
    pub fn from_file(path: &Path) -> Result<Self, ConfigError> {
        let text = std::fs::read_to_string(path)
            .map_err(|source| ConfigError::Read { path: path.to_owned(), source })?;
        let mut config = Self::from_json5(&text, &path.display().to_string())?;
        let folder = path.parent().unwrap_or(Path::new(""));
        for file in [&mut config.robot.urdf, &mut config.zenoh.config_file].into_iter().flatten() {
            if file.is_relative() {
                *file = folder.join(&*file);
            }
        }
        Ok(config)
    }

    /// Applies command-line flags on top of the file. `--mode`, `--listen` and `--connect`
    /// cannot be combined with a Zenoh config file, which is used untouched.
    pub fn apply(&mut self, overrides: &Overrides) -> Result<(), ConfigError> {
        let flags: Vec<&str> = [
            (overrides.mode.is_some(), "--mode"),
            (!overrides.listen.is_empty(), "--listen"),
            (!overrides.connect.is_empty(), "--connect"),
        ]
        .into_iter()
        .filter_map(|(given, flag)| given.then_some(flag))
        .collect();
        if let (Some(file), Some(flag)) = (overrides.zenoh_config.as_ref().or(self.zenoh.config_file.as_ref()), flags.first()) {
            return Err(ConfigError::Value {
                key: "zenoh.config_file".into(),
                message: format!(
                    "{flag} cannot be combined with the Zenoh config file {}, which is used untouched: set it in that file",
                    file.display()
                ),
            });
        }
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
        if !(1..=MAX_PENDING_REQUESTS).contains(&self.limits.max_pending_requests) {
            let message = format!("must be between 1 and {MAX_PENDING_REQUESTS}, got {}", self.limits.max_pending_requests);
            return Err(value("limits.max_pending_requests", message));
        }
        if !(1..=MAX_PLANNING_CONCURRENCY).contains(&self.limits.planning_concurrency) {
            let message = format!("must be between 1 and {MAX_PLANNING_CONCURRENCY}, got {}", self.limits.planning_concurrency);
            return Err(value("limits.planning_concurrency", message));
        }
        if let Some(file) = &self.zenoh.config_file {
            let defaults = ZenohSection::default();
            let set_too = [
                (self.zenoh.mode != defaults.mode, "zenoh.mode"),
                (!self.zenoh.listen.is_empty(), "zenoh.listen"),
                (!self.zenoh.connect.is_empty(), "zenoh.connect"),
                (self.zenoh.multicast != defaults.multicast, "zenoh.multicast"),
            ];
            if let Some((_, key)) = set_too.iter().find(|(set, _)| *set) {
                let message = format!("{key} cannot be combined with the Zenoh config file {}, which is used untouched: set it in that file", file.display());
                return Err(value(key, message));
            }
        }
        for (key, number, what) in [
            ("replan.invalidation_radius", self.replan.invalidation_radius, "distance"),
            ("replan.position_tolerance", self.replan.position_tolerance, "distance"),
            ("replan.yaw_tolerance", self.replan.yaw_tolerance, "angle"),
        ] {
            if !number.is_finite() || number < 0.0 {
                return Err(value(key, format!("{number} is not a finite {what} >= 0")));
            }
        }
        self.commands.kinds()?;
        self.planner.validate().map_err(|e| value("planner", e.to_string()))?;
        self.collision.validate().map_err(|e| value("collision", e.to_string()))?;
        self.ik.validate().map_err(|e| value("ik", e.to_string()))?;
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
    fn a_site_adds_kinds_of_object() {
        let config = Config::from_json5("{commands: {kinds: {Drink: ['Flute'], toy: ['duck']}}}", "t").unwrap();
        let kinds = config.commands.kinds().unwrap();
        assert!(kinds.named("drink").unwrap().covers("flute") && kinds.named("toy").unwrap().covers("duck"));
        // Checked when the config is, with the key named.
        let err = Config::from_json5("{commands: {kinds: {toy: ['rubber duck']}}}", "t").unwrap_err();
        assert!(err.to_string().starts_with("invalid config value commands.kinds: the head noun \"rubber duck\" is not one word"), "{err}");
        assert!(Config::from_json5("{commands: {kinds: {toy: []}}}", "t").is_err());
        assert!(Config::from_json5("{commands: {kinds: {toy: 'duck'}}}", "t").is_err());
        assert!(Config::from_json5("{commands: {kind: {}}}", "t").is_err());
    }

    #[test]
    fn wrong_types_and_bad_values_are_refused() {
        assert!(Config::from_json5("{limits: {max_objects: -1}}", "t").is_err());
        assert!(Config::from_json5("{limits: {planning_concurrency: 0}}", "t").is_err());
        for bad in ["{limits: {max_pending_requests: 0}}", "{limits: {max_pending_requests: 100001}}"] {
            let err = Config::from_json5(bad, "t").unwrap_err();
            assert!(err.to_string().contains("limits.max_pending_requests"), "{err}");
        }
        assert_eq!(Config::from_json5("{limits: {max_pending_requests: 3}}", "t").unwrap().limits.max_pending_requests, 3);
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
                zenoh_config: None,
                demo: true,
            })
            .unwrap();
        assert_eq!(config.robot.name, "justin2");
        assert_eq!(config.zenoh.mode, ZenohMode::Router);
        assert_eq!(config.zenoh.listen, vec!["tcp/127.0.0.1:3".to_owned()]);
        assert_eq!(config.zenoh.connect, vec!["tcp/127.0.0.1:2".to_owned()], "empty flag keeps the file's list");
        assert!(config.demo.enabled);
        assert!(config.apply(&Overrides { robot: Some("x*".into()), ..Overrides::default() }).is_err());
    }

    /// A Zenoh config file is used untouched, so a mode or endpoints given beside it would be
    /// silently ignored: that is refused, naming where each came from.
    #[test]
    fn a_zenoh_config_file_excludes_the_session_keys() {
        let mut config = Config::default();
        config.apply(&Overrides { zenoh_config: Some("z.json5".into()), ..Overrides::default() }).unwrap();
        assert_eq!(config.zenoh.config_file, Some(PathBuf::from("z.json5")));
        for overrides in [
            Overrides { listen: vec!["tcp/127.0.0.1:3".into()], ..Overrides::default() },
            Overrides { connect: vec!["tcp/127.0.0.1:3".into()], ..Overrides::default() },
            Overrides { mode: Some(ZenohMode::Client), ..Overrides::default() },
        ] {
            let mut config = Config::default();
            let err = config.apply(&Overrides { zenoh_config: Some("z.json5".into()), ..overrides }).unwrap_err();
            assert!(err.to_string().contains("used untouched"), "{err}");
        }
        let err = Config::from_json5("{zenoh: {config_file: 'z.json5', listen: ['tcp/127.0.0.1:1']}}", "t").unwrap_err();
        assert!(err.to_string().contains("zenoh.listen"), "{err}");
        let err = Config::from_json5("{zenoh: {config_file: 'z.json5', multicast: true}}", "t").unwrap_err();
        assert!(err.to_string().contains("zenoh.multicast"), "{err}");
    }

    #[test]
    fn relative_paths_are_taken_from_the_config_files_folder() {
        let dir = std::env::temp_dir().join(format!("clearway-config-paths-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let file = dir.join("clearway.json5");
        std::fs::write(&file, "{robot: {urdf: 'robots/r.urdf'}, zenoh: {config_file: '/etc/z.json5'}}").unwrap();
        let config = Config::from_file(&file).unwrap();
        std::fs::remove_dir_all(&dir).unwrap();
        assert_eq!(config.robot.urdf, Some(dir.join("robots/r.urdf")));
        assert_eq!(config.zenoh.config_file, Some(PathBuf::from("/etc/z.json5")), "absolute paths stay");
    }

    /// "Every key is optional" holds inside an arm too: the fields given replace Justin's,
    /// the others keep them.
    #[test]
    fn an_arm_given_in_part_keeps_justins_other_fields() {
        let config = Config::from_json5("{robot: {spec: {right: {tip_link: 'right_hand'}, left: {preferred: {}}}}}", "t").unwrap();
        let justin = RobotSpec::default();
        assert_eq!(config.robot.spec.right.tip_link, "right_hand");
        assert_eq!(config.robot.spec.right.base_link, justin.right.base_link);
        assert_eq!(config.robot.spec.right.rest, justin.right.rest);
        assert_eq!(config.robot.spec.right.preferred, justin.right.preferred);
        assert!(config.robot.spec.left.preferred.is_empty());
        assert_eq!(config.robot.spec.left.hand_links, justin.left.hand_links);
        let err = Config::from_json5("{robot: {spec: {right: {tip_lnk: 'x'}}}}", "t").unwrap_err();
        assert!(err.to_string().contains("tip_lnk"), "{err}");
    }

    /// Counts and durations are whole numbers as written: a fraction, a negative number, a
    /// word or NaN is refused with its key, and so is a config that is not an object.
    #[test]
    fn values_of_the_wrong_type_are_refused_with_their_key() {
        for (text, says) in [
            ("{replan: {ready_timeout_s: 1.9}}", "replan.ready_timeout_s: invalid type: floating point `1.9`, expected u64"),
            ("{replan: {executor_silence_s: -300}}", "replan.executor_silence_s: invalid value: integer `-300`, expected u64"),
            ("{limits: {max_objects: 1.5}}", "limits.max_objects: invalid type: floating point `1.5`"),
            ("{limits: {max_objects: 'many'}}", "limits.max_objects: invalid type: string \"many\""),
            ("{collision: {matrix_samples: 10.7}}", "collision.matrix_samples: invalid type: floating point `10.7`"),
            ("{planner: {threshold: NaN}}", "planner.threshold is NaN"),
            ("{limits: {scene_refill_ms: 18446744073709551616}}", "too large for any option"),
            ("[{name: 'rollin'}]", "it must be an object ({...}) of sections"),
            ("{robot: {name: 'a'}, robot: {name: 'b'}}", "robot is given twice"),
        ] {
            let err = Config::from_json5(text, "t").unwrap_err().to_string();
            assert!(err.contains(says), "{text}: {err}");
        }
        // Whole numbers still fill float options, and hex counts are counts.
        let config = Config::from_json5("{replan: {position_tolerance: 0}, limits: {max_objects: 0x20}}", "t").unwrap();
        assert_eq!((config.replan.position_tolerance, config.limits.max_objects), (0.0, 32));
    }

    #[test]
    fn limits_that_would_spawn_thousands_of_threads_and_bad_ik_values_are_refused() {
        let err = Config::from_json5("{limits: {planning_concurrency: 100000}}", "t").unwrap_err();
        assert!(err.to_string().contains("limits.planning_concurrency"), "{err}");
        Config::from_json5("{limits: {planning_concurrency: 256}}", "t").unwrap();
        let err = Config::from_json5("{ik: {position_tolerance: -1}}", "t").unwrap_err();
        assert!(err.to_string().contains("ik.position_tolerance"), "{err}");
        let err = Config::from_json5("{planner: {sector_width: 1e-9}}", "t").unwrap_err();
        assert!(err.to_string().contains("planner.sector_width"), "{err}");
    }
}
