//! `clearwayd kinematics`: forward and inverse kinematics on JSON lines, for users and for
//! cross-checks against Pinocchio and TRAC-IK.
//!
//! Usage: `clearwayd kinematics [--urdf FILE] [--base LINK --tip LINK] [--free-torso]`.
//! Without `--urdf` the embedded Justin URDF is used with two chains, `right`
//! (`world` -> `right_tcp`) and `left` (`world` -> `left_tcp`), the torso locked unless
//! `--free-torso`. With `--base/--tip` there is one chain, `main`; the torso joints of the
//! default robot spec are locked in it when the URDF has them and `--free-torso` is absent.
//!
//! Every stdin line is one JSON request; every request gets exactly one JSON line on stdout,
//! in order. A request may carry an `"id"`, which is echoed. Requests:
//! - `{"op":"info"}` -> `{"ok":true,"op":"info","robot":..,"links":[..],"joints":[..],
//!   "variables":[{"name","lower","upper"}..],"chains":{name:{"base","tip","variables":[..]}}}`
//!   (limits of continuous joints are `null`).
//! - `{"op":"fk","q":{joint:value,..}}` -> `{"ok":true,"op":"fk","links":{link:{"position":
//!   [x,y,z],"quaternion":[x,y,z,w]}}}`: every link's pose in the root frame. Variables not
//!   named are 0.
//! - `{"op":"ik","chain":"right","target":{"position":[..],"quaternion":[x,y,z,w]},
//!   "seed":{joint:value,..},"preferred":{joint:value,..},"rng_seed":N}` (`seed`,
//!   `preferred` and `rng_seed` optional; unnamed seed variables are 0, `rng_seed` 0) ->
//!   `{"ok":true,"op":"ik","solved":bool,"q":{variable:value,..},"position_error":m,
//!   "orientation_error":rad,"iterations":n,"restarts":n,"time_us":t}`; when not solved,
//!   `q` is the best configuration found. `time_us` is the solve's wall time, measured here.
//! - Anything malformed -> `{"ok":false,"error":"..."}`, and the tool reads on.

use std::collections::BTreeMap;
use std::io::Write;
use std::path::PathBuf;
use std::time::Instant;

use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::Deserialize;
use serde_json::{json, Value};

use crate::defaults::JUSTIN_URDF;
use crate::planner::kinematics::{Chain, IkOutcome, IkParams, IkSolver, KinematicsError};
use crate::planner::robot_model::RobotModel;
use crate::planner::robot_spec::RobotSpec;

/// Arguments of `clearwayd kinematics`.
#[derive(Debug, clap::Args)]
pub struct KinematicsArgs {
    /// URDF file to load instead of the embedded Justin robot.
    #[arg(long)]
    pub urdf: Option<PathBuf>,
    /// Base link of the single chain `main` (with --tip).
    #[arg(long, requires = "tip")]
    pub base: Option<String>,
    /// Tip link of the single chain `main` (with --base).
    #[arg(long, requires = "base")]
    pub tip: Option<String>,
    /// Let IK move the torso joints too (the torso's mimic joint is followed).
    #[arg(long)]
    pub free_torso: bool,
}

/// Why `clearwayd kinematics` failed (errors of single requests are answered on stdout).
#[derive(Debug, thiserror::Error)]
pub enum KinematicsCliError {
    /// The URDF file could not be read.
    #[error("cannot read URDF {path:?}: {source}")]
    ReadUrdf {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// A foreign URDF without --base/--tip: no chain to work on.
    #[error("--urdf needs --base and --tip to name a chain")]
    NoChain,
    /// The robot or a chain could not be built.
    #[error(transparent)]
    Kinematics(#[from] KinematicsError),
    /// stdin or stdout failed.
    #[error("I/O error: {0}")]
    Io(#[from] std::io::Error),
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct PoseIn {
    position: [f64; 3],
    quaternion: [f64; 4],
}

#[derive(Debug, Deserialize)]
#[serde(tag = "op", rename_all = "lowercase", deny_unknown_fields)]
enum Request {
    Info {
        #[serde(default)]
        id: Option<Value>,
    },
    Fk {
        #[serde(default)]
        id: Option<Value>,
        #[serde(default)]
        q: BTreeMap<String, f64>,
    },
    Ik {
        #[serde(default)]
        id: Option<Value>,
        chain: String,
        target: PoseIn,
        #[serde(default)]
        seed: BTreeMap<String, f64>,
        #[serde(default)]
        preferred: Option<BTreeMap<String, f64>>,
        #[serde(default)]
        rng_seed: u64,
    },
}

/// The loaded robot and its named chains.
struct Session {
    model: RobotModel,
    chains: BTreeMap<String, Chain>,
    solver: IkSolver,
}

impl Session {
    fn new(args: &KinematicsArgs) -> Result<Self, KinematicsCliError> {
        let text = match &args.urdf {
            Some(path) => {
                std::fs::read_to_string(path).map_err(|source| KinematicsCliError::ReadUrdf { path: path.clone(), source })?
            }
            None => JUSTIN_URDF.to_owned(),
        };
        let model = RobotModel::from_urdf_str(&text).map_err(KinematicsError::from)?;
        let spec = RobotSpec::default();
        let locked: Vec<&str> = if args.free_torso {
            Vec::new()
        } else {
            spec.torso.joints.iter().map(String::as_str).filter(|j| model.variable_id(j).is_some()).collect()
        };
        let mut chains = BTreeMap::new();
        match (&args.base, &args.tip) {
            (Some(base), Some(tip)) => {
                chains.insert("main".to_owned(), Chain::new(&model, base, tip, &locked)?);
            }
            _ if args.urdf.is_some() => return Err(KinematicsCliError::NoChain),
            _ => {
                for (name, arm) in [("right", &spec.right), ("left", &spec.left)] {
                    chains.insert(name.to_owned(), Chain::new(&model, &arm.base_link, &arm.tip_link, &locked)?);
                }
            }
        }
        Ok(Self { model, chains, solver: IkSolver::new(IkParams::default()) })
    }

    fn configuration(&self, values: &BTreeMap<String, f64>) -> Result<Vec<f64>, String> {
        let mut q = vec![0.0; self.model.variables.len()];
        for (name, value) in values {
            let id = self.model.variable_id(name).ok_or_else(|| format!("unknown variable {name:?}"))?;
            if !value.is_finite() {
                return Err(format!("value of {name:?} is not finite"));
            }
            q[id] = *value;
        }
        Ok(q)
    }

    fn named(&self, q: &[f64]) -> serde_json::Map<String, Value> {
        self.model.variables.iter().zip(q).map(|(v, x)| (v.name.clone(), json!(x))).collect()
    }

    fn answer(&self, line: &str) -> Value {
        let request: Request = match serde_json::from_str(line) {
            Ok(r) => r,
            Err(e) => return json!({"ok": false, "error": format!("malformed request: {e}")}),
        };
        let (id, result) = match request {
            Request::Info { id } => (id, Ok(self.info())),
            Request::Fk { id, q } => (id, self.fk(&q)),
            Request::Ik { id, chain, target, seed, preferred, rng_seed } => {
                (id, self.ik(&chain, &target, &seed, preferred.as_ref(), rng_seed))
            }
        };
        let mut out = match result {
            Ok(v) => v,
            Err(e) => json!({"ok": false, "error": e}),
        };
        if let (Some(id), Some(map)) = (id, out.as_object_mut()) {
            map.insert("id".into(), id);
        }
        out
    }

    fn info(&self) -> Value {
        let finite = |x: f64| if x.is_finite() { json!(x) } else { Value::Null };
        let variables: Vec<Value> = self
            .model
            .variables
            .iter()
            .map(|v| json!({"name": v.name, "lower": finite(v.limits[0]), "upper": finite(v.limits[1])}))
            .collect();
        let chains: serde_json::Map<String, Value> = self
            .chains
            .iter()
            .map(|(name, c)| (name.clone(), json!({"base": c.base(), "tip": c.tip(), "variables": c.variable_names()})))
            .collect();
        json!({
            "ok": true, "op": "info", "robot": self.model.name,
            "links": self.model.links.iter().map(|l| l.name.as_str()).collect::<Vec<_>>(),
            "joints": self.model.joints.iter().map(|j| j.name.as_str()).collect::<Vec<_>>(),
            "variables": variables, "chains": chains,
        })
    }

    fn fk(&self, values: &BTreeMap<String, f64>) -> Result<Value, String> {
        let q = self.configuration(values)?;
        let poses = self.model.link_poses(&q);
        let links: serde_json::Map<String, Value> =
            self.model.links.iter().zip(&poses).map(|(l, p)| (l.name.clone(), pose_json(p))).collect();
        Ok(json!({"ok": true, "op": "fk", "links": links}))
    }

    fn ik(
        &self,
        chain_name: &str,
        target: &PoseIn,
        seed: &BTreeMap<String, f64>,
        preferred: Option<&BTreeMap<String, f64>>,
        rng_seed: u64,
    ) -> Result<Value, String> {
        let chain = self.chains.get(chain_name).ok_or_else(|| {
            KinematicsError::UnknownChain { name: chain_name.to_owned(), known: self.chains.keys().cloned().collect() }
                .to_string()
        })?;
        let [qx, qy, qz, qw] = target.quaternion;
        let quaternion = Quaternion::new(qw, qx, qy, qz);
        let norm = quaternion.norm();
        if !norm.is_finite() || norm < 1e-9 || target.position.iter().any(|v| !v.is_finite() || v.abs() > MAX_TARGET_DISTANCE) {
            return Err("target needs a finite position within 1000 m of the base and a non-zero quaternion".into());
        }
        let [x, y, z] = target.position;
        let target = Isometry3::from_parts(Translation3::new(x, y, z), UnitQuaternion::from_quaternion(quaternion));
        let seed = self.configuration(seed)?;
        let preferred = preferred.map(|p| self.configuration(p)).transpose()?;
        let mut rng = ChaCha8Rng::seed_from_u64(rng_seed);
        let start = Instant::now();
        let outcome = self.solver.solve(chain, &target, &seed, preferred.as_deref(), &mut rng).map_err(|e| e.to_string())?;
        let time_us = start.elapsed().as_secs_f64() * 1e6;
        let (solved, q, pe, oe, iterations, restarts) = match &outcome {
            IkOutcome::Solved(s) => (true, &s.q, s.position_error, s.orientation_error, s.iterations, s.restarts),
            IkOutcome::NotReachable(f) => (false, &f.best_q, f.position_error, f.orientation_error, f.iterations, f.restarts),
        };
        Ok(json!({
            "ok": true, "op": "ik", "solved": solved, "q": self.named(q),
            "position_error": pe, "orientation_error": oe,
            "iterations": iterations, "restarts": restarts, "time_us": time_us,
        }))
    }
}

/// The farthest an IK target may be from the base on any axis, metres: far beyond any arm,
/// and near enough that residuals stay finite numbers (at 1e300 m their squares overflow).
const MAX_TARGET_DISTANCE: f64 = 1000.0;

fn pose_json(p: &Isometry3<f64>) -> Value {
    let t = p.translation.vector;
    let q = p.rotation.quaternion();
    json!({"position": [t.x, t.y, t.z], "quaternion": [q.i, q.j, q.k, q.w]})
}

/// Runs `clearwayd kinematics`: loads the robot, then answers stdin's JSON lines on stdout.
pub fn run(args: &KinematicsArgs) -> Result<(), KinematicsCliError> {
    let session = Session::new(args)?;
    let stdin = std::io::stdin();
    let stdout = std::io::stdout();
    let mut out = std::io::BufWriter::new(stdout.lock());
    for line in super::request_lines(stdin.lock()) {
        let answer = match line? {
            Ok(line) => session.answer(&line),
            Err(message) => json!({"ok": false, "error": message}),
        };
        serde_json::to_writer(&mut out, &answer).map_err(std::io::Error::from)?;
        out.write_all(b"\n")?;
        out.flush()?;
    }
    Ok(())
}
