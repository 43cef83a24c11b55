//! `hover-actor`: a rollout worker of a distributed run. Every setting comes from a flag or an
//! environment variable; logs go to stderr; fatal errors exit non-zero.

use clap::Parser;
use hover_actor::role::{run_actor, ActorOptions};
use hover_proto::limits::MessageLimits;
use hover_proto::tls::ClientTlsArgs;

#[derive(Parser)]
#[command(
    version,
    about = "HOVER rollout actor: steps environments and streams trajectories to the learner"
)]
struct Cli {
    /// The coordinator, e.g. `http://127.0.0.1:50051`, or `https://…` when it serves TLS.
    #[arg(long, env = "HOVER_COORDINATOR")]
    coordinator: String,
    /// The run's shared bearer token.
    #[arg(long, env = "HOVER_TOKEN", hide_env_values = true)]
    token: String,
    /// A name stable across restarts of this actor (default: host name and process id).
    #[arg(long, env = "HOVER_INSTANCE_ID")]
    instance_id: Option<String>,
    /// Environments of this actor (default: the run config's `env.num_envs`).
    #[arg(long, env = "HOVER_NUM_ENVS")]
    num_envs: Option<usize>,
    /// Largest gRPC message in either direction (bytes).
    #[arg(long, env = "HOVER_MAX_MESSAGE_BYTES", default_value_t = hover_proto::limits::DEFAULT_MAX_MESSAGE_BYTES)]
    max_message_bytes: usize,
    /// Logs on stderr: `human`, or `json` (one object per line); `RUST_LOG` filters them (default `info`).
    #[arg(long, env = "HOVER_LOG_FORMAT", default_value = "human")]
    log_format: hover_core::logging::LogFormat,
    // Used for the coordinator and for the learner address it hands out.
    #[command(flatten)]
    tls: ClientTlsArgs,
}

fn main() -> anyhow::Result<()> {
    let cli = Cli::parse();
    hover_core::logging::init(cli.log_format)?;
    let instance_id = cli.instance_id.unwrap_or_else(|| {
        let host = std::env::var("HOSTNAME").unwrap_or_else(|_| "actor".into());
        format!("{host}-{}", std::process::id())
    });
    let options = ActorOptions {
        coordinator: cli.coordinator,
        token: cli.token,
        instance_id,
        num_envs: cli.num_envs,
        limits: MessageLimits::symmetric(cli.max_message_bytes)?,
        tls: cli.tls.load()?,
    };
    let runtime = tokio::runtime::Builder::new_multi_thread().enable_all().build()?;
    runtime.block_on(run_actor(options))?;
    Ok(())
}
