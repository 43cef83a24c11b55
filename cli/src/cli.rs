//! Command-line parsing for `hover`. Each subcommand is one variant of [`Command`].

use std::path::PathBuf;

use clap::{Args, Parser, Subcommand};
use hover_core::logging::LogFormat;
use hover_proto::tls::{ClientTlsArgs, ServerTlsArgs};

#[derive(Debug, Parser)]
#[command(
    name = "hover",
    version,
    about = "HOVER: versatile whole-body control for the Unitree H1"
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
    /// Logs on stderr: `human`, or `json` (one object per line); `RUST_LOG` filters them (default
    /// `info`). `hover run --local` passes it to every role.
    #[arg(long, global = true, env = "HOVER_LOG_FORMAT", default_value = "human")]
    pub log_format: LogFormat,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Motion data: retarget mocap, inspect and build motion libraries.
    #[command(subcommand)]
    Data(DataCommand),
    /// Evaluate a checkpoint per command mode as the paper's Tables III and IV (writes eval.json, eval.md).
    Eval(crate::eval_cli::EvalArgs),
    /// Compare evaluations: tables in the layout of Tables III and IV (Markdown, CSV) and radar charts.
    Report(crate::eval_cli::ReportArgs),
    /// The coordinator of a distributed run.
    #[command(subcommand)]
    Coordinator(CoordinatorCommand),
    /// Run coordinator, learner and actors on this machine (child processes on loopback).
    Run(RunArgs),
    /// The run's phase, iteration, participants and latest checkpoint.
    Status(RemoteArgs),
    /// Follow the run live: phase, iteration, fps, reward, actors, policy lag.
    Watch(RemoteArgs),
    /// Operator control of the phase pipeline.
    Phase {
        #[command(subcommand)]
        action: PhaseAction,
    },
    /// The run's checkpoint store.
    #[command(subcommand)]
    Checkpoints(CheckpointsCommand),
}

#[derive(Debug, Subcommand)]
pub enum CoordinatorCommand {
    /// Serve the run: phase pipeline, registry, heartbeats, checkpoint store.
    Serve(ServeArgs),
}

#[derive(Debug, Args)]
pub struct ServeArgs {
    /// The run config (TOML); a run directory that already holds one keeps its own.
    #[arg(long, env = "HOVER_CONFIG")]
    pub config: Option<PathBuf>,
    /// Dotted overrides of the run config, e.g. `--set schedule.oracle_iterations=200` (repeatable). A
    /// run directory that already holds a config refuses overrides that would change it.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub overrides: Vec<String>,
    /// Where the run state, the config and the checkpoint store live.
    #[arg(long, env = "HOVER_RUN_DIR")]
    pub run_dir: PathBuf,
    #[arg(long, env = "HOVER_LISTEN", default_value = "0.0.0.0:50051")]
    pub listen: std::net::SocketAddr,
    /// Serve on this inherited file descriptor, a listening socket the parent keeps open across restarts
    /// (`hover run --local` does), instead of binding `--listen`.
    #[arg(long, value_name = "FD", conflicts_with = "listen")]
    pub listen_fd: Option<i32>,
    /// The run's shared bearer token.
    #[arg(long, env = "HOVER_TOKEN", hide_env_values = true)]
    pub token: String,
    #[arg(long, env = "HOVER_HEARTBEAT_MS", default_value_t = 500)]
    pub heartbeat_ms: u64,
    /// Checkpoints kept besides phase ends and the latest.
    #[arg(long, env = "HOVER_KEEP_LAST", default_value_t = 5)]
    pub keep_last: usize,
    #[command(flatten)]
    pub tls: ServerTlsArgs,
}

#[derive(Debug, Args)]
pub struct RunArgs {
    /// Run on this machine (the only mode today; across machines start each role with the coordinator's
    /// address, see deploy/cluster/).
    #[arg(long, required = true)]
    pub local: bool,
    /// The run config (TOML).
    #[arg(long)]
    pub config: PathBuf,
    /// Dotted overrides of the run config, e.g. `--set env.num_envs=64` (repeatable), passed to the
    /// coordinator; a resumed run refuses overrides that would change its config.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub overrides: Vec<String>,
    /// Where the run writes everything.
    #[arg(long, default_value = "runs/local")]
    pub run_dir: PathBuf,
    /// Actor processes.
    #[arg(long, default_value_t = 1)]
    pub actors: usize,
    /// Environments per actor (default: the config's `env.num_envs` shared among the actors).
    #[arg(long)]
    pub num_envs: Option<usize>,
    /// TLS on every connection: a self-signed certificate for 127.0.0.1 is written to the run
    /// directory's `tls/` and every role serves or trusts it.
    #[arg(long)]
    pub tls: bool,
}

#[derive(Debug, Args, Clone)]
pub struct RemoteArgs {
    /// The coordinator, e.g. `http://127.0.0.1:50051`, or `https://…` when it serves TLS.
    #[arg(long, env = "HOVER_COORDINATOR", default_value = "http://127.0.0.1:50051")]
    pub coordinator: String,
    #[arg(long, env = "HOVER_TOKEN", hide_env_values = true)]
    pub token: String,
    #[command(flatten)]
    pub tls: ClientTlsArgs,
}

#[derive(Debug, Subcommand)]
pub enum PhaseAction {
    /// End the current phase now.
    Next(RemoteArgs),
    /// Stop stepping and updating until `resume`.
    Pause(RemoteArgs),
    Resume(RemoteArgs),
}

#[derive(Debug, Subcommand)]
pub enum CheckpointsCommand {
    /// List the store's checkpoints.
    List(RemoteArgs),
    /// Download a checkpoint (the latest by default) and verify every file's sha256.
    Pull {
        #[command(flatten)]
        remote: RemoteArgs,
        /// Checkpoint id (default: the latest).
        #[arg(long)]
        id: Option<String>,
        /// Directory to write the files into.
        #[arg(long)]
        out: PathBuf,
    },
}

#[derive(Debug, Subcommand)]
pub enum DataCommand {
    /// Retarget mocap files (BVH, DeepMimic, or H1 CSV as is) into one motion library (.npz).
    Retarget(RetargetArgs),
    /// Print the clips of a motion library.
    Inspect {
        /// The library file (.npz).
        library: PathBuf,
    },
    /// Write the built-in generated library.
    Builtin {
        #[arg(long)]
        out: PathBuf,
    },
}

#[derive(Debug, Args)]
pub struct RetargetArgs {
    /// Motion files: .bvh, DeepMimic .txt/.json, or .csv in the H1 convention.
    #[arg(required = true)]
    pub files: Vec<PathBuf>,
    /// Output library (.npz).
    #[arg(long)]
    pub out: PathBuf,
    /// A built-in mapping name (cmu, cmu_max, cmu_daz, deepmimic) or a mapping TOML file; by default the
    /// built-in mapping that fits each skeleton.
    #[arg(long)]
    pub mapping: Option<String>,
    /// DeepMimic character file (default: one beside each motion).
    #[arg(long)]
    pub character: Option<PathBuf>,
    /// Frame rate of the retargeted clips.
    #[arg(long, default_value_t = 30.0)]
    pub fps: f64,
}
