//! `clearwayd`: the clearway daemon and its offline tools. Glue only.

use std::path::PathBuf;

use anyhow::Context;
use clap::{Parser, Subcommand};
use clearway::service::{self, Config, Overrides, ZenohMode};
use clearway::{defaults, tools};
use clearway_proto::SceneMsg;

/// mimalloc: the planner makes tens of thousands of small, short-lived allocations per plan
/// (configurations, contact lists, histograms); against the system allocator it saves 4% of a
/// plan's instructions and about a tenth of the daemon's CPU per command under load.
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;

#[derive(Debug, Parser)]
// The daemon's flags mean nothing to the offline tools: given with one, they are refused
// rather than silently ignored.
#[command(name = "clearwayd", version, about = "Task planner for manipulation in clutter, over Zenoh", args_conflicts_with_subcommands = true)]
struct Cli {
    #[command(subcommand)]
    tool: Option<Tool>,
    #[command(flatten)]
    daemon: DaemonArgs,
}

/// Flags of the daemon (the invocation without a subcommand).
#[derive(Debug, clap::Args)]
struct DaemonArgs {
    /// JSON5 config file (default: the embedded config/clearway.json5).
    #[arg(long, value_name = "FILE")]
    config: Option<PathBuf>,
    /// The robot's name, the {robot} of every key.
    #[arg(long, value_name = "NAME")]
    robot: Option<String>,
    /// Zenoh session mode.
    #[arg(long, value_enum)]
    mode: Option<ZenohMode>,
    /// Zenoh endpoint to listen on, e.g. tcp/127.0.0.1:7447 (repeatable).
    #[arg(long, value_name = "EP")]
    listen: Vec<String>,
    /// Zenoh endpoint to connect to (repeatable).
    #[arg(long, value_name = "EP")]
    connect: Vec<String>,
    /// A Zenoh config file, used untouched (TLS, authentication, access control).
    #[arg(long, value_name = "FILE")]
    zenoh_config: Option<PathBuf>,
    /// A scene (JSON: a scene, or a fixture with a "scene" field) to start with.
    #[arg(long, value_name = "FILE")]
    scene: Option<PathBuf>,
    /// Start with the paper's experiment-1 scene, plan "grasp the green bottle with the right
    /// hand" over Zenoh, print the plan, keep serving.
    #[arg(long)]
    demo: bool,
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
    let tool = match cli.tool {
        Some(Tool::Kinematics(args)) => tools::kinematics_cli::run(&args).map_err(anyhow::Error::from),
        Some(Tool::Collision(args)) => tools::collision_cli::run(&args).map_err(anyhow::Error::from),
        Some(Tool::Plan(args)) => tools::plan_cli::run(&args).map_err(anyhow::Error::from),
        None => return run_daemon(cli.daemon),
    };
    match tool {
        Err(e) if reader_went_away(&e) => Ok(()),
        other => other,
    }
}

/// Whether `e` is a write to a pipe whose reader has gone (`clearwayd plan ... | head`): the
/// reader took what it wanted, so the tool stops quietly, as Unix tools do.
fn reader_went_away(e: &anyhow::Error) -> bool {
    e.chain().any(|cause| cause.downcast_ref::<std::io::Error>().is_some_and(|io| io.kind() == std::io::ErrorKind::BrokenPipe))
}

fn read_scene(path: &PathBuf) -> anyhow::Result<SceneMsg> {
    let text = std::fs::read_to_string(path).with_context(|| format!("reading scene file {}", path.display()))?;
    parse_scene(&text).with_context(|| format!("scene file {}", path.display()))
}

/// A scene, or a fixture object whose `scene` field is one.
fn parse_scene(text: &str) -> anyhow::Result<SceneMsg> {
    clearway::service::payload::decode_scene_file(text).map_err(anyhow::Error::msg)
}

fn run_daemon(args: DaemonArgs) -> anyhow::Result<()> {
    let mut config = match &args.config {
        Some(path) => Config::from_file(path)?,
        None => Config::from_json5(defaults::DEFAULT_CONFIG, "embedded defaults")?,
    };
    config.apply(&Overrides {
        robot: args.robot,
        mode: args.mode,
        listen: args.listen,
        connect: args.connect,
        zenoh_config: args.zenoh_config,
        demo: args.demo,
    })?;
    let filter = tracing_subscriber::EnvFilter::try_from_default_env()
        .or_else(|_| tracing_subscriber::EnvFilter::try_new(&config.logging.level))
        // The filter error repeats its own message as its source: one line says it all.
        .map_err(|e| anyhow::anyhow!("logging.level {:?} is not a valid tracing filter: {e}", config.logging.level))?;
    tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_writer(std::io::stderr)
        .with_ansi(std::io::IsTerminal::is_terminal(&std::io::stderr()))
        .init();
    let scene = match (&args.scene, config.demo.enabled) {
        (Some(path), _) => Some(read_scene(path)?),
        (None, true) => Some(parse_scene(defaults::DEMO_SCENE).context("the embedded demo scene")?),
        (None, false) => None,
    };
    let runtime = tokio::runtime::Builder::new_multi_thread().enable_all().build()?;
    // Listening before the slow start (the robot model, the start-up scene query): a signal
    // that arrives meanwhile is kept and shuts the daemon down as soon as it serves.
    let signals = runtime.block_on(async { Signals::listen() })?;
    let backend = service::default_backend(&config)?;
    runtime.block_on(service::run(config, backend, scene, signals.first()))?;
    Ok(())
}

/// SIGINT and SIGTERM, listened to from the start.
struct Signals {
    interrupt: tokio::signal::unix::Signal,
    terminate: tokio::signal::unix::Signal,
}

impl Signals {
    fn listen() -> anyhow::Result<Self> {
        use tokio::signal::unix::{signal, SignalKind};
        Ok(Self {
            interrupt: signal(SignalKind::interrupt()).context("listening for SIGINT")?,
            terminate: signal(SignalKind::terminate()).context("listening for SIGTERM")?,
        })
    }

    async fn next(&mut self) -> &'static str {
        tokio::select! {
            _ = self.interrupt.recv() => "SIGINT",
            _ = self.terminate.recv() => "SIGTERM",
        }
    }

    /// Completes on the first signal, which starts the graceful shutdown. A SIGINT after it
    /// (a second Ctrl-C) ends the process at once (exit code 130), for when waiting for the
    /// queries in flight takes longer than the operator wants. A repeated SIGTERM changes
    /// nothing: supervisors resend it while they wait, and escalate with SIGKILL themselves.
    async fn first(mut self) {
        let name = self.next().await;
        if name == "SIGINT" {
            tracing::info!("{name} received: shutting down (Ctrl-C again exits without waiting)");
        } else {
            tracing::info!("{name} received: shutting down");
        }
        tokio::spawn(async move {
            loop {
                match self.next().await {
                    "SIGINT" => {
                        tracing::warn!("SIGINT received again: exiting without answering the queries in flight");
                        std::process::exit(130);
                    }
                    name => tracing::info!("{name} received again: already shutting down"),
                }
            }
        });
    }
}
