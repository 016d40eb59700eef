//! `clearwayd`: the clearway daemon and its offline tools. Glue only.

use clap::{Parser, Subcommand};
use clearway::tools;

#[derive(Debug, Parser)]
#[command(name = "clearwayd", version, about = "Task planner for manipulation in clutter, over Zenoh")]
struct Cli {
    #[command(subcommand)]
    tool: Option<Tool>,
}

#[derive(Debug, Subcommand)]
enum Tool {
    /// Forward and inverse kinematics on JSON lines (stdin to stdout).
    Kinematics(tools::kinematics_cli::KinematicsArgs),
    /// Collision queries on JSON lines (stdin to stdout).
    Collision(tools::collision_cli::CollisionArgs),
    /// Plan offline for a scene file and print the plan as JSON.
    Plan(tools::plan_cli::PlanArgs),
}

fn main() -> anyhow::Result<()> {
    let cli = Cli::parse();
    match cli.tool {
        Some(Tool::Kinematics(args)) => tools::kinematics_cli::run(&args)?,
        Some(Tool::Collision(args)) => tools::collision_cli::run(&args)?,
        Some(Tool::Plan(args)) => tools::plan_cli::run(&args)?,
        None => anyhow::bail!("the daemon is not built yet"),
    }
    Ok(())
}
