//! The learner role of the distributed runtime (`hover-learner`): it serves the learner service to the
//! actors, follows the coordinator's phases, assembles batches from all actors, bounds policy lag,
//! updates, publishes policy versions, uploads checkpoints on a schedule and at phase ends, and resumes
//! from the newest checkpoint of the running phase after a restart.
//!
//! It lives in `hover-train` rather than `hover-learner` because it reuses the run configuration, the
//! CSV curves and the phase checkpoints of the single-process trainer, and because `hover-learner` stays
//! free of transports and of the simulator.

mod assemble;
mod link;
mod phases;
mod service;

use std::net::SocketAddr;
use std::path::PathBuf;
use std::sync::{Arc, Mutex};

use hover_actor::role::env_spec;
use hover_core::robot::RobotModel;
use hover_proto::auth::{AttachBearer, RequireBearer};
use hover_proto::limits::MessageLimits;
use hover_proto::listen::ListenOn;
use hover_proto::transport::{self, ClientTls, ServerTls};
use hover_proto::{RunConfigRequest, RunState};
use tokio::sync::{mpsc, watch};

pub use assemble::{distillation_batch, rollout_batch};
pub use phases::{LEARNER_MANIFEST_FILE, LEARNER_TENSORS_FILE};
pub use service::{is_stale, LearnerService, Published, CREDIT};

use crate::{RunConfig, TrainError};

/// Everything the learner role needs to join a run.
#[derive(Clone, Debug)]
pub struct LearnerOptions {
    /// e.g. `http://127.0.0.1:50051`.
    pub coordinator: String,
    pub token: String,
    /// Where the learner service listens (port 0 picks a free one).
    pub listen: ListenOn,
    /// The address actors are told (default: `http://<listen address>`, `https://` with TLS).
    pub advertise: Option<String>,
    /// Serve the actors TLS with this certificate and key; plain text when `None`.
    pub server_tls: Option<ServerTls>,
    /// What the coordinator's certificate is checked against (an `https://` coordinator address).
    pub client_tls: ClientTls,
    /// Where curves and the resolved config are written.
    pub out: PathBuf,
    pub instance_id: String,
    /// Chunks from policy versions more than this behind the latest are dropped and counted.
    pub max_policy_lag: u64,
    pub limits: MessageLimits,
}

#[derive(Debug, thiserror::Error)]
pub enum RoleError {
    #[error("transport: {0}")]
    Transport(#[from] transport::TransportError),
    #[error("rpc {call}: {status}")]
    Rpc { call: &'static str, status: tonic::Status },
    #[error("transfer: {0}")]
    Transfer(#[from] hover_proto::transfer::TransferError),
    #[error("the coordinator refused this learner: {0}")]
    Refused(String),
    #[error("{0}")]
    Protocol(String),
    #[error("listening on {address}: {source}")]
    Listen { address: ListenOn, source: std::io::Error },
    #[error(transparent)]
    Train(#[from] TrainError),
    #[error(transparent)]
    RunConfig(#[from] hover_config::RunConfigError),
    #[error(transparent)]
    Learner(#[from] hover_learner::LearnerError),
    #[error(transparent)]
    Checkpoint(#[from] hover_learner::CheckpointError),
    #[error(transparent)]
    Actor(#[from] hover_actor::role::ActorError),
}

impl RoleError {
    /// The coordinator could not be reached or dropped the call: worth retrying.
    pub fn is_transient(&self) -> bool {
        match self {
            RoleError::Transport(_) => true,
            RoleError::Rpc { status, .. } => matches!(
                status.code(),
                tonic::Code::Unavailable
                    | tonic::Code::Unknown
                    | tonic::Code::Cancelled
                    | tonic::Code::DeadlineExceeded
            ),
            RoleError::Transfer(hover_proto::transfer::TransferError::Stream { .. }) => true,
            _ => false,
        }
    }
}

/// Runs the learner until the run completes (Ok) or a fatal error.
pub async fn run_learner(options: LearnerOptions) -> Result<(), RoleError> {
    let auth = AttachBearer::new(&options.token).map_err(|e| RoleError::Refused(e.to_string()))?;
    let mut client = connect_with_retry(&options, &auth).await?;
    let text = client
        .get_run_config(RunConfigRequest {})
        .await
        .map_err(|status| RoleError::Rpc {
            call: "GetRunConfig",
            status,
        })?
        .into_inner()
        .run_config_toml;
    let config = RunConfig::parse(&text, "run config from the coordinator", &[])?;
    std::fs::create_dir_all(&options.out).map_err(|source| TrainError::Io {
        path: options.out.clone(),
        source,
    })?;
    let resolved = options.out.join(hover_core::file_names::RUN_CONFIG_FILE);
    std::fs::write(&resolved, config.to_toml()?).map_err(|source| TrainError::Io { path: resolved, source })?;
    let model = RobotModel::h1();
    let spec = env_spec(&model, &config.env)?;

    let listener = options.listen.open().await.map_err(|source| RoleError::Listen {
        address: options.listen,
        source,
    })?;
    let bound = listener.local_addr().map_err(|source| RoleError::Listen {
        address: options.listen,
        source,
    })?;
    let advertise = advertised_address(options.advertise.as_deref(), bound, options.server_tls.is_some())?;
    let (chunk_tx, chunk_rx) = mpsc::channel(2 * CREDIT as usize);
    let shared = Arc::new(service::Shared {
        spec: spec.clone(),
        limits: options.limits,
        rules: Mutex::new(service::IntakeRules {
            closed: true,
            ..Default::default()
        }),
        policy: watch::channel(None).0,
        counters: Default::default(),
        recent: Default::default(),
        chunks: chunk_tx,
    });
    let service = transport::learner_service(
        LearnerService { shared: shared.clone() },
        RequireBearer::new(&options.token).map_err(|e| RoleError::Refused(e.to_string()))?,
        options.limits,
    );
    let server = transport::server_builder(options.server_tls.as_ref())?
        .add_service(service)
        .serve_with_incoming(transport::incoming(listener));
    let server = tokio::spawn(server);
    tracing::info!(address = %bound, advertised = %advertise, "serving actors");

    let who = link::Identity {
        instance_id: options.instance_id.clone(),
        spec,
        advertise,
    };
    let (id, state, interval) = link::register(&mut client, &who).await?;
    tracing::info!(id = %id, "registered");
    let (run_tx, run_rx) = watch::channel(state);
    let report = Arc::new(Mutex::new(link::Report::default()));
    let heartbeat = tokio::spawn(link::heartbeats(
        client.clone(),
        who,
        id,
        interval,
        report.clone(),
        shared.clone(),
        run_tx,
    ));
    let context = phases::Context {
        config,
        options: options.clone(),
        shared,
        client,
        report,
        runtime: tokio::runtime::Handle::current(),
    };
    let result = tokio::task::spawn_blocking(move || phases::follow(&context, chunk_rx, run_rx))
        .await
        .map_err(|e| RoleError::Protocol(format!("training loop panicked: {e}")))?;
    heartbeat.abort();
    server.abort();
    result
}

async fn connect_with_retry(options: &LearnerOptions, auth: &AttachBearer) -> Result<link::Client, RoleError> {
    let mut delay = std::time::Duration::from_millis(200);
    loop {
        match transport::connect(
            &options.coordinator,
            Some(&options.client_tls),
            transport::DEFAULT_CONNECT_TIMEOUT,
        )
        .await
        {
            Ok(channel) => return Ok(transport::coordinator_client(channel, auth.clone(), options.limits)),
            Err(error) if error.is_settings() => return Err(error.into()),
            Err(error) => {
                tracing::warn!(coordinator = %options.coordinator, %error, retry_in = ?delay, "coordinator unreachable");
                tokio::time::sleep(delay).await;
                delay = (delay * 2).min(std::time::Duration::from_secs(5));
            }
        }
    }
}

/// The address the actors are given: `--advertise`, whose scheme must say whether this learner serves TLS,
/// or the bound address under the scheme it serves. A learner bound to every interface (`0.0.0.0`, `::`)
/// gives the machine's host name instead: `0.0.0.0` is no address another machine can connect to.
fn advertised_address(given: Option<&str>, bound: SocketAddr, tls: bool) -> Result<String, RoleError> {
    let scheme = if tls { "https" } else { "http" };
    match given {
        None if bound.ip().is_unspecified() => match host_name() {
            Some(host) => Ok(format!("{scheme}://{host}:{}", bound.port())),
            None => Err(RoleError::Protocol(format!(
                "--listen {bound} binds every interface and this machine's host name is unknown: give \
                 --advertise {scheme}://HOST:{} with the address actors reach it by",
                bound.port()
            ))),
        },
        None => Ok(format!("{scheme}://{bound}")),
        Some(address) if hover_proto::tls::is_https(address) == tls => Ok(address.to_string()),
        Some(address) => Err(RoleError::Protocol(format!(
            "--advertise {address}: this learner serves {}, so the address actors are given must start with {scheme}://",
            if tls { "TLS (--tls-cert)" } else { "plain text (no --tls-cert)" }
        ))),
    }
}

/// The kernel's host name for this machine.
fn host_name() -> Option<String> {
    let name = std::fs::read_to_string("/proc/sys/kernel/hostname").ok()?;
    let name = name.trim();
    (!name.is_empty()).then(|| name.to_string())
}

/// The run state a participant follows.
pub type RunWatch = watch::Receiver<RunState>;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn regression_a_learner_on_every_interface_advertises_its_host_name_not_0_0_0_0() {
        let host = host_name().expect("Linux names its host");
        let every: SocketAddr = "0.0.0.0:50052".parse().unwrap();
        assert_eq!(
            advertised_address(None, every, false).unwrap(),
            format!("http://{host}:50052")
        );
        let every_v6: SocketAddr = "[::]:50052".parse().unwrap();
        assert_eq!(
            advertised_address(None, every_v6, true).unwrap(),
            format!("https://{host}:50052")
        );
        assert_eq!(
            advertised_address(Some("http://gpu-node:50052"), every, false).unwrap(),
            "http://gpu-node:50052"
        );
        let loopback: SocketAddr = "127.0.0.1:50052".parse().unwrap();
        assert_eq!(
            advertised_address(None, loopback, true).unwrap(),
            "https://127.0.0.1:50052"
        );
    }

    #[test]
    fn an_advertised_scheme_must_match_the_servers_tls() {
        let bound: SocketAddr = "127.0.0.1:1".parse().unwrap();
        assert!(advertised_address(Some("http://x:1"), bound, true).is_err());
        assert!(advertised_address(Some("https://x:1"), bound, false).is_err());
    }
}
