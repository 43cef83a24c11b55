//! `hover-learner`: the learner of a distributed run. Every setting comes from a flag or an environment
//! variable; logs go to stderr; fatal errors exit non-zero.

use std::net::SocketAddr;
use std::path::PathBuf;

use clap::Parser;
use hover_proto::limits::MessageLimits;
use hover_proto::tls::{ClientTlsArgs, ServerTlsArgs};
use hover_train::role::{run_learner, LearnerOptions};

#[derive(Parser)]
#[command(
    version,
    about = "HOVER learner: trains on the actors' trajectories and publishes policies"
)]
struct Cli {
    /// The coordinator, e.g. `http://127.0.0.1:50051`, or `https://…` when it serves TLS.
    #[arg(long, env = "HOVER_COORDINATOR")]
    coordinator: String,
    /// The run's shared bearer token.
    #[arg(long, env = "HOVER_TOKEN", hide_env_values = true)]
    token: String,
    /// Where the learner service listens.
    #[arg(long, env = "HOVER_LEARNER_LISTEN", default_value = "0.0.0.0:50052")]
    listen: SocketAddr,
    /// Serve on this inherited file descriptor, a listening socket the parent keeps open across restarts
    /// (as `hover run --local` does for the coordinator), instead of binding `--listen`.
    #[arg(long, value_name = "FD", conflicts_with = "listen")]
    listen_fd: Option<i32>,
    /// The address actors are given (default: `http://` and the listen address, `https://` with
    /// --tls-cert; the machine's host name in place of an all-interfaces address such as `0.0.0.0`).
    #[arg(long, env = "HOVER_LEARNER_ADVERTISE")]
    advertise: Option<String>,
    /// Where curves and the resolved config are written.
    #[arg(long, env = "HOVER_LEARNER_OUT", default_value = "runs/learner")]
    out: PathBuf,
    /// Name stable across restarts (default: host name).
    #[arg(long, env = "HOVER_INSTANCE_ID")]
    instance_id: Option<String>,
    /// Chunks of policy versions more than this behind the latest are dropped and counted.
    #[arg(long, env = "HOVER_MAX_POLICY_LAG", default_value_t = 1)]
    max_policy_lag: u64,
    /// Largest gRPC message in either direction (bytes).
    #[arg(long, env = "HOVER_MAX_MESSAGE_BYTES", default_value_t = hover_proto::limits::DEFAULT_MAX_MESSAGE_BYTES)]
    max_message_bytes: usize,
    /// Logs on stderr: `human`, or `json` (one object per line); `RUST_LOG` filters them (default `info`).
    #[arg(long, env = "HOVER_LOG_FORMAT", default_value = "human")]
    log_format: hover_core::logging::LogFormat,
    #[command(flatten)]
    server_tls: ServerTlsArgs,
    #[command(flatten)]
    client_tls: ClientTlsArgs,
}

fn main() -> anyhow::Result<()> {
    let cli = Cli::parse();
    hover_core::logging::init(cli.log_format)?;
    let options = LearnerOptions {
        coordinator: cli.coordinator,
        token: cli.token,
        listen: hover_proto::listen::ListenOn::from_args(cli.listen, cli.listen_fd),
        advertise: cli.advertise,
        server_tls: cli.server_tls.load()?,
        client_tls: cli.client_tls.load()?,
        out: cli.out,
        instance_id: cli
            .instance_id
            .unwrap_or_else(|| std::env::var("HOSTNAME").unwrap_or_else(|_| "learner".into())),
        max_policy_lag: cli.max_policy_lag,
        limits: MessageLimits::symmetric(cli.max_message_bytes)?,
    };
    let runtime = tokio::runtime::Builder::new_multi_thread().enable_all().build()?;
    runtime.block_on(run_learner(options))?;
    Ok(())
}
