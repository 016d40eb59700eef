//! `clearwayd collision`: collision queries on JSON lines, stdin to stdout, for users and for
//! the cross-check against coal.
//!
//! The robot is the URDF of `--urdf FILE` (default the embedded Justin URDF). The collision
//! model (shapes and allowed-pairs matrix) is built once at start, from `--samples` random
//! configurations seeded by `--seed`. `--print-matrix` prints the matrix and exits.
//!
//! Every non-blank input line is one JSON request and gets exactly one JSON line back; a
//! malformed or refused request gets `{"error": "..."}` and the tool reads on.
//!
//! Requests:
//! - `{"op":"info"}` -> `{"robot", "links": [links with geometry], "variables": [joint names],
//!   "self_pairs": [[a, b], ...] (checked after the matrix), "allowed": [{"a","b","reason"}],
//!   "margin", "samples"}`.
//! - `{"op":"check", "q": {joint: value}, "objects": [scene objects], "table": {x, y,
//!   thickness} | null, "margin": m, "allow": [[link, object or link], ...]}` ->
//!   `{"free": bool, "pairs": [{"a", "b", "distance"}]}`, every pair within the margin.
//!   Every field but `op` is optional: joints left out are 0, no objects, the default table
//!   (method.md) when `table` is absent and none when it is `null`, the configured margin, no
//!   allowed contacts. `objects` use the scene format of `clearway-proto` (`ObjectMsg`).
//!   In `allow`, the second name is an object id, `table`, or a link name.
//! - `{"op":"distances", ...same fields...}` -> `{"pairs": [{"a", "b", "distance"}]}`: the
//!   exact distance (0 when overlapping) of every checked pair not allowed.

use std::collections::BTreeMap;
use std::io::Write;
use std::path::PathBuf;

use clearway_proto::scene::{ObjectMsg, TableMsg};
use serde::{Deserialize, Deserializer};
use serde_json::{json, Value};

use crate::defaults::JUSTIN_URDF;
use crate::planner::collision::{
    check_margin, AllowedContacts, CollisionError, CollisionPair, CollisionParams, EnvObject, Environment,
    RobotCollisionModel, TableBox, DEFAULT_MARGIN, DEFAULT_MATRIX_SAMPLES, DEFAULT_SEED, TABLE_NAME,
};
use crate::planner::robot_model::{RobotModel, RobotModelError};

/// Arguments of `clearwayd collision`.
#[derive(Debug, clap::Args)]
pub struct CollisionArgs {
    /// The robot's URDF (default: the embedded Justin URDF).
    #[arg(long)]
    pub urdf: Option<PathBuf>,
    /// Random configurations for the allowed-pairs matrix.
    #[arg(long, default_value_t = DEFAULT_MATRIX_SAMPLES)]
    pub samples: usize,
    /// Seed of the matrix's sampling.
    #[arg(long, default_value_t = DEFAULT_SEED)]
    pub seed: u64,
    /// Default margin of queries, metres.
    #[arg(long, default_value_t = DEFAULT_MARGIN)]
    pub margin: f64,
    /// Print the allowed-pairs matrix and exit.
    #[arg(long)]
    pub print_matrix: bool,
}

/// Why `clearwayd collision` failed.
#[derive(Debug, thiserror::Error)]
pub enum CollisionCliError {
    /// The URDF file could not be read.
    #[error("cannot read URDF {path:?}: {source}")]
    ReadUrdf {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The URDF is not a usable robot.
    #[error(transparent)]
    Model(#[from] RobotModelError),
    /// The collision model could not be built.
    #[error(transparent)]
    Collision(#[from] CollisionError),
    /// Reading stdin or writing stdout failed.
    #[error("I/O: {0}")]
    Io(#[from] std::io::Error),
}

/// One request line.
#[derive(Debug, Deserialize)]
#[serde(tag = "op", rename_all = "snake_case", deny_unknown_fields)]
enum Request {
    Info {},
    Check(Query),
    Distances(Query),
}

fn present<'de, D: Deserializer<'de>>(d: D) -> Result<Option<Option<TableMsg>>, D::Error> {
    Ok(Some(Option::deserialize(d)?))
}

/// The configuration, world and allowances of one `check` or `distances`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct Query {
    #[serde(default)]
    q: BTreeMap<String, f64>,
    #[serde(default)]
    objects: Vec<ObjectMsg>,
    /// Absent: the default table; `null`: none.
    #[serde(default, deserialize_with = "present")]
    table: Option<Option<TableMsg>>,
    #[serde(default)]
    margin: Option<f64>,
    #[serde(default)]
    allow: Vec<[String; 2]>,
}

/// A scene object as the collision checker sees it.
pub fn env_object(o: &ObjectMsg) -> EnvObject {
    EnvObject { id: o.id.clone(), shape: crate::convert::object_from_msg(o).shape, position: o.position }
}

struct Session {
    robot: RobotModel,
    collision: RobotCollisionModel,
}

impl Session {
    fn info(&self) -> Value {
        let c = &self.collision;
        let name = |l: usize| self.robot.links[l].name.clone();
        json!({
            "robot": self.robot.name,
            "links": c.collision_links().iter().map(|&l| name(l)).collect::<Vec<_>>(),
            "variables": self.robot.variables.iter().map(|v| v.name.clone()).collect::<Vec<_>>(),
            "self_pairs": c.self_pairs().into_iter().map(|(a, b)| [name(a), name(b)]).collect::<Vec<_>>(),
            "allowed": c.matrix().allowed_pairs().into_iter()
                .map(|(a, b, r)| json!({"a": name(a), "b": name(b), "reason": r.as_str()}))
                .collect::<Vec<_>>(),
            "margin": c.margin(),
            "samples": c.matrix().samples(),
        })
    }

    fn prepare(&self, query: &Query) -> Result<(Vec<f64>, Environment, f64, AllowedContacts), String> {
        let mut q = vec![0.0; self.robot.variables.len()];
        for (joint, value) in &query.q {
            let v = self.robot.variable_id(joint).ok_or_else(|| format!("unknown joint variable {joint:?}"))?;
            if !value.is_finite() {
                return Err(format!("joint {joint:?} has a non-finite value {value}"));
            }
            q[v] = *value;
        }
        let table = match &query.table {
            None => Some(TableBox::default()),
            Some(None) => None,
            Some(Some(t)) => Some(TableBox { x: t.x, y: t.y, thickness: t.thickness }),
        };
        let objects: Vec<EnvObject> = query.objects.iter().map(env_object).collect();
        let env = Environment::new(table, &objects).map_err(|e| e.to_string())?;
        let margin = query.margin.unwrap_or(self.collision.margin());
        check_margin(margin).map_err(|e| e.to_string())?;
        let mut allowed = AllowedContacts::none();
        for [link, other] in &query.allow {
            let l = self.robot.link_id(link).ok_or_else(|| format!("allow: unknown link {link:?}"))?;
            let body = env.object(other).or_else(|| if other == TABLE_NAME { env.table() } else { None });
            match (body, self.robot.link_id(other)) {
                (Some(e), _) => {
                    allowed.allow_env(l, e);
                }
                (None, Some(o)) => {
                    allowed.allow_links(l, o);
                }
                (None, None) => return Err(format!("allow: {other:?} is neither an object, the table nor a link")),
            }
        }
        Ok((q, env, margin, allowed))
    }

    fn answer(&self, line: &str) -> Value {
        let request: Request = match serde_json::from_str(line) {
            Ok(r) => r,
            Err(e) => return json!({"error": format!("malformed request: {e}")}),
        };
        let result = match request {
            Request::Info {} => Ok(self.info()),
            Request::Check(query) => self.prepare(&query).map(|(q, env, margin, allowed)| {
                let poses = self.robot.link_poses(&q);
                let free = self.collision.is_free(&poses, &env, margin, &allowed);
                let pairs = self.collision.collisions(&poses, &env, margin, &allowed);
                json!({"free": free, "pairs": pairs_json(&pairs)})
            }),
            Request::Distances(query) => self.prepare(&query).map(|(q, env, _, allowed)| {
                let poses = self.robot.link_poses(&q);
                json!({"pairs": pairs_json(&self.collision.distances(&poses, &env, &allowed))})
            }),
        };
        result.unwrap_or_else(|e| json!({"error": e}))
    }
}

fn pairs_json(pairs: &[CollisionPair]) -> Vec<Value> {
    pairs.iter().map(|p| json!({"a": p.a_name, "b": p.b_name, "distance": p.distance})).collect()
}

/// Runs `clearwayd collision`.
pub fn run(args: &CollisionArgs) -> Result<(), CollisionCliError> {
    let text = match &args.urdf {
        Some(path) => {
            std::fs::read_to_string(path).map_err(|source| CollisionCliError::ReadUrdf { path: path.clone(), source })?
        }
        None => JUSTIN_URDF.to_owned(),
    };
    let robot = RobotModel::from_urdf_str(&text)?;
    let params = CollisionParams { margin: args.margin, matrix_samples: args.samples, seed: args.seed, ..Default::default() };
    let collision = RobotCollisionModel::from_params(&robot, &params)?;
    let stdout = std::io::stdout();
    let mut out = stdout.lock();
    if args.print_matrix {
        write!(out, "{}", collision.matrix())?;
        return Ok(());
    }
    let session = Session { robot, collision };
    for line in super::request_lines(std::io::stdin().lock()) {
        let answer = match line? {
            Ok(line) => session.answer(&line),
            Err(message) => json!({"error": message}),
        };
        writeln!(out, "{answer}")?;
        out.flush()?;
    }
    Ok(())
}
