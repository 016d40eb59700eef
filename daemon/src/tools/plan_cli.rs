//! `clearwayd plan`: plans offline for a scene file and prints the plan as JSON, in the form
//! the daemon publishes (`clearway_proto::PlanMsg`, plan_id "" and world_revision 0).
//!
//! `clearwayd plan --scene FILE --target ID [--arms right,left] [--checks heuristic|full]
//! [--explain] [--params FILE] [--robot justin|reach-sphere] [--threads N]`. The scene file is a
//! bare scene or a fixture (whose `scene` key holds it; its `request.target` is then the
//! default target). `--explain` prints the explanation (histograms, brute-force reachability, removal tree)
//! instead of the plan. `--params` reads the planner parameters (JSON5, the config's
//! `planner` section).

use std::io::Write;
use std::path::PathBuf;

use clap::ValueEnum;
use clearway_proto::SceneMsg;

use crate::convert::{explanation_to_msg, plan_to_msg, world_from_scene};
use crate::defaults::JUSTIN_URDF;
use crate::planner::arm::Arm;
use crate::planner::collision::CollisionParams;
use crate::planner::kinematics::IkParams;
use crate::planner::params::PlannerParams;
use crate::planner::plan::{Checks, PlanError, PlanRequest};
use crate::planner::planning::{explain, plan_with_threads, MAX_SEARCH_THREADS};
use crate::planner::reach_sphere_robot::ReachSphereRobot;
use crate::planner::robot_oracle::RobotOracle;
use crate::planner::robot_spec::RobotSpec;
use crate::planner::urdf_robot::{UrdfRobot, UrdfRobotError};
use crate::planner::world::{Table, WorldError};

/// An arm on the command line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ArmArg {
    /// The right arm.
    Right,
    /// The left arm.
    Left,
}

/// The checks on the command line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ChecksArg {
    /// Open sectors only, no IK, no collision.
    Heuristic,
    /// IK and collision (default).
    Full,
}

/// The robot that answers IK and collision.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum RobotArg {
    /// Justin, from the embedded `config/robots/justin.urdf` with the default spec.
    Justin,
    /// The simple reach-sphere robot (for tests of the planning logic).
    ReachSphere,
}

/// Arguments of `clearwayd plan`.
#[derive(Debug, clap::Args)]
pub struct PlanArgs {
    /// A scene file (JSON): a bare scene, or a fixture with a `scene` key.
    #[arg(long)]
    pub scene: PathBuf,
    /// The target's id (default: the fixture's `request.target`).
    #[arg(long)]
    pub target: Option<String>,
    /// Arms allowed, comma-separated (default both).
    #[arg(long, value_enum, value_delimiter = ',', default_values_t = [ArmArg::Right, ArmArg::Left])]
    pub arms: Vec<ArmArg>,
    /// Which checks decide feasibility.
    #[arg(long, value_enum, default_value_t = ChecksArg::Full)]
    pub checks: ChecksArg,
    /// Print the explanation (histograms, reachability, tree) instead of the plan.
    #[arg(long)]
    pub explain: bool,
    /// Planner parameters (JSON5 object with the fields of the `planner` config section).
    #[arg(long)]
    pub params: Option<PathBuf>,
    /// The robot.
    #[arg(long, value_enum, default_value_t = RobotArg::Justin)]
    pub robot: RobotArg,
    /// Threads that search the removal tree's layers (the plan is the same for any count).
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u64).range(1..=MAX_SEARCH_THREADS as u64))]
    pub threads: u64,
}

/// Why `clearwayd plan` failed.
#[derive(Debug, thiserror::Error)]
pub enum PlanCliError {
    /// A file could not be read.
    #[error("cannot read {path}: {source}")]
    Read {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// A file is not what it should be.
    #[error("{path}: {message}")]
    Parse {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// No `--target` and no fixture request to take it from.
    #[error("no --target given and {path} has no request.target")]
    NoTarget {
        /// The scene file.
        path: PathBuf,
    },
    /// The scene is not a valid world.
    #[error(transparent)]
    World(#[from] WorldError),
    /// The planner could not answer.
    #[error(transparent)]
    Plan(#[from] PlanError),
    /// The robot could not be built.
    #[error(transparent)]
    Robot(#[from] UrdfRobotError),
    /// Writing the answer failed.
    #[error("cannot write the answer: {0}")]
    Write(#[from] std::io::Error),
}

fn read(path: &PathBuf) -> Result<String, PlanCliError> {
    std::fs::read_to_string(path).map_err(|source| PlanCliError::Read { path: path.clone(), source })
}

/// Runs `clearwayd plan`.
pub fn run(args: &PlanArgs) -> Result<(), PlanCliError> {
    let text = read(&args.scene)?;
    let parse_err = |message: String| PlanCliError::Parse { path: args.scene.clone(), message };
    let scene: SceneMsg = crate::service::payload::decode_scene_file(&text).map_err(parse_err)?;
    let doc: serde_json::Value = serde_json::from_str(&text).map_err(|e| parse_err(e.to_string()))?;
    let target = match &args.target {
        Some(t) => t.clone(),
        None => doc
            .pointer("/request/target")
            .and_then(|t| t.as_str())
            .map(str::to_owned)
            .ok_or_else(|| PlanCliError::NoTarget { path: args.scene.clone() })?,
    };
    let params = match &args.params {
        None => PlannerParams::default(),
        Some(path) => {
            let params: PlannerParams = crate::service::json5_value::from_object_text(&read(path)?, "planner parameters")
                .map_err(|message| PlanCliError::Parse { path: path.clone(), message })?;
            params.validate().map_err(|e| PlanCliError::Parse { path: path.clone(), message: e.to_string() })?;
            params
        }
    };
    let world = world_from_scene(&scene, &Table::default())?;
    let arms: Vec<Arm> = args
        .arms
        .iter()
        .map(|a| match a {
            ArmArg::Right => Arm::Right,
            ArmArg::Left => Arm::Left,
        })
        .collect();
    let checks = match args.checks {
        ChecksArg::Heuristic => Checks::Heuristic,
        ChecksArg::Full => Checks::Full,
    };
    let robot: Box<dyn RobotOracle> = match args.robot {
        RobotArg::Justin => Box::new(UrdfRobot::new(JUSTIN_URDF, &RobotSpec::default(), IkParams::default(), &CollisionParams::default())?),
        RobotArg::ReachSphere => Box::new(ReachSphereRobot::default()),
    };
    let json = if args.explain {
        let explanation = explain(&world, robot.as_ref(), &params, &target, &arms, checks)?;
        serde_json::to_string_pretty(&explanation_to_msg(&explanation, 0))
    } else {
        let plan = plan_with_threads(&world, robot.as_ref(), &params, &PlanRequest { target, arms, checks }, args.threads as usize)?;
        serde_json::to_string_pretty(&plan_to_msg(&plan, "", 0))
    }
    .map_err(std::io::Error::other)?;
    let mut out = std::io::stdout().lock();
    writeln!(out, "{json}")?;
    Ok(())
}
